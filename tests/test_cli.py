"""The command line end to end, in fresh processes."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from pipeline.schema.signals import SIGNALS

SCENE = {
    "disk": {"E": "193e9", "rho": 7860, "nu": 0.3, "R": 0.5, "c": 0.01},
    "g": 9.81,
    "dissipation": {"d": [30, 3, 0], "beta": 100},
    "initial": {"kind": "pseudosteady", "theta_deg": 20, "b": 0.0, "P": [1.0, 1.0]},
    "t_end": 0.5,
}


def euler_disk(*args, cwd):
    return subprocess.run([sys.executable, "-m", "pipeline", *args], cwd=cwd, capture_output=True, text=True,
                          env={**os.environ, "PYTHONWARNINGS": "ignore"}, timeout=300)


@pytest.fixture
def project(tmp_path):
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"scenes": {"short": SCENE}}))
    return tmp_path


def test_simulate_writes_trajectory_and_run_record(project):
    done = euler_disk("simulate", "short", "-o", "out", "--fs", "1000", "--set", "t_end=0.25", "-q", cwd=project)
    assert done.returncode == 0, done.stderr
    with np.load(project / "out" / "trajectory.npz") as npz:
        assert set(npz.files) == set(SIGNALS)
        np.testing.assert_array_equal(npz["t"], np.arange(251) / 1000.0)
        assert np.all(npz["Fz"] > 0) and np.all(np.isfinite(npz["w1"]))
    run = json.loads((project / "out" / "run.json").read_text())
    assert run["stop_reason"] == "t_end" and run["scene"]["t_end"] == 0.25
    assert run["solver"]["steps"] > 0 and run["solver"]["rhs_evaluations"] > 12 * run["solver"]["steps"]
    assert run["checks"]["energy_budget_error"] < 1e-8 and run["checks"]["rolling_residual"] < 1e-12
    assert run["units"]["Fz"] == "N"


def test_scene_file_and_default_output_dir(project):
    (project / "mine.yaml").write_text(yaml.safe_dump({**SCENE, "t_end": 0.1}))
    done = euler_disk("simulate", "mine.yaml", "-q", cwd=project)
    assert done.returncode == 0, done.stderr
    assert (project / "data" / "mine" / "trajectory.npz").exists()


def _stamps(*folders):
    return {path: path.stat().st_mtime_ns for folder in folders for path in folder.rglob("*") if path.is_file()}


def test_run_in_parallel_then_a_rerun_writes_nothing(project):
    scenes = {"short": SCENE, "soft": {**SCENE, "disk": {**SCENE["disk"], "E": "96.5e9"}}}
    (project / "params.yaml").write_text(yaml.safe_dump({"scenes": scenes}))
    first = euler_disk("run", "-q", "-j", "2", cwd=project)
    assert first.returncode == 0, first.stderr
    for name in scenes:  # every stage of both scenes, each worker's lines as they came
        assert f"{name}: drew " in first.stdout and f"{name}: analyzed " in first.stdout
    assert "soft vs short (E x 0.5)" in first.stdout and "index -> reports/index.html" in first.stdout
    stamps = _stamps(project / "data", project / "reports")
    assert len([path for path in stamps if path.suffix == ".png"]) >= 20
    second = euler_disk("run", "-q", cwd=project)
    assert second.returncode == 0 and second.stdout == "", second.stderr
    assert "short: up to date in data/short and reports/short" in second.stderr
    assert "index up to date in reports/index.html" in second.stderr
    assert _stamps(project / "data", project / "reports") == stamps          # no figure redrawn, nothing written
    (project / "reports" / "soft" / "w1.png").unlink()
    third = euler_disk("run", "-q", cwd=project)
    assert "soft: drew 1 figure (" in third.stdout and "short: up to date" in third.stderr


def test_an_edited_package_source_makes_earlier_runs_stale(monkeypatch):
    from pipeline.stages import common
    from conftest import make_scene

    scene = make_scene()
    before = common.simulation_digest(scene, 2000.0)
    assert common.simulation_digest(scene, 2000.0) == before
    monkeypatch.setattr(common, "closure_digest", lambda *names: "0" * 40)  # as after an edit of a module it runs
    assert common.simulation_digest(scene, 2000.0) != before


@pytest.mark.parametrize("args, field", [
    (["simulate", "short", "--set", "disk.E=-1"], "disk.E"),
    (["simulate", "short", "--set", "disk.Rr=1"], "disk.Rr"),
    (["simulate", "nosuch"], "nosuch"),
    (["simulate", "short", "--set", "initial.theta_deg=95"], "initial.theta_deg"),
    (["simulate", "short", "-o", "/proc/forbidden"], "-o"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(project, args, field):
    out = project / "data" / "short"
    out.mkdir(parents=True)
    (out / "run.json").write_text("old")
    done = euler_disk(*args, "-q", cwd=project)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and lines[0].startswith("error: ")
    assert sorted(p.name for p in out.iterdir()) == ["run.json"] and (out / "run.json").read_text() == "old"


def test_help_names_every_command():
    done = subprocess.run([sys.executable, "-m", "pipeline", "--help"], capture_output=True, text=True)
    assert done.returncode == 0
    for command in ("simulate", "analyze", "render", "report", "compare", "run", "bench", "stress", "sweep"):
        assert command in done.stdout


@pytest.mark.parametrize("argv, folder", [(["bench"], "reports/bench"), (["bench", "--quick"], "reports/bench-quick"),
                                          (["stress", "--quick"], "reports/stress-quick"),
                                          (["stress", "--quick", "-o", "elsewhere"], "elsewhere")])
def test_a_quick_study_never_overwrites_the_full_one(argv, folder):
    from pipeline.cli import _study_output, build_parser

    assert _study_output(build_parser().parse_args(argv)) == Path(folder)
