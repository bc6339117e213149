"""The gap scenario from Python (docs/python.md): plan, plot, replan from a perturbed state, and
how fast each call is.

    .venv/bin/python examples/python_gap.py [--out DIR]        # after scripts/setup.sh, with
    PYTHONPATH=build/python                                    # ... or after `pip install .`

Writes DIR/gap_plan.png (load and vehicle paths with the obstacles, tilt and cable tension over
time) and DIR/gap_plan.json, DIR/gap_plan.html, and prints the timings.
"""

import argparse
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import slung  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent


def median_ms(f, repeats):
    ms = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        ms.append((time.perf_counter() - t0) * 1e3)
    return float(np.median(ms))


def tilt_deg(q_wxyz):
    """Angle between the vehicle's thrust axis R e3 and the vertical."""
    w, x, y, z = q_wxyz.T
    return np.degrees(np.arccos(np.clip(1 - 2 * (x * x + y * y), -1, 1)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="slung-python-demo", help="output folder (created)")
    ap.add_argument("--repeats", type=int, default=10)
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    sc = slung.load_scenario(HERE / "gap.yaml")
    res = slung.plan(sc)
    print(f"plan: {res.status} - {res.message}")
    print(f"  {len(res.t)} samples over {res.t[-1]:.2f} s; min clearance "
          f"{min(v for v in res.metrics['min_clearance'].values() if isinstance(v, float)):.3f} m")

    # --- plot: x-z side view with the obstacles' sections, tilt and tension over time
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.5))
    th = np.linspace(0, 2 * np.pi, 200)
    for ob in sc.to_dict()["obstacles"]:
        cx, _, cz = ob["center"]
        ax, _, az = ob["semi_axes"]
        ax0.fill(cx + ax * np.cos(th), cz + az * np.sin(th), color="0.8")
    veh = res.vehicles[0]
    ax0.plot(res.load.position[:, 0], res.load.position[:, 2], label="load")
    ax0.plot(veh.position[:, 0], veh.position[:, 2], label="vehicle")
    for k in range(0, len(res.t), 40):  # the cable every 0.4 s
        ax0.plot([res.load.position[k, 0], veh.position[k, 0]], [res.load.position[k, 2], veh.position[k, 2]],
                 color="0.5", lw=0.6)
    ax0.set_aspect("equal")
    ax0.set_xlabel("x [m]")
    ax0.set_ylabel("z [m]")
    ax0.set_title(f"{sc.name}: planned paths (side view)")
    ax0.legend()
    ax1.plot(res.t, tilt_deg(veh.attitude_wxyz), label="tilt [deg]")
    ax1.plot(res.t, np.linalg.norm(res.tensions[0], axis=1), label="cable tension [N]")
    ax1.set_xlabel("t [s]")
    ax1.legend()
    ax1.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "gap_plan.png", dpi=110)
    res.save(out / "gap_plan.json")
    if slung.viewer_available():
        slung.view(res, out / "gap_plan.html")
    print(f"wrote {out / 'gap_plan.png'}, {out / 'gap_plan.json'}"
          + (f", {out / 'gap_plan.html'}" if slung.viewer_available() else ""))

    # --- replanning: 1 s into the plan the load is pushed 5 cm sideways; warm-started vs cold
    planner = slung.Planner(sc)
    first = planner.plan()
    k = int(round(1.0 / first.dt))
    x = first.x[k].copy()
    x[1] += 0.05  # load y [m]
    warm = planner.plan(x, t0=first.t[k], warm=first)
    cold = planner.plan(x, t0=first.t[k])
    print(f"replan from a perturbed state at t = {first.t[k]:.1f} s: warm {warm.status} "
          f"({warm.info['iterations']} iterations, {warm.info['solve_ms']:.2f} ms), cold {cold.status} "
          f"({cold.info['iterations']} iterations, {cold.info['solve_ms']:.2f} ms)")

    # --- MPC: one 100 Hz step tracking the plan
    mpc = slung.Mpc(sc)
    mpc.set_reference(first)
    u, info = mpc.step(first.t[k], x)
    print(f"MPC step at the perturbed state: u = [{u[0]:.2f} N, {np.degrees(u[1]):.2f} deg, "
          f"{np.degrees(u[2]):.2f} deg] ({info['status']}); "
          f"{median_ms(lambda: mpc.step(first.t[k], x), 200):.3f} ms per call from Python")

    # --- speed: the whole `slung plan` job from Python against the same C++ call without Python
    # (interleaved, so that both see the same machine load; the Python call includes making the
    # result's arrays)
    py, cpp = [], []
    for _ in range(args.repeats):
        py.append(median_ms(lambda: slung.plan(sc).t, 1))
        cpp.append(slung._core.time_plan_ms(sc._core, 1)[0])
    py_ms, cpp_ms = float(np.median(py)), float(np.median(cpp))
    diff = float(np.median(np.subtract(py, cpp)))  # paired: each Python call against the next C++ one
    print(f"slung.plan(gap): {py_ms:.2f} ms median from Python, {cpp_ms:.2f} ms the C++ call alone: "
          f"{diff:+.2f} ms ({diff / cpp_ms * 100:+.1f} %) for Python (median of the paired differences)")
    solver_ms = []
    warm_py = median_ms(lambda: solver_ms.append(planner.plan(x, t0=first.t[k], warm=first).info["solve_ms"]), 50)
    print(f"warm-started replan: {warm_py:.3f} ms per call from Python, {np.median(solver_ms):.3f} ms in the solver")


if __name__ == "__main__":
    main()
