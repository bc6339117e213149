"""slung: plan and fly multirotors carrying a cable-suspended load (Python API).

The computations are those of slung's C++ library (the same code as the ``slung`` program); this
package binds it with NumPy arrays in and out. docs/python.md has the full reference.

    import slung
    sc = slung.load_scenario("examples/gap.yaml")      # or slung.Scenario.from_dict(d)
    res = slung.plan(sc)                               # slung.Result
    res.status, res.message                            # "solved", ...
    res.t, res.load.position, res.vehicles[0].attitude_wxyz   # (N,), (N, 3), (N, 4) float64
    sim = slung.simulate(sc, seed=1)                   # status "reached"
    res.save("plan.json"); slung.load_result("plan.json"); slung.view(res, "plan.html")

Errors: invalid input raises :class:`slung.InvalidInput` (a ``ValueError``) whose message is the
CLI's (``gap.yaml: vehicle.mas: unknown key``) and whose ``field`` is the dotted key.

Conventions (docs/model.md): SI units, world z up, quaternions ``[w, x, y, z]``, the model state
``x = [x_L(3) q(3) v_L(3) w(3) roll~ pitch~]`` (first-order model) or ``[... x_Fx x_Fy]``
(time-delay model), ``q = x_vehicle - x_load``.
"""

from ._api import (
    InvalidInput,
    Mpc,
    Model,
    Plan,
    Planner,
    Result,
    Scenario,
    Track,
    Trajectory,
    bench,
    fly_attitude_commands,
    load_result,
    load_scenario,
    plan,
    simulate,
    view,
    viewer_available,
)

__all__ = [
    "InvalidInput",
    "Mpc",
    "Model",
    "Plan",
    "Planner",
    "Result",
    "Scenario",
    "Track",
    "Trajectory",
    "bench",
    "fly_attitude_commands",
    "load_result",
    "load_scenario",
    "plan",
    "simulate",
    "view",
    "viewer_available",
]

__version__ = "0.1.0"
