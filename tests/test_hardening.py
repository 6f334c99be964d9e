"""Values that validate but could not run: refused at load with the range, or ended with a named
reason; never a traceback, a hang or a partial output."""
import json
import math
import time
import warnings

import numpy as np
import pytest
import yaml

from pipeline import stages
from pipeline._numba_cache import kernel
from pipeline.cli import main
from pipeline.scene import SceneError, load_scene, paper_scene
from pipeline.stages.common import file_digest, read_audio_record
from pipeline import simulation as sim
from pipeline.integrate import driver
from pipeline.integrate.steppers import CompiledStepper
from pipeline.simulation import simulate

from conftest import make_scene


@pytest.mark.parametrize("override, message", [
    ("solver.rtol=1e-160", "solver.rtol: must be in [1e-14, 1e-2], got 1e-160"),
    ("dissipation.d=[0,0,1e150]", "dissipation.d[2]: must be at most 10 m g R = 3028 N m for this disk"),
    ("g=1e100", "g: must be in (0, 1e3], got 1e+100"),
    ("initial.b=1e300", "initial.b: must be at most 100 R = 50 m in size"),
    ("friction.width=1e-100", "friction.width: must be in [1e-12, 1e3], got 1e-100"),
    ("disk.rho=1e-300", "disk.rho: must be in [1, 100000], got 1e-300"),
    ("disk.c=1e-120", "disk.c: must be between 0.0001 R and R"),
    ("initial.theta_deg=1e-298", "initial.theta_deg: must be in [0.001, 90)"),
    ("initial.theta_deg=0.5", "initial.theta_deg: is below the stop angle solver.theta_min_deg = 1"),
    ("disk.E=1e300", "disk.E: must be in [1000, 1e+16]"),
    ("t_end=1e6", "t_end: 1e+06 s at 2000 Hz needs ~800,052 MB of working memory"),
], ids=lambda v: v.split("=")[0] if "=" in v and ":" not in v else None)
def test_values_beyond_what_can_run_are_refused_with_their_range(tmp_path, capsys, override, message):
    tick = time.perf_counter()
    code = main(["simulate", "pseudosteady", "-o", str(tmp_path / "out"), "-q", "--set", override])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not (tmp_path / "out").exists()          # refused before the folder is made
    assert time.perf_counter() - tick < 10.0


def test_the_working_memory_cap_is_the_scene_s_to_raise():
    scene = load_scene("pseudosteady", overrides=["t_end=2", "solver.fs=2e6", "solver.max_memory_mb=1000"])
    with pytest.raises(Exception, match=r"t_end: 2 s at 2e\+06 Hz needs ~1,652 MB .* raise solver.max_memory_mb"):
        simulate(scene)


def test_cyclic_angles_are_reduced_at_load():
    scene = make_scene(initial={"kind": "pseudosteady", "theta_deg": 20, "phi_deg": 1e300, "psi_deg": -725.5})
    assert 0.0 <= scene.initial.phi_deg < 360.0 and scene.initial.psi_deg == pytest.approx(354.5)
    traj = simulate(make_scene(t_end=0.2, initial={"kind": "pseudosteady", "theta_deg": 20, "phi_deg": 1e300}))
    assert traj.stop_reason == "t_end" and traj.checks["rolling_residual"] < 1e-9


def test_a_start_whose_arithmetic_has_lost_the_constraints_ends_as_constraint_residual():
    """phi = 1e300 rad in a state start (radians are not reduced): its trig is off by O(1)."""
    theta, radius = 0.3, 0.5
    q = [0.0, 0.0, radius * math.sin(theta), 1e300, theta, 0.0, 0.0]
    velocity = [0.2748436740445789, 0.39067621722007473, 0.0]   # rho x omega as the schema computes it
    traj = simulate(make_scene(t_end=0.3, initial={"kind": "state", "q": q, "qdot": [*velocity, 1, 0, 0, 0]}))
    assert traj.stop_reason == "constraint_residual" and traj.signals["t"].size == 1 and traj.t_stop == 0.0
    assert traj.checks["rolling_residual"] > sim.CONSTRAINT_BOUND


def test_a_run_ends_at_the_last_sample_within_the_constraint_bound(monkeypatch):
    scene = make_scene(t_end=0.3)
    problem = sim.disk_problem(scene)
    sol = driver.run(problem, CompiledStepper(sim.integrate_disk, method="auto"))
    full = sim.trajectory(problem, sol)
    holonomic, rolling = sim.constraint_residuals(full.signals, problem.p)
    residual = np.maximum(holonomic, rolling)
    bound = float(residual[:residual.size // 2].max())   # the first half's largest: exceeded later on
    first = int(np.flatnonzero(residual > bound)[0])
    assert residual.max() < 1e-12 and first >= residual.size // 2
    monkeypatch.setattr(sim, "CONSTRAINT_BOUND", bound)
    cut = sim.trajectory(problem, sol)
    assert cut.stop_reason == "constraint_residual" and cut.signals["t"].size == first
    assert cut.t_stop == full.signals["t"][first - 1]
    assert np.array_equal(cut.final_state[:5], [full.signals[k][first - 1] for k in ("x1", "y1", "phi", "theta", "psi")])
    assert cut.checks["rolling_residual"] <= bound


def test_a_division_by_zero_in_a_kernel_is_inf_not_an_exception():
    """The kernels' error model is numpy's: what overflows ends the run as nonfinite_state, in the loop."""
    inverse = kernel(lambda x: 1.0 / x)
    assert inverse(0.0) == math.inf and math.isnan(kernel(lambda x: x / x)(0.0))


def test_extremes_within_the_ranges_end_with_a_named_reason():
    scene = make_scene(t_end=0.2, dissipation={"d": [0, 0, 0], "beta": 1e300})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        traj = simulate(scene)
    assert traj.stop_reason in ("step_size_collapse", "nonfinite_state") and traj.signals["t"].size >= 1


def test_a_one_sample_run_goes_through_every_stage(tmp_path):
    scene = make_scene("blink", t_end=1e-9)
    run_dir = tmp_path / "blink"
    stages.run_simulate(scene, run_dir)
    summary = stages.run_analyze(run_dir)
    audio = stages.run_render(run_dir)
    assert audio["files"] == [] and set(audio["skipped"]) == {"physical", "pitch"}
    assert "nothing to hear" in audio["skipped"]["physical"]
    written = stages.run_report(run_dir, tmp_path / "reports" / "blink")["drawn"]
    assert "w1.png" in written and not any(name.startswith("spectrogram") for name in written)
    assert set(summary["skipped"]) == {"forced", "natural", "rise_fit"} and "too short" in summary["skipped"]["natural"]
    assert np.load(run_dir / "trajectory.npz")["t"].size == 1


@pytest.mark.parametrize("name", ["/abs/path", "../../x", "..", ".hidden", "a b", "x" * 65])
def test_a_scene_name_is_a_folder_name_never_a_path(tmp_path, capsys, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump({**paper_scene(t_end=0.01), "name": name}))
    code = main(["simulate", "scene.yaml", "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "name: must be a plain name" in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]  # nothing written anywhere


def test_a_completion_mark_naming_a_file_outside_the_run_is_not_followed(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "audio.json").write_text(json.dumps({"files": [{"path": "../../../etc/hostname", "kind": "pitch"}]}))
    with pytest.raises(SceneError, match=r"audio.json: names a file the render stage does not write "
                                         r"\('../../../etc/hostname'\); run 'euler-disk render .*' again"):
        read_audio_record(run_dir)
    (run_dir / "audio").mkdir()
    (run_dir / "audio" / "pitch.wav").write_bytes(b"RIFF")
    entry = {"path": "audio/pitch.wav", "kind": "pitch", "sha256": file_digest(run_dir / "audio" / "pitch.wav")}
    (run_dir / "audio.json").write_text(json.dumps({"files": [entry]}))
    assert read_audio_record(run_dir)["files"][0]["path"] == "audio/pitch.wav"


def test_a_truncated_trajectory_is_named_and_never_taken_as_up_to_date(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"scenes": {"short": paper_scene(t_end=0.3)}}))
    assert main(["simulate", "short", "-q"]) == 0
    npz = tmp_path / "data" / "short" / "trajectory.npz"
    npz.write_bytes(npz.read_bytes()[: npz.stat().st_size // 2])
    capsys.readouterr()
    assert main(["analyze", "data/short"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "trajectory.npz: is not the file run.json vouches for" in err[0], err
    assert "euler-disk simulate" in err[0]
    assert main(["run", "short", "-q"]) == 0          # run sees it is not up to date and simulates again
    assert "simulate up to date" not in capsys.readouterr().err
    stages.run_analyze(tmp_path / "data" / "short")   # the new pair is whole


def test_no_stage_publishes_an_analysis_of_another_trajectory(tmp_path):
    data = tmp_path / "data"
    for name, E in (("steel", 193e9), ("soft", 96.5e9)):
        stages.run_simulate(make_scene(name, t_end=0.3, disk={"E": E}), data / name)
        stages.run_analyze(data / name)
    assert stages.run_compare(data / "steel", data / "soft", tmp_path / "c.json")["differs_in"] == ["disk.E"]
    stages.run_simulate(make_scene("steel", t_end=0.3, disk={"E": 150e9}), data / "steel")  # not analyzed again
    stale = r"steel/analysis.json: was made from another trajectory .* 'euler-disk analyze .*steel' again"
    with pytest.raises(SceneError, match=stale):
        stages.run_report(data / "steel", tmp_path / "reports" / "steel")
    with pytest.raises(SceneError, match=stale):
        stages.run_compare(data / "steel", data / "soft", tmp_path / "c.json")
    with pytest.raises(SceneError, match=stale):
        stages.run_index(["steel", "soft"], data_dir=data, reports_dir=tmp_path / "reports")
    with pytest.raises(SceneError, match=stale):
        stages.run_render(data / "steel")
    (data / "soft" / "trajectory.npz").write_bytes(b"")                               # truncated
    with pytest.raises(SceneError, match=r"soft/trajectory.npz: is not the file run.json vouches for"):
        stages.run_index(["soft"], data_dir=data, reports_dir=tmp_path / "reports")


def test_audio_of_another_trajectory_is_never_published(tmp_path):
    run_dir = tmp_path / "steel"
    stages.run_simulate(make_scene("steel", t_end=0.3), run_dir)
    stages.run_analyze(run_dir)
    stages.run_render(run_dir)
    assert read_audio_record(run_dir)["files"]
    stages.run_simulate(make_scene("steel", t_end=0.3, disk={"E": 150e9}), run_dir)
    stages.run_analyze(run_dir)                                                      # rendered no more
    with pytest.raises(SceneError, match=r"audio.json: was rendered from another trajectory .* 'euler-disk render"):
        read_audio_record(run_dir)
    with pytest.raises(SceneError, match="rendered from another trajectory"):
        stages.run_report(run_dir, tmp_path / "reports" / "steel")
