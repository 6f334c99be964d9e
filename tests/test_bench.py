"""Work-precision benchmark: a quick run on a tiny scene (no timed assertions)."""
import json
import math
import statistics

import pytest

from pipeline import physics, simulation
from pipeline.studies import bench
from pipeline.integrate import driver, steppers
from pipeline.integrate.steppers import ScipyStepper

from conftest import make_scene

ROW_KEYS = {"tolerance", "error", "errors", "seconds", "rhs_evals", "runs", "valid", "t_stop_s", "stop_reason"}
TARGET_KEYS = {"1e-4", "1e-6", "1e-8"}


@pytest.fixture(scope="module")
def quick_bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    scene = make_scene("tiny", t_end=0.3, friction={"width": 0.1})
    messages = []
    result = bench.run_bench(scenes={"tiny": scene}, out_dir=out, quick=True, methods=bench.METHODS, repeats=1,
                             progress=messages.append)
    return result, out, messages


def test_errors_fall_as_the_tolerance_tightens(quick_bench):
    result, _, _ = quick_bench
    methods = result["scenes"]["tiny"]["methods"]
    for name in ("ours", "ours_dop853", "DOP853"):
        rows = methods[name]["rows"]
        assert [r["tolerance"] for r in rows] == sorted((r["tolerance"] for r in rows), reverse=True)
        assert len(rows) >= 2 and all(r["valid"] for r in rows)
        errors = [r["error"] for r in rows]
        assert all(b < a for a, b in zip(errors, errors[1:])), (name, errors)
        assert errors[-1] < 1e-6


def test_ours_is_timed_again_between_the_peers_sweeps(quick_bench):
    """Ours' runs span the peers' sweeps: one more run per point after each peer method."""
    result, _, _ = quick_bench
    rows = result["scenes"]["tiny"]["methods"]["ours"]["rows"]
    planned = [bench.Point(r, None, None, project=True).planned_runs(1) for r in rows]
    for row, n in zip(rows, planned):
        assert row["runs"] == len(row["seconds_all"]) == n + len(bench.PEER_METHODS)
        assert row["seconds"] == statistics.median(row["seconds_all"])


def test_same_algorithm_same_work(quick_bench):
    """scipy's DOP853 on the same RHS and tolerances does the work ours does held to DOP853.

    Ours caps scipy's step proposal by the previous step's (pipeline.integrate.rk), so its
    steps are no larger: its error is no larger and its RHS evaluations are within 10%.
    """
    result, _, _ = quick_bench
    methods = result["scenes"]["tiny"]["methods"]
    for ours, theirs in zip(methods["ours_dop853"]["rows"], methods["DOP853"]["rows"]):
        assert theirs["error"] / 2 < ours["error"] <= 1.01 * theirs["error"]
        assert ours["rhs_evals"] == pytest.approx(theirs["rhs_evals"], rel=0.1)
        assert ours["implicit_steps"] == 0


def test_json_schema_is_complete(quick_bench):
    result, out, messages = quick_bench
    on_disk = json.loads((out / "work_precision.json").read_text())
    assert on_disk["scenes"].keys() == result["scenes"].keys() == {"tiny"}
    for key in ("machine", "settings", "compile_s", "memory", "linearity", "total_s", "quick", "main_job"):
        assert key in on_disk, key
    assert on_disk["main_job"] == {"skipped": "not with --quick"}
    for key in ("numpy", "scipy", "numba", "cpu_count"):
        assert on_disk["machine"][key], key
    assert on_disk["compile_s"]["this_process_s"] >= 0.0

    rec = on_disk["scenes"]["tiny"]
    assert set(rec["methods"]) == {"ours", "ours_dop853", "RK45", "DOP853", "Radau", "LSODA", "numbalsoda_LSODA",
                                   "numbalsoda_DOP853"}
    for name, method in rec["methods"].items():
        assert method["rows"], name
        for row in method["rows"]:
            assert ROW_KEYS <= set(row), (name, set(row))
            assert set(row["errors"]) == {"theta", "phidot", "w1", "Fz"}
            assert row["error"] == max(row["errors"].values())
            assert row["seconds"] > 0 and row["rhs_evals"] > 0
    assert set(rec["speedup_vs_scipy"]) == set(rec["speedup_vs_dop853_only"]) == TARGET_KEYS
    assert set(rec["speedup_vs_compiled"]) == set(rec["speedup_vs_compiled_detail"]) == TARGET_KEYS
    for value in (*rec["speedup_vs_scipy"].values(), *rec["speedup_vs_compiled"].values()):
        assert value is None or (math.isfinite(value) and value > 0)
    assert rec["speedup_vs_compiled_detail"]["1e-6"]["fastest_compiled"] in bench.COMPILED_METHODS

    ref = rec["reference"]
    assert ref["rtol"] == bench.REF_RTOL
    assert set(ref["checks"]) == {"self_convergence", "DOP853"}  # no Radau check with --quick
    assert all(check["finished"] for check in ref["checks"].values())
    assert ref["error_estimate"] == max(check["error"] for check in ref["checks"].values())
    assert 0.0 <= ref["error_estimate"] < 1e-8 and "scipy DOP853 at rtol 1e-13" in ref["error_estimate_method"]

    mem = on_disk["memory"]
    assert {(r["method"], r["part"]) for r in mem["runs"]} == {
        (m, part) for m in ("ours", "DOP853") for part in ("integration", "outputs")}
    assert all(r["peak_bytes"] > 0 for r in mem["runs"])
    # our integration holds the output buffer and little else, whatever the step count
    for peak in mem["integration"]["ours_peak_bytes"]:
        assert mem["state_output_bytes"] <= peak < 1.1 * mem["state_output_bytes"] + 100_000
    prof = on_disk["profile"]
    assert prof["same_steps"] and set(prof["share"]) == {"motion", "liftoff_check", "loop"}
    lin = on_disk["linearity"]
    assert len(lin["rows"]) == 3 and lin["rows"][0]["t_end"] < lin["rows"][-1]["t_end"]
    assert lin["rows"][0]["steps"] < lin["rows"][-1]["steps"]

    assert any(m.startswith("tiny: speedup at matched error") for m in messages)


def test_plot_is_written(quick_bench):
    _, out, _ = quick_bench
    png = out / "work_precision.png"
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".tmp-*"))


def test_cost_at_error_interpolates_on_the_pareto_front():
    rows = [{"valid": True, "seconds": s, "rhs_evals": 10 * s, "error": e}
            for s, e in ((1.0, 1e-2), (2.0, 1e-3), (1.5, 5e-2), (4.0, 1e-5))]  # (1.5, 5e-2) is dominated
    cost, how = bench.cost_at_error(rows, 1e-4)
    assert how == "interpolated" and cost == pytest.approx(math.sqrt(2.0 * 4.0))
    assert bench.cost_at_error(rows, 1e-1) == (1.0, "bound")
    assert bench.cost_at_error(rows, 1e-6) == (None, "not_reached")
    rows.append({"valid": False, "seconds": 0.1, "rhs_evals": 1, "error": 1e-9})
    assert bench.cost_at_error(rows, 1e-6) == (None, "not_reached")


def test_scenes_are_selected_by_name_and_quick_runs_the_papers_scene_at_full_length():
    scenes = bench.bench_scenes(["smooth", "pseudosteady"], quick=True)
    assert list(scenes) == ["smooth", "pseudosteady"]
    assert scenes["smooth"].friction.width == 0.1 and scenes["smooth"].t_end == 8.0
    full = bench.bench_scenes()
    assert full["nonsteady"].initial.omega == -1.5 and full["nonsteady"].t_end == 16.0
    quick = bench.bench_scenes(quick=True)
    assert list(quick) == ["pseudosteady"] and quick["pseudosteady"].t_end == full["pseudosteady"].t_end
    with pytest.raises(ValueError, match="unknown benchmark scene"):
        bench.bench_scenes(["nope"])


def test_scipy_follows_the_exact_friction_law_segment_by_segment():
    """The scipy chain of solve_ivp calls switches where the project's driver does."""
    scene = make_scene("tiny_exact", t_end=0.5, friction={"sign": "exact"})
    problem = simulation.disk_problem(scene)
    watched = [index for index, _ in problem.system.watched_events(problem.p)]
    assert watched == [0, 2, 3]  # theta_min and the switches of d1, d2 (d3 = 0 cannot switch)
    # rtol 1e-12: down to ~3e-11 either code can resolve one of the shortest sticks otherwise
    # (Fz off by ~1e-3 against rtol 1e-13, with the same number of switches)
    theirs = bench.first_run_peer(scene, "DOP853", 1e-12)
    ours = bench.first_run_ours(scene, 1e-12)
    assert theirs.row["stop_reason"] == "t_end" and theirs.row["rhs_evals"] > 0
    # the unbent start rings the bending mode and theta' sticks and slips ~16 times in 0.5 s;
    # how many of the shortest sticks a run resolves depends on its steps (both codes move
    # between 31 and 35 switches in 0.3 s over rtol 1e-8 ... 1e-12)
    assert ours.row["segments"] > 30 and abs(theirs.row["segments"] - ours.row["segments"]) <= 4
    errors, n = bench.signal_errors(theirs.signals, ours.signals)
    assert n == len(ours.signals["t"]) and errors["theta"] < 1e-9 and errors["phidot"] < 1e-9, errors


def test_a_scipy_run_past_its_wall_cap_is_stopped_and_scored_invalid():
    """RK45 on the stiff knee takes minutes; the cap stops it with a named reason."""
    scene = make_scene("tiny_capped", t_end=0.5)
    stepper = ScipyStepper("RK45", wall_cap=0.2)  # it would take ~4 s
    problem = simulation.disk_problem(bench.with_rtol(scene, 1e-6))
    sol = driver.run(problem, stepper)
    assert sol.stop_reason == "failed: over the wall cap" and sol.stats["rhs_calls"] >= steppers.CLOCK_EVERY
    assert sol.y.shape[1] == physics.parameters.N_STATE and sol.t_stop < scene.t_end
    assert stepper.deadline == math.inf  # the next run is not cut short
    pt = bench.first_run_peer(scene, "RK45", 1e-6, wall_cap=0.2)
    assert pt.row["stop_reason"] == "failed: over the wall cap"
    ref = bench.first_run_ours(scene, 1e-10).signals
    assert not bench.score(pt.row, pt.signals, ref)["valid"]


def test_the_compiled_peers_solve_the_same_problem(quick_bench):
    """numbalsoda on the same RHS and per-component tolerances: its errors fall to those of the
    other methods, and it takes the same stop as ours."""
    result, _, _ = quick_bench
    methods = result["scenes"]["tiny"]["methods"]
    for name in bench.COMPILED_METHODS:
        rows = methods[name]["rows"]
        assert methods[name]["kind"].startswith("numbalsoda") and all(r["valid"] for r in rows)
        assert rows[0]["error"] > rows[-1]["error"] and rows[-1]["error"] < 1e-6, (name, rows)
    scene = make_scene(t_end=3.0, initial={"kind": "pseudosteady", "theta_deg": 1.5})
    ours = simulation.simulate(scene)
    problem = simulation.disk_problem(scene)
    theirs = simulation.trajectory(problem, driver.run(problem, steppers.NumbalsodaStepper("lsoda")))
    assert ours.stop_reason == theirs.stop_reason == "theta_min"
    assert theirs.signals["t"].size == ours.signals["t"].size and theirs.t_stop < ours.t_stop < theirs.t_stop + 1 / ours.fs
    errors, _ = bench.signal_errors(theirs.signals, ours.signals)
    assert max(errors.values()) < 1e-4


def test_a_compiled_peer_says_what_it_cannot_run():
    exact = make_scene(friction={"sign": "exact"})
    assert "exact friction law" in bench.peer_unavailable(exact, "numbalsoda_LSODA")
    assert bench.peer_unavailable(exact, "DOP853") is None and bench.peer_unavailable(make_scene(), "numbalsoda_DOP853") is None
    problem = simulation.disk_problem(exact)
    with pytest.raises(ValueError, match="numbalsoda locates no events"):
        driver.run(problem, steppers.NumbalsodaStepper("lsoda"))


def test_the_reference_checks_are_the_independent_runs_that_finish():
    """scipy's DOP853 (another code of our tableau) where the reference took no implicit step,
    Radau (another method) where it did; the error estimate is the largest difference over the
    finished checks."""
    assert bench.check_methods(0) == bench.check_methods(0, quick=True) == [("DOP853", 1e-13)]
    assert bench.check_methods(12) == [("Radau", 1e-10)] and bench.check_methods(12, quick=True) == []
    paper = make_scene("pseudosteady", t_end=0.3)
    _, info = bench.reference(paper)
    checks = info["checks"]
    assert info["implicit_steps"] > 0 and set(checks) == {"self_convergence", "Radau"} and checks["Radau"]["finished"]
    assert info["error_estimate"] == max(c["error"] for c in checks.values()) < 1e-8
    assert "scipy Radau at rtol 1e-10" in info["error_estimate_method"]


def test_a_peer_that_fails_stops_its_sweep_and_is_timed_once(monkeypatch):
    """With a wall cap no run can meet, every scipy run fails: three are run, each timed once,
    and the tighter tolerances are skipped with the reason."""
    from pipeline.studies.bench import work_precision

    monkeypatch.setattr(work_precision, "SCIPY_RUN_CAP_S", 1e-6)
    monkeypatch.setattr(steppers, "CLOCK_EVERY", 1)  # the clock read at every evaluation
    grid = {method: [1e-3, 1e-4, 1e-5, 1e-6, 1e-7] for method in bench.METHODS}
    record = bench.bench_scene(make_scene("tiny", t_end=0.1, friction={"width": 0.1}), tolerances=grid, repeats=3,
                               quick=True, methods=("ours", "RK45"))
    rk45 = record["methods"]["RK45"]
    assert [r["tolerance"] for r in rk45["rows"]] == [1e-3, 1e-4, 1e-5]
    assert all(not r["valid"] and r["runs"] == 1 for r in rk45["rows"])
    assert [s["tolerance"] for s in rk45["skipped"]] == [1e-6, 1e-7]
    assert "the last 3 tolerances failed" in rk45["skipped"][0]["reason"]
    assert all(r["valid"] for r in record["methods"]["ours"]["rows"])
