"""Stress report: a quick run of every section, and the logic of its verdicts."""
import json
import math

import pytest

from pipeline.report.stress_page import FIGURES
from pipeline.studies import stress
from pipeline.physics.friction import DEFAULT_WIDTH
from pipeline.scene import scene_from_dict


@pytest.fixture(scope="module")
def quick_stress(tmp_path_factory):
    out = tmp_path_factory.mktemp("stress")
    messages = []
    summary = stress.run_stress(out_dir=out, quick=True, progress=messages.append)
    return summary, out, messages


def test_summary_schema_is_complete(quick_stress):
    _, out, messages = quick_stress
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["quick"] is True
    for key in ("scenes", "finished", "stopped", "rejected", "crashes", "nonfinite", "worst_energy_closure",
                "crash_examples", "analysis_crashes", "empty_trajectories"):
        assert key in on_disk["fuzz"], key
    assert on_disk["fuzz"]["scenes"] == 3
    for row in on_disk["friction_law"]:
        assert {"width", "max_rel_change", "per_signal", "steps", "run_s"} <= set(row)
    assert set(on_disk["friction_law_converged_width"]) == {"1e-3", "1e-6"}
    for row in on_disk["tolerance"]:
        assert {"rtol", "error", "steps"} <= set(row)
    assert len(on_disk["tolerance"]) == 2
    assert {"t_end", "energy_drift", "max_constraint_residual"} <= set(on_disk["long_run"])
    assert on_disk["long_run"]["t_end"] == 5.0
    assert len({r["E"] for r in on_disk["stiffness"]["rows"]}) == 2
    assert set(on_disk["stiffness"]["handover"]) == {"quasistatic", "rigid"}
    assert {r["scene"] for r in on_disk["end_of_motion"]["rows"]} == {"pseudosteady", "soft", "nonsteady"}
    hostile = on_disk["hostile"]
    assert hostile["cases"] == 5 and hostile["outcomes"] == {"refused": 5} and hostile["as_expected"] == 5, hostile
    assert all(r["seconds"] < 10 and r["message"].startswith("error: ") for r in hostile["rows"])
    for name in FIGURES:
        assert (out / name).stat().st_size > 1000, name
        assert f'src="{name}"' in (out / "index.html").read_text()
    assert messages and all(isinstance(m, str) for m in messages)


def test_no_crash_no_nan(quick_stress):
    summary, _, _ = quick_stress
    fuzz = summary["fuzz"]
    assert fuzz["crashes"] == 0 and fuzz["nonfinite"] == 0, fuzz
    assert fuzz["finished"] + sum(fuzz["stopped"].values()) + fuzz["rejected"] == fuzz["scenes"]
    assert fuzz["worst_energy_closure"] < stress.ENERGY_CLOSURE_TOL
    assert summary["long_run"]["finite"]
    assert summary["long_run"]["energy_drift"] < 1e-9
    assert summary["long_run"]["max_constraint_residual"] < 1e-12
    for row in summary["end_of_motion"]["rows"] + summary["stiffness"]["rows"]:
        assert row["finite"], row


def test_friction_law_changes_shrink_with_the_width(quick_stress):
    rows = quick_stress[0]["friction_law"]
    assert [r["width"] for r in rows] == sorted((r["width"] for r in rows), reverse=True)
    assert rows[0]["max_rel_change"] is None
    changes = [r["max_rel_change"] for r in rows[1:]]
    assert len(changes) >= 2 and all(b < a for a, b in zip(changes, changes[1:])), changes
    # the widths converge to the exact law, about linearly in the width
    to_exact = [r["to_exact"]["theta"] for r in rows]
    assert all(b < a / 3 for a, b in zip(to_exact, to_exact[1:])), to_exact


def test_tolerance_errors_fall(quick_stress):
    summary = quick_stress[0]
    rows = summary["tolerance"]
    assert rows[0]["rtol"] > rows[1]["rtol"] and rows[1]["error"] < rows[0]["error"]
    assert 0.5 < summary["tolerance_order"] < 2.0


def test_stiffness_rigid_models_approach_flexible_as_E_grows(quick_stress):
    section = quick_stress[0]["stiffness"]
    rows = section["rows"]
    assert set(section["widths"]) == {DEFAULT_WIDTH, 0.1} and "handover_motion" in section
    for width in section["widths"]:
        rigid = sorted((r for r in rows if r["model"] == "rigid" and r["width"] == width), key=lambda r: r["E"])
        assert len(rigid) == 2 and rigid[1]["error_motion"] < rigid[0]["error_motion"] / 10
    assert all(r["error"] == 0.0 for r in rows if r["model"] == "flexible")


def test_converged_width_is_where_every_later_change_is_small():
    rows = [{"width": w, "max_rel_change": c} for w, c in
            [(1e-1, None), (1e-2, 5e-2), (1e-3, 5e-4), (1e-4, 2e-3), (1e-5, 4e-4), (1e-6, 3e-5)]]
    assert stress.converged_widths(rows) == {"1e-3": 1e-4, "1e-6": None}
    assert stress.converged_widths(rows[:2]) == {"1e-3": None, "1e-6": None}


def test_handover_needs_accuracy_and_savings_from_there_on():
    def row(E, model, error, rhs):
        return {"E": E, "model": model, "error": error, "rhs_evaluations": rhs, "run_s": 1.0, "natural_hz": 1.0}
    rows = []
    for E, err, rhs in [(1e9, 1e-1, 50), (1e10, 5e-4, 50), (1e11, 2e-3, 50), (1e12, 1e-4, 50)]:
        rows += [row(E, "flexible", 0.0, 100), row(E, "rigid", err, rhs), row(E, "quasistatic", err, 200)]
    ho = stress.handover(rows)
    assert ho["rigid"]["E"] == 1e12 and ho["rigid"]["rhs_ratio"] == 0.5
    assert ho["quasistatic"]["E"] is None


def test_fuzz_scenes_are_reproducible_and_inside_the_box():
    for i in range(200):
        data = stress.fuzz_scene(7, i)
        assert data == stress.fuzz_scene(7, i)
        scene = scene_from_dict(data, name="f")          # the box draws only valid scenes
        d = scene.disk
        assert 0.01 <= d.R <= 1 and 0.005 <= d.c / d.R <= 0.1 and 1e8 <= d.E <= 1e12
        assert 500 <= d.rho <= 20000 and 0 <= d.nu <= 0.49 and 0.5 <= scene.t_end <= 3
        assert 3 <= scene.initial.theta_deg <= 85
        if scene.initial.kind == "axis_spin":
            assert 0.1 <= abs(scene.initial.omega) <= 30
        else:
            assert scene.initial.b > -d.R * math.cos(math.radians(scene.initial.theta_deg)) / 6
    assert stress.fuzz_scene(7, 0) != stress.fuzz_scene(8, 0)


def test_a_rejected_fuzz_scene_is_counted_not_crashed():
    data = stress.fuzz_scene(0, 0)
    data["disk"]["E"] = -1.0
    rec = stress.run_fuzz_scene(data)
    assert rec["outcome"] == "rejected" and "disk.E" in rec["error"]
    summary = stress.summarize_fuzz([dict(rec, index=0)])
    assert summary["rejected"] == 1 and summary["crashes"] == 0
