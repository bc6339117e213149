"""Attitude-response identification from flight logs (seed Section 2.1.3, Table 2.2; docs/identify.md).

``slung identify LOG -o attitude.yaml`` (the C++ program forwards here) or ``slung-identify LOG``
fits, to the yaw-compensated roll~ and pitch~ (seed (2.10)) and their setpoints, per axis and
jointly:

- the first-order model (2.9): ``y' = a y + b y_des`` (``a``, ``b`` [1/s]);
- the first-order model with an input delay: ``y' = a y + b y_des(t - d)``;
- the time-delay model (2.8) in its Pade form: ``y = e^{-gamma s} y_des`` approximated by
  ``x' = (2/gamma)(y_des - x)``, ``y = 2 x - y_des``;

each by least squares on the *simulated* (open-loop) response, prints a Table 2.2-like report
(RMSE in degrees over the log and on a held-out part, open and closed loop as the seed defines
them, the parameters with confidence intervals), plots measured against predicted attitude
(PNG) and writes the scenario block ``vehicle.attitude_response: {a, b, delay}`` (YAML).

Inputs: a PX4 ULog (``vehicle_attitude``, ``vehicle_attitude_setpoint``, airborne segments from
``vehicle_land_detected``) or a CSV with the header ``t,roll,pitch,roll_des,pitch_des``.

Exit codes (as the ``slung`` program's): 0 written; 1 the fit failed (no stable model, too little
excitation); 2 invalid input (a bad file or option: the message names the file and what is
missing); 3 an I/O error.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import math
import os
import sys
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

DEG = 180.0 / math.pi
#: RMSE and parameters are reported for these fits.
AXES = ("roll", "pitch", "joint")
MODELS = ("first_order", "first_order_delay", "time_delay")
MODEL_TITLES = {
    "first_order": "first-order (2.9)",
    "first_order_delay": "first-order + delay",
    "time_delay": "time-delay (2.8), Pade",
}
#: Limits of the searches [s]: the delay of the first-order + delay model, gamma of (2.8).
MAX_INPUT_DELAY = 0.5
GAMMA_RANGE = (0.002, 1.0)
#: Fewest samples of a segment, and of a log (after cutting to the airborne part).
MIN_SEGMENT_SAMPLES = 20
MIN_SAMPLES = 200
#: Least standard deviation of the setpoints [rad] (0.2 deg): below it there is no response to fit.
MIN_SETPOINT_SPREAD = math.radians(0.2)


class IdentifyError(Exception):
    """A failure with an exit code: 1 fit failed, 2 invalid input, 3 I/O."""

    def __init__(self, message: str, code: int = 2):
        super().__init__(message)
        self.code = code


# -------------------------------------------------------------------------------------------------
# logs: yaw compensation, resampling


def tilt_from_quaternion(q_wxyz: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Yaw-compensated roll~, pitch~ of seed (2.10): R~ = Ry(pitch~) Rx(roll~) with R~ e3 = R e3,
    i.e. n = R e3 = [sin(pitch~) cos(roll~), -sin(roll~), cos(pitch~) cos(roll~)] (docs/model.md).
    `q_wxyz` (N, 4), body to world (normalized here)."""
    q = np.asarray(q_wxyz, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    n = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=1)
    return -np.arcsin(np.clip(n[:, 1], -1, 1)), np.arctan2(n[:, 0], n[:, 2])


def tilt_from_euler(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(2.10) from ZYX Euler angles R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    n = np.stack([cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr], axis=1)
    return -np.arcsin(np.clip(n[:, 1], -1, 1)), np.arctan2(n[:, 0], n[:, 2])


@dataclasses.dataclass
class Segment:
    """Uniformly sampled part of a log: ``t`` (n,) [s], measured tilt ``y`` (n, 2) and setpoint
    ``u`` (n, 2) [rad] (columns roll~, pitch~); ``u[k]`` is held on [t[k], t[k+1])."""

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) > 1 else 0.0


@dataclasses.dataclass
class AttitudeLog:
    """The identification data: contiguous segments on one sampling step ``h`` [s]."""

    source: str
    kind: str  # "ulog" or "csv"
    h: float
    segments: List[Segment]
    notes: List[str] = dataclasses.field(default_factory=list)

    @property
    def samples(self) -> int:
        return sum(len(s.t) for s in self.segments)

    @property
    def duration(self) -> float:
        return sum(s.duration for s in self.segments)


def _grid_segments(t0: float, t1: float, h: float, t_att, y_att, t_sp, u_sp, airborne, gap_max: float):
    """Resamples onto t0 + k h within [t0, t1]: attitude linearly, setpoints by zero-order hold
    (the newest setpoint at or before the grid time); cuts where the attitude has a gap longer
    than `gap_max`, before the first setpoint and outside the airborne intervals."""
    if t1 <= t0:
        return []
    grid = t0 + h * np.arange(int(math.floor((t1 - t0) / h + 1e-9)) + 1)
    ok = (grid >= t_att[0]) & (grid <= t_att[-1]) & (grid >= t_sp[0])
    # attitude gaps
    i = np.clip(np.searchsorted(t_att, grid, side="right"), 1, len(t_att) - 1)
    ok &= (t_att[i] - t_att[i - 1]) <= gap_max
    if airborne is not None:
        ok &= airborne(grid)
    y = np.column_stack([np.interp(grid, t_att, y_att[:, j]) for j in range(2)])
    j = np.clip(np.searchsorted(t_sp, grid + 1e-9, side="right") - 1, 0, len(t_sp) - 1)
    u = u_sp[j]
    segs = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        if b - a >= MIN_SEGMENT_SAMPLES:
            segs.append(Segment(grid[a:b].copy(), y[a:b].copy(), u[a:b].copy()))
    return segs


def _median_step(t: np.ndarray) -> float:
    d = np.diff(t)
    d = d[d > 0]
    return float(np.median(d)) if len(d) else 0.0


def _choose_step(source: str, rate: Optional[float], *times: np.ndarray) -> float:
    if rate is not None:
        if not (rate > 0 and math.isfinite(rate)):
            raise IdentifyError(f"--rate: must be > 0, got {rate}")
        return 1.0 / rate
    steps = [s for s in (_median_step(t) for t in times) if s > 0]
    if not steps:
        raise IdentifyError(f"{source}: the timestamps do not increase")
    return float(np.clip(min(steps), 1e-3, 0.02))


def _window(source: str, t: np.ndarray, t_from: Optional[float], t_to: Optional[float]) -> Tuple[float, float]:
    lo = t[0] if t_from is None else max(t[0], t_from)
    hi = t[-1] if t_to is None else min(t[-1], t_to)
    if hi <= lo:
        raise IdentifyError(f"{source}: --from/--to select no data (the log spans {t[0]:.3f} .. {t[-1]:.3f} s)")
    return lo, hi


def _check_log(log: AttitudeLog) -> AttitudeLog:
    if log.samples < MIN_SAMPLES:
        raise IdentifyError(f"{log.source}: only {log.samples} usable samples (need {MIN_SAMPLES}; "
                            f"{'; '.join(log.notes) or 'check --from/--to'})")
    return log


def read_csv(path: str, t_from: Optional[float] = None, t_to: Optional[float] = None,
             rate: Optional[float] = None) -> AttitudeLog:
    """A CSV log: a header line naming at least ``t, roll, pitch, roll_des, pitch_des`` (any order,
    extra columns ignored), times in s, angles in rad. Optional ``yaw`` (and ``yaw_des``, else
    ``yaw``) columns: roll, pitch (and the setpoints) are then ZYX Euler angles and are
    yaw-compensated by (2.10); without them they are taken as the yaw-compensated angles."""
    try:
        with open(path, newline="") as f:
            text = f.read()
    except OSError as e:
        raise IdentifyError(f"{path}: cannot read: {e.strerror}", 3) from None
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise IdentifyError(f"{path}: empty file (expected a header line t,roll,pitch,roll_des,pitch_des)")
    header = [c.strip() for c in rows[0]]
    need = ["t", "roll", "pitch", "roll_des", "pitch_des"]
    missing = [c for c in need if c not in header]
    if missing:
        raise IdentifyError(f"{path}: the header line has no column {', '.join(missing)} "
                            f"(expected t,roll,pitch,roll_des,pitch_des in any order; found {','.join(header)})")
    dup = sorted({c for c in header if header.count(c) > 1 and c in need + ["yaw", "yaw_des"]})
    if dup:
        raise IdentifyError(f"{path}: column {', '.join(dup)} appears twice in the header")
    cols = {c: header.index(c) for c in need + ["yaw", "yaw_des"] if c in header}
    data = {c: np.empty(len(rows) - 1) for c in cols}
    for i, r in enumerate(rows[1:]):
        for c, j in cols.items():
            try:
                v = float(r[j])
            except (IndexError, ValueError):
                got = "nothing" if j >= len(r) else repr(r[j])
                raise IdentifyError(f"{path}: line {i + 2}, column {c}: expected a number, got {got}") from None
            if not math.isfinite(v):
                raise IdentifyError(f"{path}: line {i + 2}, column {c}: not finite ({r[j]})")
            data[c][i] = v
    t = data["t"]
    if len(t) < 2:
        raise IdentifyError(f"{path}: no data lines after the header")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        raise IdentifyError(f"{path}: line {bad[0] + 3}: t must increase ({t[bad[0] + 1]} after {t[bad[0]]})")
    if "yaw" in data:
        y_r, y_p = tilt_from_euler(data["roll"], data["pitch"], data["yaw"])
        yd = data.get("yaw_des", data["yaw"])
        u_r, u_p = tilt_from_euler(data["roll_des"], data["pitch_des"], yd)
        notes = ["yaw-compensated (2.10) with the yaw column"]
    else:
        y_r, y_p, u_r, u_p = data["roll"], data["pitch"], data["roll_des"], data["pitch_des"]
        notes = ["no yaw column: the angles are taken as yaw-compensated"]
    h = _choose_step(path, rate, t)
    lo, hi = _window(path, t, t_from, t_to)
    y = np.column_stack([y_r, y_p])
    u = np.column_stack([u_r, u_p])
    segs = _grid_segments(lo, hi, h, t, y, t, u, None, gap_max=max(3 * _median_step(t), 1.5 * h))
    return _check_log(AttitudeLog(path, "csv", h, segs, notes))


ULOG_MAGIC = b"ULog\x01\x12\x35"


def _airborne_intervals(ulog, t_ref0: float):
    """Intervals [s] in which vehicle_land_detected says not landed, or None without the topic."""
    try:
        d = ulog.get_dataset("vehicle_land_detected")
    except (KeyError, IndexError, ValueError):
        return None
    if "landed" not in d.data:
        return None
    t = d.data["timestamp"] * 1e-6 - t_ref0
    landed = d.data["landed"].astype(bool)
    return t, landed


def read_ulog(path: str, t_from: Optional[float] = None, t_to: Optional[float] = None,
              rate: Optional[float] = None, airborne_only: bool = True) -> AttitudeLog:
    """A PX4 ULog: ``vehicle_attitude`` (``q``), ``vehicle_attitude_setpoint`` (``q_d``, or
    ``roll_body``/``pitch_body``/``yaw_body``), resampled to one clock (attitude linearly,
    setpoints held), times relative to the log's start; only the airborne parts
    (``vehicle_land_detected.landed`` false) unless `airborne_only` is False."""
    try:
        with open(path, "rb") as f:
            magic = f.read(7)
    except OSError as e:
        raise IdentifyError(f"{path}: cannot read: {e.strerror}", 3) from None
    if magic != ULOG_MAGIC:
        raise IdentifyError(f"{path}: not a ULog file (no ULog header)")
    try:
        import pyulog
    except ImportError:  # pragma: no cover - a dependency of the package
        raise IdentifyError("reading ULog files needs pyulog (pip install pyulog)", 3) from None
    topics = ["vehicle_attitude", "vehicle_attitude_setpoint", "vehicle_land_detected"]
    try:
        ulog = pyulog.ULog(path, topics)
    except Exception as e:  # pyulog raises several kinds on corrupt files
        raise IdentifyError(f"{path}: cannot parse the ULog file ({type(e).__name__}: {e})") from None
    names = {d.name for d in ulog.data_list}
    missing = [n for n in topics[:2] if n not in names]
    if missing:
        raise IdentifyError(f"{path}: the log has no {' and no '.join(missing)} messages "
                            f"(identification needs vehicle_attitude and vehicle_attitude_setpoint)")
    att = ulog.get_dataset("vehicle_attitude").data
    sp = ulog.get_dataset("vehicle_attitude_setpoint").data
    qk = [f"q[{i}]" for i in range(4)]
    if not all(k in att for k in qk):
        raise IdentifyError(f"{path}: vehicle_attitude has no q[0..3] field")
    t0 = ulog.start_timestamp * 1e-6
    t_att = att["timestamp"] * 1e-6 - t0
    y_r, y_p = tilt_from_quaternion(np.column_stack([att[k] for k in qk]))
    t_sp = sp["timestamp"] * 1e-6 - t0
    qd = [f"q_d[{i}]" for i in range(4)]
    if all(k in sp for k in qd):
        u_r, u_p = tilt_from_quaternion(np.column_stack([sp[k] for k in qd]))
    elif all(k in sp for k in ("roll_body", "pitch_body")):
        yaw = sp["yaw_body"] if "yaw_body" in sp else np.zeros_like(sp["roll_body"])
        u_r, u_p = tilt_from_euler(sp["roll_body"], sp["pitch_body"], yaw)
    else:
        raise IdentifyError(f"{path}: vehicle_attitude_setpoint has neither q_d[0..3] nor roll_body/pitch_body")
    for name, t in (("vehicle_attitude", t_att), ("vehicle_attitude_setpoint", t_sp)):
        if len(t) < 2:
            raise IdentifyError(f"{path}: {name} has {len(t)} messages")
        if np.any(np.diff(t) < 0):
            raise IdentifyError(f"{path}: {name} timestamps go backwards")
    notes = []
    airborne = None
    if airborne_only:
        iv = _airborne_intervals(ulog, t0)
        if iv is None:
            notes.append("no vehicle_land_detected: the whole log is used")
        else:
            t_ld, landed = iv

            def airborne(g, t_ld=t_ld, landed=landed):
                j = np.searchsorted(t_ld, g, side="right") - 1
                return (j >= 0) & ~landed[np.clip(j, 0, len(landed) - 1)]

            notes.append("airborne parts only (vehicle_land_detected)")
    h = _choose_step(path, rate, t_att, t_sp)
    lo, hi = _window(path, t_att, t_from, t_to)
    segs = _grid_segments(lo, hi, h, t_att, np.column_stack([y_r, y_p]), t_sp, np.column_stack([u_r, u_p]),
                          airborne, gap_max=max(5 * _median_step(t_att), 2 * h))
    if airborne is not None and not segs:
        raise IdentifyError(f"{path}: no airborne part in the selected time (vehicle_land_detected.landed is "
                            f"true throughout; --all uses the whole log)")
    return _check_log(AttitudeLog(path, "ulog", h, segs, notes))


def read_log(path: str, **kw) -> AttitudeLog:
    """A ULog (by its header) or a CSV file."""
    try:
        with open(path, "rb") as f:
            head = f.read(7)
    except OSError as e:
        raise IdentifyError(f"{path}: cannot read: {e.strerror}", 3) from None
    if head == ULOG_MAGIC:
        return read_ulog(path, **kw)
    kw.pop("airborne_only", None)
    return read_csv(path, **kw)


def split(log: AttitudeLog, holdout: float) -> Tuple[List[Segment], List[Segment]]:
    """The first (1 - holdout) of the log's duration for fitting, the rest held out."""
    if not 0.0 <= holdout < 1.0:
        raise IdentifyError(f"--holdout: must be in [0, 1), got {holdout}")
    cut = (1.0 - holdout) * log.duration
    fit, held, acc = [], [], 0.0
    for s in log.segments:
        if acc + s.duration <= cut + 1e-12:
            fit.append(s)
        elif acc >= cut:
            held.append(s)
        else:
            k = int(round((cut - acc) / log.h))
            if k >= MIN_SEGMENT_SAMPLES:
                fit.append(Segment(s.t[: k + 1], s.y[: k + 1], s.u[: k + 1]))
            if len(s.t) - k >= MIN_SEGMENT_SAMPLES:
                held.append(Segment(s.t[k:], s.y[k:], s.u[k:]))
        acc += s.duration
    return fit, held


# -------------------------------------------------------------------------------------------------
# models: exact zero-order-hold discretizations on the log's step h


def _delayed_input(u: np.ndarray, d: float, h: float) -> Tuple[np.ndarray, np.ndarray, float]:
    """For u(t - d) with u held on the grid: on [t_k, t_k + delta) it is u_{k-n-1}, on
    [t_k + delta, t_{k+1}) u_{k-n} (d = n h + delta, 0 <= delta < h); samples before the log
    are u_0."""
    n = int(math.floor(d / h + 1e-12))
    delta = d - n * h
    idx = np.arange(len(u))
    late = u[np.clip(idx - n, 0, None)]
    early = u[np.clip(idx - n - 1, 0, None)]
    return early, late, delta


def simulate_first_order(a: float, b: float, y0: float, u: np.ndarray, h: float, d: float = 0.0) -> np.ndarray:
    """Open-loop response of y' = a y + b u(t - d) from y(t_0) = y0 on the grid (exact for held u)."""
    return _recursion_first_order(a, b, u, h, d, y_meas=None, y0=y0)


def _recursion_first_order(a, b, u, h, d, y_meas, y0):
    from scipy.signal import lfilter

    alpha = math.exp(a * h)
    early, late, delta = _delayed_input(u, d, h)
    # piece [0, delta) with `early`, [delta, h) with `late`: int e^{a(h-s)} ds over each
    if abs(a) > 1e-12:
        w_early = (alpha - math.exp(a * (h - delta))) / a
        w_late = (math.exp(a * (h - delta)) - 1.0) / a
    else:
        w_early, w_late = delta, h - delta
    drive = b * (w_early * early + w_late * late)  # contribution over [t_k, t_{k+1})
    if y_meas is not None:  # closed loop: from the measurement at every step (one step ahead)
        out = np.empty_like(y_meas)
        out[0] = y_meas[0]
        out[1:] = alpha * y_meas[:-1] + drive[:-1]
        return out
    out, _ = lfilter([1.0], [1.0, -alpha], drive[:-1], zi=[alpha * y0])
    return np.concatenate([[y0], out])


def _pade_output_input(u: np.ndarray) -> np.ndarray:
    """The input seen by the feedthrough at a sample: u jumps at every t_k (zero-order hold), so
    the Pade output 2 x - u jumps there too; the average of the two sides is the unbiased value
    (with u_k alone gamma comes out h/2 short, with u_{k-1} h/2 long)."""
    ub = u.copy()
    ub[1:] = 0.5 * (u[1:] + u[:-1])
    return ub


def simulate_time_delay(gamma: float, y0: float, u: np.ndarray, h: float, y_meas: Optional[np.ndarray] = None) -> np.ndarray:
    """Response of the Pade form of (2.8), x' = (2/gamma)(u - x), y = 2 x - u, from x(t_0) given
    by (2.12) in angle form, x = (y + u) / 2; closed loop (`y_meas` given): x from the measurement
    at every step."""
    from scipy.signal import lfilter

    e = math.exp(-2.0 * h / gamma)
    ub = _pade_output_input(u)
    if y_meas is not None:
        x = 0.5 * (y_meas + ub)
        xn = e * x[:-1] + (1.0 - e) * u[:-1]
        return np.concatenate([[y_meas[0]], 2.0 * xn - ub[1:]])
    x0 = 0.5 * (y0 + ub[0])
    xs, _ = lfilter([1.0 - e], [1.0, -e], u[:-1], zi=[e * x0])
    x = np.concatenate([[x0], xs])
    return 2.0 * x - ub


def predict(model: str, p: np.ndarray, seg: Segment, axis: int, h: float, closed_loop: bool = False) -> np.ndarray:
    """The model's response on one axis of a segment: open loop (from the first measured sample)
    or closed loop (one step ahead from every measured sample, the seed's closed-loop simulation)."""
    y, u = seg.y[:, axis], seg.u[:, axis]
    if model == "time_delay":
        return simulate_time_delay(p[0], y[0], u, h, y if closed_loop else None)
    d = p[2] if model == "first_order_delay" else 0.0
    return _recursion_first_order(p[0], p[1], u, h, d, y if closed_loop else None, y[0])


# -------------------------------------------------------------------------------------------------
# fits


@dataclasses.dataclass
class Fit:
    model: str
    axis: str  # roll, pitch or joint
    params: Dict[str, float]
    ci95: Dict[str, float]  # half widths
    rmse_deg: Dict[str, float]  # open_all, open_heldout, closed_all, closed_heldout, open_fit
    success: bool = True
    message: str = ""


PARAM_NAMES = {"first_order": ("a", "b"), "first_order_delay": ("a", "b", "delay"), "time_delay": ("delay",)}


def _axes(axis: str) -> Tuple[int, ...]:
    return {"roll": (0,), "pitch": (1,), "joint": (0, 1)}[axis]


def _residuals(model, p, segs, axes, h):
    return np.concatenate([predict(model, p, s, a, h) - s.y[:, a] for s in segs for a in axes])


def _rmse_deg(model, p, segs, axes, h, closed_loop=False) -> float:
    if not segs:
        return float("nan")
    r = np.concatenate([predict(model, p, s, a, h, closed_loop) - s.y[:, a] for s in segs for a in axes])
    return float(np.sqrt(np.mean(r * r)) * DEG)


def _arx_start(segs, axes, h) -> Tuple[float, float]:
    """One-step least squares y_{k+1} = alpha y_k + beta u_k, turned into (a, b): the start of the
    output-error fit."""
    Y, X = [], []
    for s in segs:
        for a in axes:
            Y.append(s.y[1:, a])
            X.append(np.column_stack([s.y[:-1, a], s.u[:-1, a]]))
    Y, X = np.concatenate(Y), np.vstack(X)
    (alpha, beta), *_ = np.linalg.lstsq(X, Y, rcond=None)
    if not 0.0 < alpha < 1.0:
        return -8.0, 8.0
    a = math.log(alpha) / h
    return a, beta * a / (alpha - 1.0)


def _confidence(res, n_params: int) -> np.ndarray:
    """95 % half widths from the Gauss-Newton covariance s^2 (J^T J)^-1, with the sample count
    reduced for the residuals' lag-1 autocorrelation rho (n_eff = n (1 - rho) / (1 + rho)): the
    output-error residuals of a log are far from white, and the plain formula would be too narrow."""
    r, J = res.fun, res.jac
    n = len(r)
    rho = float(np.corrcoef(r[:-1], r[1:])[0, 1]) if n > 3 and np.std(r) > 0 else 0.0
    rho = min(max(rho, 0.0), 0.999)
    inflate = (1 + rho) / (1 - rho)
    s2 = float(r @ r) / max(n - n_params, 1)
    try:
        cov = np.linalg.inv(J.T @ J) * s2 * inflate
    except np.linalg.LinAlgError:
        return np.full(n_params, float("inf"))
    return 1.96 * np.sqrt(np.clip(np.diag(cov), 0, None))


def fit_model(model: str, axis: str, fit_segs: List[Segment], held_segs: List[Segment], h: float,
              start: Optional[Sequence[float]] = None) -> Fit:
    """Least squares on the simulated response of `model` over the fitting segments, from `start`
    (the per-axis fits start from the joint one) or from the start values below."""
    from scipy.optimize import least_squares

    axes = _axes(axis)
    fun = lambda p: _residuals(model, p, fit_segs, axes, h)  # noqa: E731
    bounds_of = {"first_order": ([-1e3, 1e-3], [-1e-3, 1e3]), "first_order_delay": ([-1e3, 1e-3, 0.0], [-1e-3, 1e3, MAX_INPUT_DELAY]),
                 "time_delay": ([GAMMA_RANGE[0]], [GAMMA_RANGE[1]])}
    if start is not None:
        p0, bounds = list(start), bounds_of[model]
    elif model == "time_delay":
        grid = np.geomspace(GAMMA_RANGE[0] * 2, GAMMA_RANGE[1], 60)
        cost = [np.sum(fun([g]) ** 2) for g in grid]
        p0 = [grid[int(np.argmin(cost))]]
        bounds = ([GAMMA_RANGE[0]], [GAMMA_RANGE[1]])
    else:
        a0, b0 = _arx_start(fit_segs, axes, h)
        a0 = min(a0, -0.05)
        b0 = max(b0, 0.05)
        if model == "first_order":
            p0, bounds = [a0, b0], ([-1e3, 1e-3], [-1e-3, 1e3])
        else:
            # the delay: the best of a coarse grid (a, b refitted at each, on every 4th residual:
            # this only picks the start), then all three together on all of them
            best = None
            for d in np.arange(0.0, 0.2001, 0.01):
                r = least_squares(lambda q: _residuals(model, [q[0], q[1], d], fit_segs, axes, h)[::4], [a0, b0],
                                  bounds=([-1e3, 1e-3], [-1e-3, 1e3]), x_scale=[10, 10], max_nfev=60)
                if best is None or r.cost < best[0]:
                    best = (r.cost, [r.x[0], r.x[1], d])
            p0 = best[1]
            bounds = ([-1e3, 1e-3, 0.0], [-1e-3, 1e3, MAX_INPUT_DELAY])
    x_scale = {"first_order": [10, 10], "first_order_delay": [10, 10, 0.01], "time_delay": [0.01]}[model]
    res = least_squares(fun, p0, bounds=bounds, x_scale=x_scale, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=400)
    p = res.x
    ci = _confidence(res, len(p))
    names = PARAM_NAMES[model]
    rmse = {
        "open_fit": _rmse_deg(model, p, fit_segs, axes, h),
        "open_heldout": _rmse_deg(model, p, held_segs, axes, h),
        "closed_fit": _rmse_deg(model, p, fit_segs, axes, h, True),
        "closed_heldout": _rmse_deg(model, p, held_segs, axes, h, True),
    }
    # a parameter at its search bound is not a fit (a delay of 0 is: no delay)
    at_bound = [n for n, v, lo, hi in zip(names, p, *bounds)
                if (abs(v - lo) < 1e-9 * max(1, abs(lo)) and not (n == "delay" and lo == 0.0))
                or abs(v - hi) < 1e-9 * max(1, abs(hi))]
    ok = bool(res.success) and not at_bound and all(np.isfinite(p))
    msg = "" if ok else (f"at the search bound: {', '.join(at_bound)}" if at_bound else res.message)
    return Fit(model, axis, dict(zip(names, map(float, p))), dict(zip(names, map(float, ci))), rmse, ok, msg)


@dataclasses.dataclass
class Identification:
    log: AttitudeLog
    holdout: float
    fit_segments: List[Segment]
    held_segments: List[Segment]
    fits: Dict[Tuple[str, str], Fit]
    seed_delay: float  # (2.11): argmin of sum |phi - phi_des(t - t_d)| + |theta - ...|
    rmse_all: Dict[Tuple[str, str], Dict[str, float]]

    def fit(self, model: str, axis: str = "joint") -> Fit:
        return self.fits[(model, axis)]

    @property
    def winner(self) -> str:
        """The model with the smaller open-loop RMSE on the held-out part (over the whole log when
        nothing is held out), of the two the scenario offers: first_order or time_delay."""
        key = "open_heldout" if self.held_segments else "open_all"
        fo, td = self.rmse_all[("first_order", "joint")][key], self.rmse_all[("time_delay", "joint")][key]
        return "time_delay" if td < fo else "first_order"


def seed_delay_estimate(segs: List[Segment], h: float, max_delay: float = 0.5) -> float:
    """Seed (2.11): the shift t_d minimizing sum(|phi - phi_des(t - t_d)| + |theta - theta_des(t - t_d)|)
    over the grid multiples of h (brute force, as the seed's Fig. 2.4)."""
    best, arg = float("inf"), 0.0
    for n in range(0, int(max_delay / h) + 1):
        c = sum(np.abs(s.y[n:] - s.u[: len(s.u) - n]).sum() / max(len(s.u) - n, 1) for s in segs if len(s.u) > n)
        if c < best:
            best, arg = c, n * h
    return arg


def identify(log: AttitudeLog, holdout: float = 0.3, models: Sequence[str] = MODELS) -> Identification:
    """Fits every model per axis and jointly on the first (1 - holdout) of the log; RMSE over the
    fitting part, the held-out part and the whole log, open and closed loop."""
    fit_segs, held_segs = split(log, holdout)
    if not fit_segs:
        raise IdentifyError(f"{log.source}: nothing left to fit after holding out {holdout:.0%}")
    u = np.vstack([s.u for s in fit_segs])
    spread = float(np.max(np.std(u, axis=0)))
    if spread < MIN_SETPOINT_SPREAD:
        raise IdentifyError(f"{log.source}: the attitude setpoints hardly change in the fitted part (standard deviation "
                            f"{spread * DEG:.3f} deg, at least {MIN_SETPOINT_SPREAD * DEG:.2f} deg needed): nothing to "
                            f"identify (fit failed; choose a part with manoeuvres, --from/--to)", 1)
    fits, rmse_all = {}, {}
    for model in models:
        for axis in ("joint", "roll", "pitch"):
            start = None if axis == "joint" else list(fits[(model, "joint")].params.values())
            f = fit_model(model, axis, fit_segs, held_segs, log.h, start)
            p = np.array(list(f.params.values()))
            f.rmse_deg["open_all"] = _rmse_deg(model, p, log.segments, _axes(axis), log.h)
            f.rmse_deg["closed_all"] = _rmse_deg(model, p, log.segments, _axes(axis), log.h, True)
            fits[(model, axis)] = f
            rmse_all[(model, axis)] = f.rmse_deg
    return Identification(log, holdout, fit_segs, held_segs, fits, seed_delay_estimate(fit_segs, log.h), rmse_all)


# -------------------------------------------------------------------------------------------------
# report, YAML, plot


def _fmt_param(name: str, v: float, ci: float) -> str:
    if name == "delay":
        return f"{name} = {v * 1e3:.1f} +- {ci * 1e3:.1f} ms"
    return f"{name} = {v:.3f} +- {ci:.3f} 1/s"


def report(idn: Identification) -> str:
    """The Table 2.2-like text report."""
    log = idn.log
    fit_s = sum(s.duration for s in idn.fit_segments)
    held_s = sum(s.duration for s in idn.held_segments)
    lines = [
        f"slung identify: {log.source} ({log.kind}), {log.duration:.1f} s in {len(log.segments)} segment(s) "
        f"at {1 / log.h:.0f} Hz; fitted on {fit_s:.1f} s, held out {held_s:.1f} s",
    ]
    lines += [f"  {n}" for n in log.notes]
    lines.append("  roll~, pitch~: yaw-compensated (seed (2.10)); least squares on the simulated (open-loop) response")
    lines.append("")
    head = f"{'model':<24} {'axis':<6} {'parameters (95 % CI)':<52} {'open-loop RMSE [deg]':>22}   {'closed-loop RMSE [deg]':>22}"
    sub = f"{'':<24} {'':<6} {'':<52} {'log':>10} {'held-out':>11}   {'log':>10} {'held-out':>11}"
    lines += [head, sub, "-" * len(head)]
    for model in MODELS:
        for axis in AXES:
            f = idn.fits.get((model, axis))
            if f is None:
                continue
            ps = ", ".join(_fmt_param(n, f.params[n], f.ci95[n]) for n in f.params)
            if not f.success:
                ps += f"  [{f.message}]"
            r = f.rmse_deg
            lines.append(f"{MODEL_TITLES[model] if axis == 'roll' else '':<24} {axis:<6} {ps:<52} "
                         f"{r['open_all']:>10.4f} {r['open_heldout']:>11.4f}   {r['closed_all']:>10.4f} {r['closed_heldout']:>11.4f}")
    lines.append("")
    fo, td = idn.fit("first_order"), idn.fit("time_delay")
    lines.append(f"seed (2.11) delay estimate (shift of the setpoints): {idn.seed_delay * 1e3:.1f} ms")
    key = "open_heldout" if idn.held_segments else "open_all"
    lines.append(f"better open-loop prediction ({'held-out part' if idn.held_segments else 'whole log'}, joint): "
                 f"{idn.winner} ({td.rmse_deg[key]:.4f} deg time-delay vs {fo.rmse_deg[key]:.4f} deg first-order)")
    lines.append(f"static gain of the first-order fit -b/a = {-fo.params['b'] / fo.params['a']:.4f}")
    return "\n".join(lines)


def scenario_block(idn: Identification) -> str:
    """The YAML to paste into a scenario's `vehicle` section: attitude_response {a, b, delay}
    from the joint fits (the first-order model (2.9) and gamma_h of the time-delay model (2.8))."""
    fo, td = idn.fit("first_order"), idn.fit("time_delay")
    a, b, delay = fo.params["a"], fo.params["b"], td.params["delay"]
    for f in (fo, td):
        if not f.success:
            raise IdentifyError(f"{idn.log.source}: the joint {MODEL_TITLES[f.model]} fit failed ({f.message})", 1)
    if not (a < 0 and b > 0):
        raise IdentifyError(f"{idn.log.source}: the first-order fit is not a stable response (a = {a:.4g}, b = {b:.4g}); "
                            "the log may not excite the attitude (fit failed)", 1)
    if not (0 < delay <= 1.0):
        raise IdentifyError(f"{idn.log.source}: the time-delay fit gave gamma = {delay:.4g} s, outside (0, 1] s (fit failed)", 1)
    key = "open_heldout" if idn.held_segments else "open_all"
    where = "held-out part" if idn.held_segments else "whole log"
    lines = [
        f"# slung identify {os.path.basename(idn.log.source)}: {idn.log.duration:.1f} s at {1 / idn.log.h:.0f} Hz, "
        f"joint roll/pitch fits (docs/identify.md)",
        f"# first-order (2.9): a = {a:.4f} +- {fo.ci95['a']:.4f}, b = {b:.4f} +- {fo.ci95['b']:.4f} 1/s (95 % CI); "
        f"open-loop RMSE {fo.rmse_deg[key]:.4f} deg ({where})",
        f"# time-delay (2.8): delay = {delay:.4f} +- {td.ci95['delay']:.4f} s; open-loop RMSE {td.rmse_deg[key]:.4f} deg ({where})",
        f"# better open-loop prediction: {idn.winner}",
        "# Paste into the scenario's vehicle mapping (keep its mass, radius, height).",
        "vehicle:",
        f"  attitude_response: {{a: {a:.6g}, b: {b:.6g}, delay: {delay:.6g}}}",
    ]
    if idn.winner == "time_delay":
        lines.append("  # attitude_model: time_delay   # to plan and fly with the time-delay model (docs/model_time_delay.md)")
    if delay < 0.0375:
        lines.append("  # (with attitude_model: time_delay the delay must be >= 0.75 x planner.dt and controller.dt)")
    return "\n".join(lines) + "\n"


def plot(idn: Identification, path: str) -> None:
    """Measured against predicted (open loop, joint fits) roll~ and pitch~ with the setpoint, and
    each model's prediction error; the held-out part shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(4, 1, figsize=(11, 9), sharex=True, gridspec_kw={"height_ratios": [3, 3, 1.6, 1.6]})
    colors = {"first_order": "tab:green", "first_order_delay": "tab:purple", "time_delay": "tab:blue"}
    segs = [(s, False) for s in idn.fit_segments] + [(s, True) for s in idn.held_segments]
    for axis in (0, 1):
        ax, ax_e = axs[axis], axs[2 + axis]
        for k, (s, held) in enumerate(segs):
            first = k == 0
            ax.plot(s.t, s.u[:, axis] * DEG, color="tab:red", lw=0.8, label="setpoint" if first else None)
            ax.plot(s.t, s.y[:, axis] * DEG, color="k", lw=1.0, label="measured" if first else None)
            for model, c in colors.items():
                f = idn.fits.get((model, "joint"))
                if f is None:
                    continue
                yp = predict(model, np.array(list(f.params.values())), s, axis, idn.log.h)
                label = f"{MODEL_TITLES[model]} ({f.rmse_deg['open_all']:.3f} deg)" if first else None
                ax.plot(s.t, yp * DEG, color=c, lw=0.8, label=label)
                ax_e.plot(s.t, (yp - s.y[:, axis]) * DEG, color=c, lw=0.6)
        name = ("roll~", "pitch~")[axis]
        ax.set_ylabel(f"{name} [deg]")
        ax_e.set_ylabel(f"{name} error\n[deg]")
        for a in (ax, ax_e):
            a.grid(alpha=0.3)
            if idn.held_segments:
                a.axvspan(idn.held_segments[0].t[0], idn.held_segments[-1].t[-1], color="0.92", zorder=0,
                          label="held out" if a is axs[0] else None)
    axs[0].legend(loc="upper right", fontsize=8, ncol=3)
    axs[0].set_title(f"{os.path.basename(idn.log.source)}: measured vs predicted (open loop from the first sample, "
                     f"joint fits; RMSE over the log)")
    axs[3].set_xlabel("t [s]")
    fig.tight_layout()
    tmp = f"{path}.tmp.{os.getpid()}.png"
    try:
        fig.savefig(tmp, dpi=100)
        os.replace(tmp, path)
    except OSError as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise IdentifyError(f"{path}: cannot write the plot: {e.strerror}", 3) from None
    finally:
        plt.close(fig)


def to_json(idn: Identification) -> dict:
    """The report as a dict (``--json``)."""
    return {
        "source": idn.log.source,
        "kind": idn.log.kind,
        "rate_hz": 1.0 / idn.log.h,
        "duration_s": idn.log.duration,
        "holdout": idn.holdout,
        "seed_delay_s": idn.seed_delay,
        "winner": idn.winner,
        "fits": [_finite_or_none(dataclasses.asdict(f)) for f in idn.fits.values()],
    }


def _finite_or_none(x):
    """NaN (an RMSE over an empty held-out part) as null: JSON has no NaN."""
    if isinstance(x, dict):
        return {k: _finite_or_none(v) for k, v in x.items()}
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


# -------------------------------------------------------------------------------------------------
# command line


def _write_text(path: str, text: str) -> None:
    tmp = f"{path}.tmp.{os.getpid()}"
    try:
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except OSError as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise IdentifyError(f"{path}: cannot write: {e.strerror}", 3) from None


def _check_output(path: str, option: str, log_path: str) -> None:
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise IdentifyError(f"{option}: folder '{d}' does not exist")
    if os.path.isdir(path):
        raise IdentifyError(f"{option}: '{path}' is a folder, not a file")
    if os.path.exists(path) and os.path.exists(log_path) and os.path.samefile(path, log_path):
        raise IdentifyError(f"{option}: '{path}' is the input file itself (it would be overwritten)")


def main(argv: Optional[Sequence[str]] = None, prog: str = "slung-identify") -> int:
    ap = argparse.ArgumentParser(
        prog=prog,
        description="Identify the attitude response (first-order model (2.9), time-delay model (2.8)) from a "
                    "PX4 ULog or a CSV log and write the scenario block vehicle.attitude_response (docs/identify.md).")
    ap.add_argument("log", help="PX4 ULog (.ulg) or CSV with the header t,roll,pitch,roll_des,pitch_des")
    ap.add_argument("-o", "--output", default="attitude.yaml", help="YAML block to write (default attitude.yaml)")
    ap.add_argument("--plot", help="PNG of measured vs predicted attitude (default: the output's name with .png)")
    ap.add_argument("--no-plot", action="store_true", help="write no plot")
    ap.add_argument("--json", help="also write the report as JSON")
    ap.add_argument("--from", dest="t_from", type=float, help="start of the segment [s from the log's start]")
    ap.add_argument("--to", dest="t_to", type=float, help="end of the segment [s]")
    ap.add_argument("--all", action="store_true", help="ULog: use the landed parts too (default: airborne only)")
    ap.add_argument("--holdout", type=float, default=0.3, help="fraction of the log held out for validation (default 0.3)")
    ap.add_argument("--rate", type=float, help="resampling rate [Hz] (default: the log's)")
    try:
        args = ap.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    try:
        plot_path = None if args.no_plot else (args.plot or os.path.splitext(args.output)[0] + ".png")
        for path, opt in ((args.output, "--output"), (plot_path, "--plot"), (args.json, "--json")):
            if path:
                _check_output(path, opt, args.log)
        if plot_path and os.path.abspath(plot_path) == os.path.abspath(args.output):
            raise IdentifyError(f"--plot: '{plot_path}' is also the --output file")
        log = read_log(args.log, t_from=args.t_from, t_to=args.t_to, rate=args.rate, airborne_only=not args.all)
        idn = identify(log, holdout=args.holdout)
        text = report(idn)
        block = scenario_block(idn)
        print(text)
        _write_text(args.output, block)
        print(f"wrote {args.output}")
        if plot_path:
            plot(idn, plot_path)
            print(f"wrote {plot_path}")
        if args.json:
            import json

            _write_text(args.json, json.dumps(to_json(idn), indent=2) + "\n")
            print(f"wrote {args.json}")
        return 0
    except IdentifyError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.code


if __name__ == "__main__":  # python -m slung.identify
    sys.exit(main(prog=os.environ.get("SLUNG_IDENTIFY_PROG", "slung-identify")))
