"""Attitude identification (slung.identify, docs/identify.md; seed 2.1.3, Table 2.2).

1. Logs of known systems with noise: a first-order system (a, b within 2 %), a first-order system
   with an injected pure delay of 10-30 ms and a pure delay (delays within 5 ms).
2. Logs of the truth model (rigid body, flight controller, setpoint delay: slung.fly_attitude_commands)
   under multisine setpoints, at a 40 deg heading (so that (2.10) matters), with sensor noise,
   written as CSV and as ULog (ulog_fixture.py, from the published format) with ground time before
   and after the flight: both models' RMSE against the noiseless truth, which one wins, and the
   fitted first-order model against a brute-force grid search.
3. The command line: `slung identify` (the C++ program forwarding here) writes a YAML block that
   pasted into examples/gap.yaml plans with `slung plan`; bad files get clear errors and exit codes.
"""

import json
import math
import os
import sys

import numpy as np
import pytest
from scipy import signal

import slung
from slung import identify as ident
from conftest import EXAMPLES, run_cli
from ulog_fixture import write_ulog

NOISE = 0.003  # [rad] attitude sensor noise (the simulator's default noise_attitude)
RATE = 100.0  # [Hz] setpoint rate of the fixtures
PRINT = os.environ.get("SLUNG_IDENTIFY_PRINT") == "1"  # print the numbers docs/identify.md quotes


def multisine(t, seed, amplitude_deg=8.0):
    """Sum of sines at 0.1-2.4 Hz with random phases, scaled to `amplitude_deg` peak, faded in over
    the first second (like the seed's circular flights, but exciting a band)."""
    rng = np.random.default_rng(seed)
    freqs = np.array([0.1, 0.2, 0.35, 0.5, 0.8, 1.2, 1.7, 2.4])
    ph = rng.uniform(0, 2 * np.pi, len(freqs))
    s = sum(np.sin(2 * np.pi * f * t + p) / (1 + f) for f, p in zip(freqs, ph))
    s *= np.radians(amplitude_deg) / np.max(np.abs(s))
    fade = np.clip(t, 0, 1)
    return s * fade * fade * (3 - 2 * fade)


def first_order_log(a, b, u, h, delay=0.0, pure_delay=False, seed=0, fine=1e-3):
    """Exact zero-order-hold simulation on a 1 ms grid (scipy.signal.cont2discrete, independent of
    slung.identify's own discretization) of y' = a y + b u(t - delay) (or y = u(t - delay)),
    sampled at the command times, plus noise."""
    per = int(round(h / fine))
    n_d = int(round(delay / fine))
    uf = np.repeat(u, per)
    ud = np.concatenate([np.full(n_d, uf[0]), uf[: len(uf) - n_d]])
    if pure_delay:
        yf = ud
    else:
        Ad, Bd, *_ = signal.cont2discrete((np.array([[a]]), np.array([[b]]), np.eye(1), np.zeros((1, 1))), fine, "zoh")
        yf, _ = signal.lfilter([Bd[0, 0]], [1, -Ad[0, 0]], ud[:-1], zi=[Ad[0, 0] * 0.0])
        yf = np.concatenate([[0.0], yf])
    y = yf[::per]
    return y + np.random.default_rng(seed).normal(0, NOISE, len(y))


def csv_text(columns):
    names = list(columns)
    rows = [",".join(names)]
    for vals in zip(*columns.values()):
        rows.append(",".join(f"{v:.9g}" for v in vals))
    return "\n".join(rows) + "\n"


def write_csv(path, t, y, u):
    """Two axes, already yaw-compensated (no yaw column); an extra column and a shuffled order."""
    path.write_text(csv_text({"pitch_des": u[:, 1], "t": t, "roll": y[:, 0], "battery": np.ones_like(t),
                              "roll_des": u[:, 0], "pitch": y[:, 1]}))


# -------------------------------------------------------------------------------------------------
# 1. known systems


@pytest.fixture(scope="module")
def synthetic_inputs():
    h = 1 / RATE
    t = np.arange(0, 60, h)
    return t, np.column_stack([multisine(t, 1), multisine(t, 2)])


def test_first_order_system_recovered_within_2_percent(synthetic_inputs, tmp_path):
    t, u = synthetic_inputs
    a, b = -7.904, 7.979  # seed Table 4.1
    y = np.column_stack([first_order_log(a, b, u[:, i], 1 / RATE, seed=10 + i) for i in range(2)])
    write_csv(tmp_path / "fo.csv", t, y, u)
    idn = ident.identify(ident.read_csv(str(tmp_path / "fo.csv")))
    for axis in ("roll", "pitch", "joint"):
        f = idn.fit("first_order", axis)
        assert f.success, f.message
        assert abs(f.params["a"] / a - 1) < 0.02 and abs(f.params["b"] / b - 1) < 0.02, (axis, f.params)
        # the 95 % interval is honest: it holds the truth, and it is not vacuous
        assert abs(f.params["a"] - a) < f.ci95["a"] < 0.1 * abs(a), (axis, f.params, f.ci95)
    # the open-loop error is the noise: the model is exact
    assert idn.fit("first_order").rmse_deg["open_heldout"] < 1.1 * math.degrees(NOISE)
    if PRINT:
        print("\n" + ident.report(idn))


@pytest.mark.parametrize("delay", [0.010, 0.020, 0.030])
def test_injected_delay_recovered_within_5_ms(synthetic_inputs, tmp_path, delay):
    t, u = synthetic_inputs
    a, b = -7.904, 7.979
    # a first-order system with the delay on top: the first-order + delay fit
    y = np.column_stack([first_order_log(a, b, u[:, i], 1 / RATE, delay=delay, seed=20 + i) for i in range(2)])
    write_csv(tmp_path / "fod.csv", t, y, u)
    idn = ident.identify(ident.read_csv(str(tmp_path / "fod.csv")), models=("first_order", "first_order_delay"))
    f = idn.fit("first_order_delay")
    assert abs(f.params["delay"] - delay) < 0.005, f.params
    assert abs(f.params["a"] / a - 1) < 0.02 and abs(f.params["b"] / b - 1) < 0.02, f.params
    # and it predicts better than the first-order model without the delay
    assert f.rmse_deg["open_heldout"] < idn.fit("first_order").rmse_deg["open_heldout"]
    if PRINT:
        print(f"\ninjected {delay * 1e3:.0f} ms on the first-order system: first-order + delay fit "
              f"{f.params['delay'] * 1e3:.2f} ms (a {f.params['a']:.3f}, b {f.params['b']:.3f})")


@pytest.mark.parametrize("delay", [0.010, 0.020, 0.030])
def test_pure_delay_recovered_within_5_ms_by_the_time_delay_model(tmp_path, delay):
    """y(t) = y_des(t - delay), logged at 250 Hz (PX4's attitude rate): the time-delay model (2.8)
    in its Pade form, the model whose only parameter is the delay."""
    h = 0.004
    t = np.arange(0, 60, h)
    u = np.column_stack([multisine(t, 3), multisine(t, 4)])
    y = np.column_stack([first_order_log(0, 0, u[:, i], h, delay=delay, pure_delay=True, seed=30 + i) for i in range(2)])
    write_csv(tmp_path / "td.csv", t, y, u)
    idn = ident.identify(ident.read_csv(str(tmp_path / "td.csv")), models=("first_order", "time_delay"))
    g = idn.fit("time_delay")
    assert g.success and abs(g.params["delay"] - delay) < 0.005, g.params
    assert abs(idn.seed_delay - delay) <= h  # seed (2.11), on the log's grid
    assert idn.winner == "time_delay"
    if PRINT:
        print(f"\npure delay {delay * 1e3:.0f} ms: time-delay fit {g.params['delay'] * 1e3:.2f} +- "
              f"{g.ci95['delay'] * 1e3:.2f} ms, seed (2.11) {idn.seed_delay * 1e3:.0f} ms")


# -------------------------------------------------------------------------------------------------
# 2. the truth model


YAW = math.radians(40.0)
GROUND = (5.0, 3.0)  # [s] landed before and after the flight (ULog fixture)


def quat_mul(p, q):
    pw, px, py, pz = p.T
    qw, qx, qy, qz = q.T
    return np.stack([pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw], axis=1)


def euler_from_quat(q):
    w, x, y, z = q.T
    return (np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)), np.arcsin(np.clip(2 * (w * y - z * x), -1, 1)),
            np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def quat_from_euler(r, p, y):
    cr, sr, cp, sp, cy, sy = (np.cos(r / 2), np.sin(r / 2), np.cos(p / 2), np.sin(p / 2), np.cos(y / 2), np.sin(y / 2))
    return np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy], axis=1)


@pytest.fixture(scope="module")
def truth():
    """60 s of the truth model under multisine Euler setpoints at 100 Hz (yaw 40 deg)."""
    sc = slung.load_scenario(EXAMPLES / "gap.yaml")
    h = 1 / RATE
    tc = np.arange(0, 60, h)
    roll, pitch = multisine(tc, 5), multisine(tc, 6)
    yaw = np.full_like(tc, YAW)
    log = slung.fly_attitude_commands(sc, h, roll, pitch, yaw)
    q = log["attitude_wxyz"]
    rng = np.random.default_rng(7)
    rot = rng.normal(0, NOISE, (len(q), 3))  # small body rotations: the sensor noise
    dq = np.column_stack([np.ones(len(q)), 0.5 * rot])
    q_noisy = quat_mul(q, dq / np.linalg.norm(dq, axis=1, keepdims=True))
    return dict(scenario=sc, tc=tc, roll_des=roll, pitch_des=pitch, yaw_des=yaw, t=log["t"], q=q, q_noisy=q_noisy,
                roll_t=log["roll_t"], pitch_t=log["pitch_t"])


def truth_csv(tr, path):
    """At the command times: t_k = k / 100 s is after truth step 10 k (sample index 10 k - 1)."""
    idx = np.arange(1, len(tr["tc"])) * 10 - 1
    t = tr["t"][idx]
    r, p, y = euler_from_quat(tr["q_noisy"][idx])
    path.write_text(csv_text({"yaw": y, "t": t, "roll": r, "pitch": p, "roll_des": tr["roll_des"][1:],
                              "pitch_des": tr["pitch_des"][1:], "yaw_des": tr["yaw_des"][1:], "thrust": np.zeros_like(t)}))
    return t, np.column_stack([tr["roll_t"][idx], tr["pitch_t"][idx]])


def truth_ulog(tr, path):
    """vehicle_attitude at 250 Hz, vehicle_attitude_setpoint (q_d) at 100 Hz, landed for GROUND[0] s
    before the flight and GROUND[1] s after (level, setpoint level), microsecond timestamps."""
    t0_us = 1_000_000
    pre, post = GROUND
    q_level = quat_from_euler(np.zeros(1), np.zeros(1), np.full(1, YAW))[0]
    att, sp, land = [], [], []
    for t in np.arange(0, pre, 0.004):
        att.append((t0_us + int(round(t * 1e6)), *q_level))
    for t in np.arange(0, pre, 0.01):
        sp.append((t0_us + int(round(t * 1e6)), 0.0, 0.0, YAW, *q_level, 0.0, 0.0, -0.1))
    idx = np.arange(3, len(tr["t"]), 4)  # every 4th truth step: 250 Hz
    for i in idx:
        att.append((t0_us + int(round((pre + tr["t"][i]) * 1e6)), *tr["q_noisy"][i]))
    qd = quat_from_euler(tr["roll_des"], tr["pitch_des"], tr["yaw_des"])
    for k, t in enumerate(tr["tc"]):
        sp.append((t0_us + int(round((pre + t) * 1e6)), tr["roll_des"][k], tr["pitch_des"][k], tr["yaw_des"][k], *qd[k],
                   0.0, 0.0, -0.5))
    end = pre + tr["t"][-1]
    for t in np.arange(0.004, post, 0.004):
        att.append((t0_us + int(round((end + t) * 1e6)), *q_level))
    land = [(t0_us, True), (t0_us + int(round(pre * 1e6)), False), (t0_us + int(round((end + 0.002) * 1e6)), True)]
    write_ulog(path, t0_us, {
        "vehicle_attitude": (["uint64_t timestamp", "float[4] q"], att),
        "vehicle_attitude_setpoint": (["uint64_t timestamp", "float roll_body", "float pitch_body", "float yaw_body",
                                       "float[4] q_d", "float[3] thrust_body"], sp),
        "vehicle_land_detected": (["uint64_t timestamp", "bool landed"], land),
    })
    return t0_us


def rmse_vs_truth(idn, model, t_truth, y_truth, t_offset=0.0):
    """Open-loop prediction of the joint fit over each segment of the log, against the noiseless
    truth at the same times [deg]."""
    f = idn.fit(model)
    p = np.array(list(f.params.values()))
    errs = []
    for s in idn.log.segments:
        yt = np.column_stack([np.interp(s.t - t_offset, t_truth, y_truth[:, j]) for j in range(2)])
        s_true = ident.Segment(s.t, yt, s.u)
        for axis in (0, 1):
            errs.append(ident.predict(model, p, s_true, axis, idn.log.h) - yt[:, axis])
    e = np.concatenate(errs)
    return float(np.sqrt(np.mean(e * e)) * ident.DEG)


def test_yaw_compensation_agrees_with_the_simulator(truth):
    r, p = ident.tilt_from_quaternion(truth["q"])
    np.testing.assert_allclose(r, truth["roll_t"], atol=1e-12)
    np.testing.assert_allclose(p, truth["pitch_t"], atol=1e-12)
    er, ep, ey = euler_from_quat(truth["q"])
    r2, p2 = ident.tilt_from_euler(er, ep, ey)
    np.testing.assert_allclose(r2, truth["roll_t"], atol=1e-9)
    # at a 40 deg heading the Euler angles are not the yaw-compensated ones
    assert np.max(np.abs(er - truth["roll_t"])) > np.radians(2)


def test_truth_model_logs_csv_and_ulog(truth, tmp_path):
    t_csv, y_csv = truth_csv(truth, tmp_path / "truth.csv")
    truth_ulog(truth, tmp_path / "truth.ulg")
    csv_idn = ident.identify(ident.read_csv(str(tmp_path / "truth.csv")))
    ulog = ident.read_ulog(str(tmp_path / "truth.ulg"))
    # only the airborne part, on the 4 ms clock of the attitude messages
    assert ulog.h == pytest.approx(0.004, rel=1e-6)
    assert abs(ulog.duration - 59.99) < 0.05 and ulog.segments[0].t[0] >= GROUND[0] - 1e-9
    assert ident.read_ulog(str(tmp_path / "truth.ulg"), airborne_only=False).duration > ulog.duration + 7.9
    ulog_idn = ident.identify(ulog)
    y_truth = np.column_stack([truth["roll_t"], truth["pitch_t"]])
    numbers = {}
    for name, idn, off in (("csv", csv_idn, 0.0), ("ulog", ulog_idn, GROUND[0])):
        fo, td = idn.fit("first_order"), idn.fit("time_delay")
        assert fo.success and td.success, (fo.message, td.message)
        rm = {m: rmse_vs_truth(idn, m, truth["t"], y_truth, off) for m in ident.MODELS}
        numbers[name] = (idn, rm)
        # each reduced model predicts the truth to a small fraction of the 8 deg signal
        assert rm["first_order"] < 0.5 and rm["time_delay"] < 0.5, rm
        # the truth's step response has a mean residence time of ~0.12 s (docs/model_time_delay.md):
        # the first-order time constant and the delay are both about that
        assert 0.09 < -1 / fo.params["a"] < 0.15 and 0.09 < td.params["delay"] < 0.15
        assert abs(-fo.params["b"] / fo.params["a"] - 1) < 0.03  # the cascade's static gain is 1
        # the winner is the model with the smaller held-out error; against the noiseless truth
        # the same model is better
        winner_truth = "time_delay" if rm["time_delay"] < rm["first_order"] else "first_order"
        assert idn.winner == winner_truth, (idn.winner, rm)
        # the first-order + delay model is the best of the three (the truth has a 20 ms delay)
        assert rm["first_order_delay"] <= min(rm["first_order"], rm["time_delay"])
    # CSV (100 Hz) and ULog (250 Hz, other sampling) give the same parameters
    a_csv, a_ulog = csv_idn.fit("first_order").params["a"], ulog_idn.fit("first_order").params["a"]
    assert abs(a_csv / a_ulog - 1) < 0.03
    assert abs(csv_idn.fit("time_delay").params["delay"] - ulog_idn.fit("time_delay").params["delay"]) < 0.005
    if PRINT:
        for name, (idn, rm) in numbers.items():
            print(f"\n{ident.report(idn)}\nRMSE against the noiseless truth [deg]: "
                  + ", ".join(f"{m} {v:.4f}" for m, v in rm.items()))


def test_first_order_fit_is_as_good_as_a_brute_force_search(truth, tmp_path):
    truth_csv(truth, tmp_path / "truth.csv")
    log = ident.read_csv(str(tmp_path / "truth.csv"))
    idn = ident.identify(log, models=("first_order",))
    fit_segs = idn.fit_segments
    fitted = idn.fit("first_order").rmse_deg["open_fit"]
    best = math.inf
    for tau in np.linspace(0.05, 0.25, 41):  # time constant [s]
        for gain in np.linspace(0.9, 1.1, 41):
            a = -1 / tau
            rm = ident._rmse_deg("first_order", np.array([a, -gain * a]), fit_segs, (0, 1), log.h)
            best = min(best, rm)
    assert fitted <= 1.2 * best, (fitted, best)
    # and least squares is at least as good as the grid's best point (the grid is 5 ms x 0.5 % apart)
    assert fitted <= best * (1 + 1e-9)
    if PRINT:
        print(f"\nfirst-order open-loop RMSE on the fitting part: least squares {fitted:.5f} deg, grid best {best:.5f} deg")


# -------------------------------------------------------------------------------------------------
# 3. the command line


def identify_cli(*args):
    env = dict(os.environ, SLUNG_PYTHON=sys.executable)
    return run_cli("identify", *args, env=env)


def paste_into_gap(block: str, time_delay: bool) -> str:
    """What a user does: replace the vehicle mapping of examples/gap.yaml by the written block,
    keeping the vehicle's mass, radius and height."""
    gap = (EXAMPLES / "gap.yaml").read_text()
    line = next(l for l in gap.splitlines() if l.startswith("vehicle:"))
    lines = block.splitlines()
    i = lines.index("vehicle:")
    body = "\n".join(lines[i:]).replace("vehicle:", "vehicle:\n  mass: 2.473\n  radius: 0.35\n  height: 0.3", 1)
    if time_delay:
        body = body.replace("  # attitude_model: time_delay", "  attitude_model: time_delay") \
            if "# attitude_model" in body else body + "\n  attitude_model: time_delay"
    return gap.replace(line, body)


def test_cli_writes_a_block_that_slung_plan_accepts(truth, tmp_path):
    truth_ulog(truth, tmp_path / "flight.ulg")
    out = tmp_path / "attitude.yaml"
    p = identify_cli(tmp_path / "flight.ulg", "-o", out, "--json", tmp_path / "report.json")
    assert p.returncode == 0, p.stderr
    assert "open-loop RMSE" in p.stdout and "closed-loop RMSE" in p.stdout and "held-out" in p.stdout
    png = tmp_path / "attitude.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20000
    block = out.read_text()
    assert "attitude_response: {a: -" in block
    for time_delay in (False, True):
        sc_path = tmp_path / f"gap_identified_{time_delay}.yaml"
        sc_path.write_text(paste_into_gap(block, time_delay))
        sc = slung.load_scenario(sc_path)
        assert sc.attitude_model == ("time_delay" if time_delay else "first_order")
        d = sc.to_dict()["vehicle"]["attitude_response"]
        fit = json.loads((tmp_path / "report.json").read_text())
        joint = {(f["model"], f["axis"]): f for f in fit["fits"]}
        assert d["a"] == pytest.approx(joint[("first_order", "joint")]["params"]["a"], rel=1e-5)
        assert d["delay"] == pytest.approx(joint[("time_delay", "joint")]["params"]["delay"], rel=1e-5)
        r = run_cli("plan", sc_path, "-o", tmp_path / "plan.json")
        assert r.returncode == 0, r.stdout + r.stderr


def test_console_script_entry_point(tmp_path, synthetic_inputs):
    t, u = synthetic_inputs
    y = np.column_stack([first_order_log(-8.0, 8.0, u[:, i], 1 / RATE, seed=40 + i) for i in range(2)])
    write_csv(tmp_path / "log.csv", t, y, u)
    rc = ident.main([str(tmp_path / "log.csv"), "-o", str(tmp_path / "a.yaml"), "--no-plot", "--from", "10", "--to", "50",
                     "--holdout", "0", "--json", str(tmp_path / "r.json")])
    assert rc == 0 and not (tmp_path / "a.png").exists()
    assert "vehicle:" in (tmp_path / "a.yaml").read_text()
    report = json.loads((tmp_path / "r.json").read_text())  # strict JSON: no NaN for the empty held-out part
    assert abs(report["duration_s"] - 40.0) < 0.02 and report["holdout"] == 0
    assert all(f["rmse_deg"]["open_heldout"] is None for f in report["fits"])


@pytest.mark.parametrize("content, code, words", [
    ("t,roll,pitch,roll_des\n0,0,0,0\n", 2, ["bad.csv", "pitch_des"]),
    ("t,roll,pitch,roll_des,pitch_des\n0,0,0,0,0\n0.01,0,x,0,0\n", 2, ["bad.csv", "line 3", "pitch"]),
    ("t,roll,pitch,roll_des,pitch_des\n0,0,0,0,0\n0,0,0,0,0\n", 2, ["bad.csv", "t must increase"]),
    ("", 2, ["bad.csv", "empty"]),
    ("t,roll,pitch,roll_des,pitch_des\n0,0,0,0,0\n0.01,0,0,0,0\n", 2, ["bad.csv", "usable samples"]),
])
def test_bad_csv_files(tmp_path, content, code, words):
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    p = identify_cli(bad, "-o", tmp_path / "a.yaml")
    assert p.returncode == code, p.stderr
    for w in words:
        assert w in p.stderr, p.stderr
    assert not (tmp_path / "a.yaml").exists()


def test_bad_ulog_and_io_errors(tmp_path):
    # a ULog without the setpoint topic
    write_ulog(tmp_path / "noset.ulg", 0, {"vehicle_attitude": (["uint64_t timestamp", "float[4] q"],
                                                              [(i * 4000, 1.0, 0.0, 0.0, 0.0) for i in range(500)])})
    p = identify_cli(tmp_path / "noset.ulg")
    assert p.returncode == 2 and "noset.ulg" in p.stderr and "vehicle_attitude_setpoint" in p.stderr, p.stderr
    # a truncated ULog
    full = (tmp_path / "noset.ulg").read_bytes()
    (tmp_path / "cut.ulg").write_bytes(full[:30])
    p = identify_cli(tmp_path / "cut.ulg", "-o", tmp_path / "a.yaml")
    assert p.returncode == 2 and "cut.ulg" in p.stderr, p.stderr
    # a missing file, an output folder that does not exist, an empty --from/--to window
    p = identify_cli(tmp_path / "nothere.ulg")
    assert p.returncode == 3 and "nothere.ulg" in p.stderr
    p = identify_cli(tmp_path / "noset.ulg", "-o", tmp_path / "no" / "a.yaml")
    assert p.returncode == 2 and "--output" in p.stderr
    good = tmp_path / "good.csv"
    good.write_text(csv_text({"t": np.arange(0, 10, 0.01), "roll": np.zeros(1000), "pitch": np.zeros(1000),
                              "roll_des": np.zeros(1000), "pitch_des": np.zeros(1000)}))
    p = identify_cli(good, "--from", "20", "-o", tmp_path / "a.yaml")
    assert p.returncode == 2 and "--from/--to" in p.stderr, p.stderr
    p = identify_cli(good, "--holdout", "1.5", "-o", tmp_path / "a.yaml")
    assert p.returncode == 2 and "--holdout" in p.stderr, p.stderr
    # a level hover: nothing to identify (exit 1, the fit failed), nothing written
    p = identify_cli(good, "-o", tmp_path / "a.yaml")
    assert p.returncode == 1 and "good.csv" in p.stderr and "hardly change" in p.stderr, p.stderr
    assert not (tmp_path / "a.yaml").exists()
