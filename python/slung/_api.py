"""The documented API of the package `slung` over the compiled module slung._core.

Everything that computes is C++ (slung._core, python/src/slung_core.cpp); this file converts
arguments to float64 arrays, checks their shapes with clear messages, and wraps the results.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from . import _core

InvalidInput = _core.InvalidInput

#: Wall-time budgets [s] of `plan` and `simulate`, as the CLI's --time-limit defaults.
PLAN_TIME_LIMIT = 60.0
SIMULATE_TIME_LIMIT = 600.0


def _invalid(field: str, reason: str) -> Exception:
    """InvalidInput with the CLI's form of message (``field: reason``) and its ``field``."""
    e = InvalidInput(f"{field}: {reason}" if field else reason)
    e.field = field
    e.reason = reason
    return e


def _vector(value: Any, n: int, name: str) -> np.ndarray:
    """`value` as a C-contiguous float64 array of shape (n,); InvalidInput naming `name` if not."""
    try:
        a = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise _invalid(name, f"must be {n} numbers ({e})") from None
    if a.shape != (n,):
        raise _invalid(name, f"must have shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise _invalid(name, f"must be finite, got {a.tolist()}")
    return a


# -------------------------------------------------------------------------------------------------
# scenarios


class Scenario:
    """A validated scenario (``slung-scenario/1``, docs/formats.md).

    Make one with :func:`load_scenario` (a YAML file) or :meth:`Scenario.from_dict`; both run the
    C++ reader, so a bad key raises :class:`InvalidInput` naming it, as ``slung plan`` does.
    """

    def __init__(self, core: "_core.Scenario"):
        self._core = core

    @staticmethod
    def from_dict(d: Mapping[str, Any], source: str = "<dict>") -> "Scenario":
        """A scenario from a mapping with the keys of the YAML file (``{"format":
        "slung-scenario/1", "system": "single", ...}``). Numbers must be numbers (a string
        ``"9.81"`` is an error, as in YAML); `source` names the origin in messages."""
        if not isinstance(d, Mapping):
            raise _invalid("", f"{source}: a scenario must be a mapping, got {type(d).__name__}")
        try:
            text = json.dumps(d, allow_nan=False)  # JSON is YAML: the C++ reader reads it
        except ValueError:
            raise _invalid("", f"{source}: NaN or infinity in the scenario (every number must be finite)") from None
        except TypeError as e:
            raise _invalid("", f"{source}: {e}") from None
        return Scenario(_core.parse_scenario(text, source))

    @staticmethod
    def from_yaml(text: str, source: str = "<string>") -> "Scenario":
        """A scenario from YAML text; `source` names the origin in messages."""
        return Scenario(_core.parse_scenario(text, source))

    def to_dict(self) -> dict:
        """The normalized scenario (every default filled in), as results embed it; valid input
        for :meth:`from_dict`."""
        return json.loads(self._core.to_json())

    @property
    def name(self) -> str:
        return self._core.name

    @property
    def source(self) -> str:
        """The file (or `source`) the scenario was read from."""
        return self._core.source

    @property
    def system(self) -> str:
        """``"single"`` or ``"team"``."""
        return self._core.system

    @property
    def attitude_model(self) -> str:
        """``"first_order"`` or ``"time_delay"`` (``vehicle.attitude_model``)."""
        return self._core.attitude_model

    @property
    def start_load(self) -> np.ndarray:
        """Load start position [m], (3,)."""
        return self._core.start_load

    @property
    def goal_load(self) -> np.ndarray:
        """Load goal position [m], (3,)."""
        return self._core.goal_load

    def __repr__(self) -> str:
        return f"slung.Scenario(name={self.name!r}, system={self.system!r}, source={self.source!r})"


def load_scenario(path: "str | os.PathLike[str]") -> Scenario:
    """Reads and validates a scenario file (strict YAML, docs/formats.md). Raises
    :class:`InvalidInput` with the CLI's message (``file: dotted.key: reason``)."""
    return Scenario(_core.load_scenario(os.fspath(path)))


def _time_limit(seconds: float) -> float:
    """The CLI's --time-limit range [0.001, 1e6] s."""
    v = float(seconds)
    if not 0.001 <= v <= 1e6:
        raise _invalid("time_limit", f"must be in [0.001, 1e6] s, got {seconds}")
    return v


def _scenario(sc: Any) -> Scenario:
    if isinstance(sc, Scenario):
        return sc
    if isinstance(sc, (str, os.PathLike)):
        return load_scenario(sc)
    if isinstance(sc, Mapping):
        return Scenario.from_dict(sc)
    raise TypeError(f"expected a slung.Scenario, a path or a dict, got {type(sc).__name__}")


# -------------------------------------------------------------------------------------------------
# results


class Track:
    """Samples of one body: ``position`` and ``velocity`` (N, 3) [m, m/s]; a vehicle's track also
    has ``attitude_wxyz`` (N, 4) (body to world, [w, x, y, z]) and ``thrust`` (N,) [N]."""

    def __init__(self, **arrays: np.ndarray):
        self.__dict__.update(arrays)

    def __repr__(self) -> str:
        shapes = ", ".join(f"{k}={v.shape}" for k, v in self.__dict__.items())
        return f"slung.Track({shapes})"


class Trajectory:
    """Uniformly sampled states: ``t`` (N,) [s], ``load`` (a :class:`Track`), ``vehicles`` (list of
    :class:`Track`), ``cables`` (list of :class:`Track` with ``tension`` (N, 3) [N], the force the
    cable applies to the load)."""

    def __init__(self, t, load, vehicles, cables):
        self.t = t
        self.load = load
        self.vehicles = vehicles
        self.cables = cables

    @staticmethod
    def _from_core(d: dict) -> "Trajectory":
        return Trajectory(
            d["t"],
            Track(position=d["load_position"], velocity=d["load_velocity"]),
            [Track(**v) for v in d["vehicles"]],
            [Track(**c) for c in d["cables"]],
        )

    @staticmethod
    def _from_json(d: Mapping[str, Any]) -> "Trajectory":
        def rows(x, width):
            a = np.asarray(x, dtype=np.float64)
            return a.reshape(-1, width) if a.size else np.zeros((0, width))

        t = np.asarray(d.get("t", []), dtype=np.float64)
        load = d.get("load", {})
        return Trajectory(
            t,
            Track(position=rows(load.get("position", []), 3), velocity=rows(load.get("velocity", []), 3)),
            [
                Track(
                    position=rows(v.get("position", []), 3),
                    velocity=rows(v.get("velocity", []), 3),
                    attitude_wxyz=rows(v.get("attitude_wxyz", []), 4),
                    thrust=np.asarray(v.get("thrust", []), dtype=np.float64),
                )
                for v in d.get("vehicles", [])
            ],
            [Track(tension=rows(c.get("tension", []), 3)) for c in d.get("cables", [])],
        )


class Result:
    """A ``slung-result/1`` result: what :func:`plan` and :func:`simulate` return and
    :func:`load_result` reads.

    Attributes: ``status`` (``"solved"``, ``"reached"``, ... docs/formats.md), ``message``,
    ``system``, ``command``, ``metrics`` and ``timings`` (dicts, the JSON's ``metrics`` and
    ``timing``), ``t`` (N,), ``load`` (``.position``, ``.velocity`` (N, 3)), ``vehicles[i]``
    (``.position``, ``.velocity`` (N, 3), ``.attitude_wxyz`` (N, 4), ``.thrust`` (N,)),
    ``cables[i].tension`` (N, 3), ``tensions`` (list of (N, 3)), ``reference`` (a
    :class:`Trajectory` for ``simulate``, else None), ``scenario`` (the normalized scenario dict).
    """

    def __init__(self, core: Optional["_core.Result"] = None, data: Optional[dict] = None):
        self._core = core
        self._data = data  # the JSON as a dict (loaded results; made on demand for the others)
        self._trajectory: Optional[Trajectory] = None
        self._reference: Any = False

    # the JSON form (metrics, timing, scenario, extras), made once on demand
    def to_dict(self) -> dict:
        """The result as the JSON object ``slung-result/1`` (what :meth:`save` writes)."""
        if self._data is None:
            self._data = json.loads(self._core.to_json())
        return self._data

    def to_json(self) -> str:
        """The result as ``slung-result/1`` JSON text."""
        if self._core is not None:
            return self._core.to_json()
        return json.dumps(self._data)

    @property
    def status(self) -> str:
        return self._core.status if self._core is not None else self._data["status"]

    @property
    def message(self) -> str:
        return self._core.message if self._core is not None else self._data["message"]

    @property
    def system(self) -> str:
        return self._core.system if self._core is not None else self._data["system"]

    @property
    def command(self) -> str:
        return self._core.command if self._core is not None else self._data["command"]

    @property
    def ok(self) -> bool:
        """True for ``solved`` (plan) and ``reached`` (simulate): the CLI's exit code 0."""
        return self.status in ("solved", "reached")

    @property
    def metrics(self) -> dict:
        return self.to_dict().get("metrics", {})

    @property
    def timings(self) -> dict:
        """Wall times [ms] (the JSON's ``timing``), e.g. ``{"planner_ms": 12.5}``."""
        return self.to_dict().get("timing", {})

    @property
    def scenario(self) -> dict:
        return self.to_dict().get("scenario", {})

    @property
    def trajectory(self) -> Trajectory:
        if self._trajectory is None:
            if self._core is not None:
                self._trajectory = Trajectory._from_core(self._core.trajectory())
            else:
                self._trajectory = Trajectory._from_json(self._data.get("trajectory", {}))
        return self._trajectory

    @property
    def reference(self) -> Optional[Trajectory]:
        if self._reference is False:
            if self._core is not None:
                r = self._core.reference()
                self._reference = None if r is None else Trajectory._from_core(r)
            else:
                r = self._data.get("reference")
                self._reference = None if r is None else Trajectory._from_json(r)
        return self._reference

    @property
    def t(self) -> np.ndarray:
        return self.trajectory.t

    @property
    def load(self) -> Track:
        return self.trajectory.load

    @property
    def vehicles(self) -> list:
        return self.trajectory.vehicles

    @property
    def cables(self) -> list:
        return self.trajectory.cables

    @property
    def tensions(self) -> list:
        """Per cable, the tension force on the load [N], (N, 3)."""
        return [c.tension for c in self.trajectory.cables]

    def save(self, path: "str | os.PathLike[str]") -> None:
        """Writes the result as ``slung-result/1`` JSON, atomically (as ``slung plan -o``)."""
        _core.write_text_atomic(os.fspath(path), self.to_json())

    def __repr__(self) -> str:
        return (f"slung.Result(system={self.system!r}, command={self.command!r}, status={self.status!r}, "
                f"samples={len(self.t)})")


def load_result(path: "str | os.PathLike[str]") -> Result:
    """Reads a ``slung-result/1`` file, checked as ``slung view`` checks it (InvalidInput naming
    the JSON path otherwise)."""
    return Result(data=json.loads(_core.load_result_text(os.fspath(path))))


def plan(scenario: Any, time_limit: float = PLAN_TIME_LIMIT) -> Result:
    """``slung plan``: a complete plan of a single-vehicle or team scenario (a :class:`Scenario`,
    a path or a dict), densely checked. The GIL is released while it runs; `time_limit` [s] is
    the CLI's ``--time-limit`` (status ``time_limit`` when it runs out)."""
    sc = _scenario(scenario)
    return Result(_core.plan(sc._core, _time_limit(time_limit)))


def simulate(scenario: Any, seed: Optional[int] = None, baseline: str = "",
             time_limit: float = SIMULATE_TIME_LIMIT) -> Result:
    """``slung simulate``: the closed loop against the truth model (noise, wind and mass mismatch
    seeded by `seed`, default ``simulation.seed``); ``baseline`` ``"formation"`` or
    ``"formation_static"`` for a team's formation-control baseline. Status ``"reached"`` on
    success. The GIL is released while it runs."""
    sc = _scenario(scenario)
    if seed is None:
        seed = int(sc.to_dict()["simulation"]["seed"])
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2**64:
        raise _invalid("--seed", f"must be an integer in [0, 2^64 - 1], got {seed!r}")
    return Result(_core.simulate(sc._core, int(seed), str(baseline), _time_limit(time_limit)))


def bench(scenario: Any, repeats: int = 20, time_limit: float = 600.0) -> dict:
    """``slung bench``: planner cold and warm-started, complete-plan and MPC-step timings [ms]
    (median, mean, min, max) on a single-vehicle scenario, or the team planner's per stage."""
    sc = _scenario(scenario)
    return json.loads(_core.bench(sc._core, int(repeats), _time_limit(time_limit)))


def viewer_available() -> bool:
    """Whether this build has the HTML viewer (it needs npm at build time)."""
    return _core.viewer_available()


def view(result: "Result | str | os.PathLike[str]", path: "str | os.PathLike[str]") -> str:
    """Writes the self-contained HTML page of a result (``slung view``); returns the path."""
    if not isinstance(result, Result):
        result = load_result(result)
    html = _core.render_view_html(result.to_json())
    _core.write_text_atomic(os.fspath(path), html)
    return os.fspath(path)


# -------------------------------------------------------------------------------------------------
# models, planner, MPC (single vehicle)


class Plan:
    """A plan of the planning model: ``x`` (N+1, 14) states, ``u`` (N, 3) inputs held for ``dt``
    [s] from ``t0`` [s]; ``status``, ``message``, ``info`` (iterations, cost, max_violation,
    solve_ms, ...). ``t`` (N+1,) are the node times."""

    def __init__(self, core: "_core.Plan"):
        self._core = core
        self.x = core.x
        self.u = core.u
        self.dt = core.dt
        self.t0 = core.t0
        self.status = core.status
        self.message = core.message
        self.info = core.info

    @property
    def t(self) -> np.ndarray:
        return self.t0 + self.dt * np.arange(self.x.shape[0])

    def __repr__(self) -> str:
        return f"slung.Plan(status={self.status!r}, N={self.u.shape[0]}, dt={self.dt}, solve_ms={self.info['solve_ms']:.2f})"


class Model:
    """The scenario's planning model (``vehicle.attitude_model``: the first-order model (2.9) or
    the time-delay model (2.8)), 14 states and 3 inputs, discretized by RK4 with zero-order hold.

    ``step(x, u, h)`` -> next state; ``step_jacobians(x, u, h)`` -> (next, A (14, 14), B (14, 3)),
    the exact Jacobians of the RK4 map; ``dynamics(x, u)`` -> (xdot, A, B) of the continuous model;
    ``rest_state(load_position)``, ``hover_input()``, ``tension(x, u)`` [N]."""

    nx = 14
    nu = 3

    def __init__(self, scenario: Any):
        sc = _scenario(scenario)
        if sc.system != "single":
            raise _invalid("system", "the planner, the MPC and the model are for system: single")
        self._core = _core.Model(sc._core)
        self.kind = self._core.kind

    def step(self, x, u, h: float) -> np.ndarray:
        return self._core.step(_vector(x, 14, "x"), _vector(u, 3, "u"), float(h))

    def step_jacobians(self, x, u, h: float):
        return self._core.step_jacobians(_vector(x, 14, "x"), _vector(u, 3, "u"), float(h))

    def dynamics(self, x, u):
        return self._core.dynamics(_vector(x, 14, "x"), _vector(u, 3, "u"))

    def rest_state(self, load_position) -> np.ndarray:
        return self._core.rest_state(_vector(load_position, 3, "load_position"))

    def hover_input(self) -> np.ndarray:
        return self._core.hover_input()

    def tension(self, x, u) -> float:
        return self._core.tension(_vector(x, 14, "x"), _vector(u, 3, "u"))


class Planner:
    """The single-vehicle AL-iLQR planner of a scenario (allocates once; reuse it to replan).

    ``plan(x0=None, goal=None, t0=0.0, warm=None)`` plans one receding horizon (``planner.horizon``
    inputs, or `horizon`) from state `x0` (default: at rest at the start) to the load `goal`
    (default: the scenario's), warm-started from a previous :class:`Plan` `warm` (replanning: its
    inputs shifted by ``t0 - warm.t0``). ``plan_to_goal(x0=None, goal=None)`` plans all the way to
    rest at the goal (what ``slung plan`` runs). The GIL is released during solves.

    `time_budget` [s] replaces ``planner.time_budget_s`` (0.09 s, the 10 Hz replanning budget) for
    ``plan``: a receding plan that runs out of it ends with status ``time_limit``."""

    def __init__(self, scenario: Any, horizon: int = 0, time_budget: Optional[float] = None):
        sc = _scenario(scenario)
        self.scenario = sc
        self._core = _core.Planner(sc._core, int(horizon))
        if time_budget is not None:
            self._core.set_time_budget(float(time_budget))
        self.model = Model(sc)
        self.kind = self._core.kind

    def _x0(self, x0):
        return self.model.rest_state(self.scenario.start_load) if x0 is None else _vector(x0, 14, "x0")

    def _goal(self, goal):
        return self.scenario.goal_load if goal is None else _vector(goal, 3, "goal")

    def plan(self, x0=None, goal=None, t0: float = 0.0, warm: Optional[Plan] = None) -> Plan:
        if warm is not None and not isinstance(warm, Plan):
            raise TypeError(f"warm must be a slung.Plan or None, got {type(warm).__name__}")
        return Plan(self._core.plan(self._x0(x0), self._goal(goal), float(t0), None if warm is None else warm._core))

    def plan_to_goal(self, x0=None, goal=None) -> Plan:
        return Plan(_core.plan_to_goal(self.scenario._core, self._x0(x0), self._goal(goal)))


class Mpc:
    """The SLQ model predictive controller of a scenario (``controller`` settings).

    ``set_reference(plan, dt=0.01)`` tracks a :class:`Plan` (resampled every `dt`);
    ``step(t, x)`` -> (u (3,), info dict) is one 100 Hz control step from the state estimate `x`
    (first-order model: ``u = [thrust, roll~_des, pitch~_des]``; time-delay model: the desired
    force vector). ``set_goal(goal)``, ``reset()``."""

    def __init__(self, scenario: Any):
        sc = _scenario(scenario)
        self._core = _core.Mpc(sc._core)
        self._plan = None

    def set_reference(self, plan: Plan, dt: float = 0.01) -> None:
        if not isinstance(plan, Plan):
            raise TypeError(f"plan must be a slung.Plan, got {type(plan).__name__}")
        self._core.set_reference(plan._core, float(dt))
        self._plan = plan

    def set_goal(self, goal) -> None:
        self._core.set_goal(_vector(goal, 3, "goal"))

    def reset(self) -> None:
        self._core.reset()

    def step(self, t: float, x):
        if not math.isfinite(float(t)):
            raise _invalid("t", f"must be finite, got {t}")
        return self._core.step(float(t), _vector(x, 14, "x"))


def fly_attitude_commands(scenario: Any, dt: float, roll: Sequence[float], pitch: Sequence[float],
                          yaw: Optional[Sequence[float]] = None) -> dict:
    """Attitude log of the truth model (docs/identify.md): from hover, the ZYX Euler setpoints
    ``roll[k], pitch[k], yaw[k]`` [rad] are each held for `dt` [s] (a multiple of the truth step),
    the thrust holding the altitude. Returns ``t`` (M,) [s] at every truth step, ``attitude_wxyz``
    (M, 4), ``roll_t``, ``pitch_t`` (M,) the yaw-compensated tilt (seed (2.10))."""
    sc = _scenario(scenario)
    r = np.ascontiguousarray(roll, dtype=np.float64)
    p = np.ascontiguousarray(pitch, dtype=np.float64)
    y = np.ascontiguousarray([] if yaw is None else yaw, dtype=np.float64)
    return _core.fly_attitude_commands(sc._core, float(dt), r, p, y)
