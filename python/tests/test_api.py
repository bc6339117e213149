"""The Python API (docs/python.md): shapes and types of the arrays, agreement with the CLI,
errors, result files, warm-started replanning, the MPC step, the model's step and Jacobians, and
that the GIL is released during solves."""

import json
import threading
import time

import numpy as np
import pytest

import slung
from conftest import EXAMPLES, run_cli


def test_plan_gap_arrays_have_the_documented_shapes(gap_plan):
    res = gap_plan
    assert isinstance(res, slung.Result)
    assert (res.status, res.system, res.command) == ("solved", "single", "plan")
    assert res.message
    n = len(res.t)
    assert n > 100
    for a, shape in [(res.t, (n,)), (res.load.position, (n, 3)), (res.load.velocity, (n, 3)),
                     (res.vehicles[0].position, (n, 3)), (res.vehicles[0].velocity, (n, 3)),
                     (res.vehicles[0].attitude_wxyz, (n, 4)), (res.vehicles[0].thrust, (n,)),
                     (res.cables[0].tension, (n, 3)), (res.tensions[0], (n, 3))]:
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == shape
    assert len(res.vehicles) == 1 and len(res.cables) == 1
    assert np.all(np.diff(res.t) > 0)
    np.testing.assert_allclose(np.linalg.norm(res.vehicles[0].attitude_wxyz, axis=1), 1.0, atol=1e-9)
    # starts at the scenario's start, ends at its goal (within the planner's tolerance)
    np.testing.assert_allclose(res.load.position[0], [0, 0, 1.3], atol=1e-9)
    assert np.linalg.norm(res.load.position[-1] - [6, 0, 1.3]) < 0.05
    # the cable's length is the vehicle-to-load distance
    np.testing.assert_allclose(np.linalg.norm(res.vehicles[0].position - res.load.position, axis=1), 1.2, atol=1e-6)
    assert res.metrics["dense_check"] == "passed"
    assert res.timings["planner_ms"] > 0
    assert res.scenario["name"] == "gap"


def test_plan_equals_the_cli(gap_plan, tmp_path):
    out = tmp_path / "cli.json"
    p = run_cli("plan", EXAMPLES / "gap.yaml", "-o", out)
    assert p.returncode == 0, p.stderr
    cli = slung.load_result(out)
    assert (cli.status, cli.message) == (gap_plan.status, gap_plan.message)
    assert cli.t.shape == gap_plan.t.shape
    # the file holds 9 significant digits
    np.testing.assert_allclose(cli.load.position, gap_plan.load.position, rtol=0, atol=1e-7)
    np.testing.assert_allclose(cli.vehicles[0].attitude_wxyz, gap_plan.vehicles[0].attitude_wxyz, atol=1e-7)
    assert cli.metrics["planner"]["iterations"] == gap_plan.metrics["planner"]["iterations"]


def test_save_and_load_result_round_trip(gap_plan, tmp_path):
    path = tmp_path / "plan.json"
    gap_plan.save(path)
    back = slung.load_result(path)
    assert json.loads(path.read_text())["format"] == "slung-result/1"
    assert back.status == gap_plan.status and back.message == gap_plan.message
    np.testing.assert_allclose(back.vehicles[0].velocity, gap_plan.vehicles[0].velocity, atol=1e-7)
    np.testing.assert_allclose(back.tensions[0], gap_plan.tensions[0], rtol=1e-8, atol=1e-7)
    assert back.metrics == json.loads(gap_plan.to_json())["metrics"]
    # a loaded result saves again, and the CLI's viewer reads it
    again = tmp_path / "again.json"
    back.save(again)
    assert slung.load_result(again).t.shape == gap_plan.t.shape
    p = run_cli("view", again, "-o", tmp_path / "v.html")
    assert p.returncode == 0, p.stderr


@pytest.mark.skipif(not slung.viewer_available(), reason="this build has no viewer (npm)")
def test_view_writes_the_page(gap_plan, tmp_path):
    page = tmp_path / "plan.html"
    assert slung.view(gap_plan, page) == str(page)
    html = page.read_text()
    assert html.lstrip().lower().startswith("<!doctype html") and len(html) > 10000


def test_simulate_reaches_the_goal(gap):
    sim = slung.simulate(gap, seed=1)
    assert (sim.status, sim.command) == ("reached", "simulate")
    n = len(sim.t)
    assert sim.load.position.shape == (n, 3) and sim.vehicles[0].attitude_wxyz.shape == (n, 4)
    assert sim.reference is not None and sim.reference.load.position.shape == (n, 3)
    assert sim.metrics["seed"] == 1 and sim.metrics["goal_reached"] is True
    # the same seed flies the same flight
    again = slung.simulate(gap, seed=1)
    np.testing.assert_array_equal(again.load.position, sim.load.position)


def test_a_time_limit_ends_the_plan_with_its_status(gap):
    res = slung.plan(gap, time_limit=0.001)
    assert res.status == "time_limit" and "time" in res.message
    assert res.load.position.shape == (len(res.t), 3)  # the best plan so far is still returned
    # the deadline ends with the call: the next plan has the default budget
    assert slung.plan(gap).status == "solved"
    with pytest.raises(slung.InvalidInput, match="time_limit"):
        slung.plan(gap, time_limit=0)


def test_team_plan_has_one_track_per_vehicle_and_cable():
    sc = slung.load_scenario(EXAMPLES / "team_four.yaml")
    assert sc.system == "team"
    res = slung.plan(sc)
    assert res.status == "solved", res.message
    count = sc.to_dict()["vehicles"]["count"]
    assert len(res.vehicles) == count and len(res.cables) == count
    n = len(res.t)
    for v, c in zip(res.vehicles, res.cables):
        assert v.position.shape == (n, 3) and v.attitude_wxyz.shape == (n, 4) and c.tension.shape == (n, 3)


# ---------------------------------------------------------------------------------------------
# errors


def test_invalid_scenario_raises_with_the_cli_message(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((EXAMPLES / "gap.yaml").read_text().replace("mass: 2.473", "mas: 2.473"))
    with pytest.raises(slung.InvalidInput) as e:
        slung.load_scenario(bad)
    assert isinstance(e.value, ValueError)
    assert e.value.field == "vehicle.mas"
    assert "vehicle.mas" in str(e.value) and str(bad) in str(e.value)
    p = run_cli("plan", bad, "-o", tmp_path / "x.json")
    assert p.returncode == 2
    assert p.stderr.strip() == f"error: {e.value}"


def test_missing_files_raise(tmp_path):
    with pytest.raises(slung.InvalidInput, match="nothere.yaml"):
        slung.load_scenario(tmp_path / "nothere.yaml")
    with pytest.raises(slung.InvalidInput, match="nothere.json"):
        slung.load_result(tmp_path / "nothere.json")
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": "slung-result/1", "status": 3}')
    with pytest.raises(slung.InvalidInput, match="broken.json"):
        slung.load_result(broken)


def test_scenario_from_dict(gap):
    d = gap.to_dict()
    again = slung.Scenario.from_dict(d)
    assert again.to_dict() == d and again.source == "<dict>"
    d2 = json.loads(json.dumps(d))
    d2["vehicle"]["mass"] = -1.0
    with pytest.raises(slung.InvalidInput) as e:
        slung.Scenario.from_dict(d2, source="mine")
    assert e.value.field == "vehicle.mass" and str(e.value).startswith("mine: vehicle.mass:")
    d3 = json.loads(json.dumps(d))
    d3["gravity"] = "9.81"  # a string where a number is expected, as in YAML
    with pytest.raises(slung.InvalidInput, match="gravity"):
        slung.Scenario.from_dict(d3)
    d4 = json.loads(json.dumps(d))
    d4["gravity"] = float("nan")
    with pytest.raises(slung.InvalidInput, match="NaN"):
        slung.Scenario.from_dict(d4)
    # a dict plans like the file
    assert slung.plan(again).status == "solved"


def test_bad_arrays_and_arguments_raise(gap):
    model = slung.Model(gap)
    x = model.rest_state([0, 0, 1.3])
    with pytest.raises(slung.InvalidInput) as e:
        model.step(x[:13], model.hover_input(), 0.05)
    assert e.value.field == "x"
    with pytest.raises(slung.InvalidInput, match="u"):
        model.step(x, [1.0, 2.0], 0.05)
    with pytest.raises(slung.InvalidInput, match="finite"):
        model.step(np.full(14, np.nan), model.hover_input(), 0.05)
    with pytest.raises(slung.InvalidInput, match="--seed"):
        slung.simulate(gap, seed=-1)
    with pytest.raises(slung.InvalidInput, match="--baseline"):
        slung.simulate(gap, seed=1, baseline="formation")
    with pytest.raises(TypeError):
        slung.plan(42)
    mpc = slung.Mpc(gap)
    with pytest.raises(slung.InvalidInput, match="set_reference"):
        mpc.step(0.0, x)


# ---------------------------------------------------------------------------------------------
# planner, MPC, model


def test_warm_started_replanning_is_faster_than_cold(gap):
    # a generous budget: the solves end by their iteration rules, not by the machine's load
    planner = slung.Planner(gap, time_budget=30.0)
    first = planner.plan()
    assert first.status == "solved"
    assert first.x.shape == (81, 14) and first.u.shape == (80, 3)
    cold_ms, warm_ms, cold_it, warm_it = [], [], [], []
    prev = first
    rng = np.random.default_rng(3)
    for k in range(1, 9):  # replan every 0.1 s along the plan, from slightly perturbed states
        t0 = 0.1 * k
        x = prev.x[2].copy()
        x[:3] += rng.normal(0, 0.005, 3)
        warm = planner.plan(x, t0=t0, warm=prev)
        cold = planner.plan(x, t0=t0)
        assert warm.status == "solved" and cold.status == "solved"
        warm_ms.append(warm.info["solve_ms"])
        cold_ms.append(cold.info["solve_ms"])
        warm_it.append(warm.info["iterations"])
        cold_it.append(cold.info["iterations"])
        prev = warm
    assert np.median(warm_it) < 0.5 * np.median(cold_it), (warm_it, cold_it)
    assert np.median(warm_ms) < 0.5 * np.median(cold_ms), (warm_ms, cold_ms)


def test_mpc_tracks_its_reference(gap):
    planner = slung.Planner(gap)
    p = planner.plan_to_goal()
    assert p.status == "solved"
    mpc = slung.Mpc(gap)
    mpc.set_reference(p)
    model = planner.model
    x = p.x[0].copy()
    for k in range(100):  # 1 s at 100 Hz on the planning model itself
        u, info = mpc.step(0.01 * k, x)
        assert u.shape == (3,) and np.all(np.isfinite(u)) and not info["fallback"]
        x = model.step(x, u, 0.01)
    # after 1 s the load is where the plan has it (dt 0.05: node 20)
    assert np.linalg.norm(x[:3] - p.x[20][:3]) < 0.05


@pytest.mark.parametrize("attitude_model", ["first_order", "time_delay"])
def test_model_jacobians_match_finite_differences(gap, attitude_model):
    d = gap.to_dict()
    d["vehicle"]["attitude_model"] = attitude_model
    model = slung.Model(slung.Scenario.from_dict(d))
    assert model.kind == attitude_model
    rng = np.random.default_rng(1)
    x = model.rest_state([0, 0, 1.3])
    x[3:6] = [0.2, -0.1, 1.2]
    x[3:6] *= 1.2 / np.linalg.norm(x[3:6])  # |q| = l
    x[6:9] = rng.normal(0, 0.5, 3)
    x[9:12] = np.cross(rng.normal(0, 0.5, 3), x[3:6])  # w perpendicular to q
    x[12:] = rng.normal(0, 0.1, 2)
    u = model.hover_input() + rng.normal(0, 0.1, 3)
    h = 0.05
    nxt, A, B = model.step_jacobians(x, u, h)
    assert A.shape == (14, 14) and B.shape == (14, 3)
    np.testing.assert_allclose(nxt, model.step(x, u, h), atol=1e-12)
    eps = 1e-6
    A_fd = np.column_stack([(model.step(x + eps * e, u, h) - model.step(x - eps * e, u, h)) / (2 * eps) for e in np.eye(14)])
    B_fd = np.column_stack([(model.step(x, u + eps * e, h) - model.step(x, u - eps * e, h)) / (2 * eps) for e in np.eye(3)])
    np.testing.assert_allclose(A, A_fd, atol=1e-6 * max(1.0, np.abs(A).max()))
    np.testing.assert_allclose(B, B_fd, atol=1e-6 * max(1.0, np.abs(B).max()))
    # at rest with the hover input the model stays at rest
    x0 = model.rest_state([1, 2, 3])
    np.testing.assert_allclose(model.step(x0, model.hover_input(), h), x0, atol=1e-12)
    assert model.tension(x0, model.hover_input()) == pytest.approx(0.152 * 9.81, rel=1e-9)


def test_the_gil_is_released_during_a_plan(gap):
    done = threading.Event()
    result = {}

    def work():
        result["r"] = slung.plan(gap)
        done.set()

    th = threading.Thread(target=work)
    counts = 0
    th.start()
    t0 = time.perf_counter()
    while not done.is_set():
        counts += 1
    th.join()
    elapsed = time.perf_counter() - t0
    assert result["r"].status == "solved"
    # the main thread kept running Python while the plan ran (with the GIL held it would count
    # only during the thread's few Python statements)
    assert elapsed > 0.01 and counts > 10000, (counts, elapsed)


def test_the_example_script_runs(tmp_path):
    import subprocess
    import sys

    p = subprocess.run([sys.executable, str(EXAMPLES / "python_gap.py"), "--out", str(tmp_path), "--repeats", "2"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "plan: solved" in p.stdout and "warm solved" in p.stdout and "ms the C++ call alone" in p.stdout
    assert (tmp_path / "gap_plan.png").read_bytes()[:4] == b"\x89PNG"
    assert slung.load_result(tmp_path / "gap_plan.json").status == "solved"
