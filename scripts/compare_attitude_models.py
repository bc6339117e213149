#!/usr/bin/env python3
"""Plans and flies the single-vehicle examples with each planning model of the attitude response
(vehicle.attitude_model: first_order | time_delay) and prints the comparison table of
docs/model_time_delay.md ("Planning and flying with it").

    scripts/compare_attitude_models.py [--slung build/bin/slung] [--seeds 5]

Each example is rewritten with the model's keys into a temporary directory; `slung plan` gives
the complete plan (status, iterations, time), `slung simulate --seed s` the closed loop against the
elastic truth model (status, load and vehicle RMSE against the reference, clearance, MPC time).
Standard library only.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLES = ["gap", "zigzag", "free"]
# name -> text inserted at the start of the vehicle mapping (flow style in the examples)
MODELS = {
    "first_order (seed a, b)": "",
    "first_order refit (a = -b = -1/0.119)": None,  # attitude_response replaced below
    "time_delay (0.119 s)": "attitude_model: time_delay, ",
}


def scenario_text(name, model):
    with open(os.path.join(ROOT, "examples", name + ".yaml")) as f:
        text = f.read()
    if MODELS[model] is None:
        a = 1.0 / 0.119
        return re.sub(r"attitude_response: \{[^}]*\}", f"attitude_response: {{a: {-a:.4f}, b: {a:.4f}}}", text)
    return text.replace("vehicle: {", "vehicle: {" + MODELS[model], 1)


def run(slung, args):
    p = subprocess.run([slung] + args, capture_output=True, text=True)
    return p.returncode


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--slung", default=os.path.join(ROOT, "build", "bin", "slung"))
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in EXAMPLES:
            for model in MODELS:
                sc = os.path.join(tmp, f"{name}_{abs(hash(model))}.yaml")
                with open(sc, "w") as f:
                    f.write(scenario_text(name, model))
                out = os.path.join(tmp, "r.json")
                run(args.slung, ["plan", sc, "-o", out])
                with open(out) as f:
                    p = json.load(f)
                pm = p["metrics"]
                sims = []
                for seed in range(1, args.seeds + 1):
                    run(args.slung, ["simulate", sc, "--seed", str(seed), "-o", out])
                    with open(out) as f:
                        sims.append(json.load(f))
                reached = sum(s["status"] == "reached" for s in sims)
                med = lambda key: statistics.median(s["metrics"][key] for s in sims)
                clr = []
                for s in sims:
                    c = s["metrics"]["min_clearance"]
                    if c and c.get("vehicle") is not None:
                        clr.append(min(c["vehicle"], c["cable"], c["load"]))
                rows.append({
                    "example": name, "model": model, "plan": p["status"],
                    "iters": pm["planner"]["iterations"], "plan_ms": p["timing"]["planner_ms"],
                    "duration": pm["planner"]["horizon_s"], "max_tilt": pm["max_tilt_deg"],
                    "reached": f"{reached}/{len(sims)}",
                    "load_rmse": 100 * med("load_rmse"), "vehicle_rmse": 100 * med("vehicle_rmse"),
                    "min_clr": min(clr) if clr else None,
                    "mpc_ms": statistics.median(s["timing"]["mpc_ms"]["median"] for s in sims),
                    "flight": med("flight_time"),
                })
    print("| example | planning model | plan | iterations | plan [ms] | plan duration [s] | "
          "flights reached | load RMSE [cm] | vehicle RMSE [cm] | min clearance [m] | MPC step [ms] | flight [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        clr = "-" if r["min_clr"] is None else f"{r['min_clr']:.3f}"
        print(f"| {r['example']} | {r['model']} | {r['plan']} | {r['iters']} | {r['plan_ms']:.1f} | "
              f"{r['duration']:.2f} | {r['reached']} | {r['load_rmse']:.2f} | {r['vehicle_rmse']:.2f} | {clr} | "
              f"{r['mpc_ms']:.3f} | {r['flight']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
