"""The analyze stage: its methods on synthetic signals, and end to end on a simulated scene."""
import json
import re

import numpy as np
import pytest

from pipeline.analysis.frequencies import forced_tracks, ratio_by_theta, rigid_nutation_ratio, window_mean
from pipeline.analysis.natural import ESTIMATORS, natural_summary, natural_track, stick_mask, w1_resolution
from pipeline.analysis.measure import ANALYSES, measure
from pipeline.scene import SceneError
from pipeline.stages import run_analyze, run_simulate

from conftest import make_scene

FS = 2000.0


def synthetic(duration=15.0, ratio=0.79, seed=3):
    """A disk-like signal set: forced chirp 2 -> ~20 Hz on a drifting sag, an 80.3 Hz tone, noise.

    psi' is set so that the forced frequency is ``ratio`` x |psi'| / 2 pi, as in the paper's disk.
    """
    t = np.arange(int(duration * FS) + 1) / FS
    n = 0.6
    t0 = 16.5
    f = 2.0 * (1 - t / t0) ** (-n)                                    # Hz, rises to ~20 Hz
    phase = 2 * np.pi * 2.0 * t0 / (1 - n) * (1 - (1 - t / t0) ** (1 - n))  # exact integral of f
    rng = np.random.default_rng(seed)
    w1 = (-1e-4 * (0.5 + 0.2 * t / duration) + 1e-5 * np.sin(phase) + 2e-7 * np.sin(2 * np.pi * 80.3 * t)
          + 1e-8 * rng.standard_normal(t.size))
    fz = 600 + 50 * np.sin(phase) + 0.1 * rng.standard_normal(t.size)
    s = {"t": t, "w1": w1, "Fz": fz, "Fx": 20 + 5 * np.sin(phase), "Fy": np.zeros_like(t),
         "psidot": -2 * np.pi * f / ratio, "phidot": 2 * np.pi * f / ratio, "theta": np.full_like(t, 0.3)}
    return s, f


def test_forced_track_follows_the_chirp_within_half_a_percent():
    s, f = synthetic()
    tracks = forced_tracks(s, FS)
    truth = np.interp(tracks["t"], s["t"], f)
    good = np.isfinite(tracks["f_forced"])
    assert np.count_nonzero(good) > 0.9 * good.size and tracks["t"][-1] > 13.0
    assert np.median(np.abs(tracks["f_forced"][good] / truth[good] - 1)) < 5e-3
    assert np.nanmedian(np.abs(tracks["f_forced_Fz"] / truth - 1)) < 5e-3
    ratio = tracks["f_forced"] / tracks["psidot_hz"]
    assert np.nanmedian(ratio) == pytest.approx(0.79, rel=5e-3)
    # The track starts within two periods of the 2 Hz start, on shorter windows with wider errors.
    first = np.flatnonzero(good)[0]
    assert tracks["t"][first] < 2 / 2.0
    assert tracks["window_s"][first] < 0.6 * np.max(tracks["window_s"][tracks["t"] > 2.5])
    assert abs(tracks["f_forced"][first] / truth[first] - 1) < 3 * tracks["f_forced_err"][first] / truth[first] + 5e-3


def test_natural_track_finds_the_tone_within_0p1_hz():
    s, _ = synthetic()
    track = natural_track(s, FS, (50.0, 120.0))
    assert abs(np.nanmedian(track.hz) - 80.3) < 0.1
    assert np.nanmedian(track.hz_err) < 0.1


def stick_slip_signal(stick_s, slip_s=0.4, stick_hz=50.0, slip_hz=80.0, duration=8.0):
    """w1 ringing at ``stick_hz`` while theta' = 0 and at ``slip_hz`` while it slips, phase-continuous."""
    t = np.arange(int(duration * FS) + 1) / FS
    stuck = (t % (stick_s + slip_s)) < stick_s
    phase = 2 * np.pi * np.cumsum(np.where(stuck, stick_hz, slip_hz)) / FS
    w1 = -1e-4 + 1e-6 * np.sin(phase) + 1e-9 * np.random.default_rng(5).standard_normal(t.size)
    return {"t": t, "w1": w1, "thetadot": np.where(stuck, 0.0, 0.3)}, stuck


def test_natural_frequency_is_measured_per_phase_and_the_error_covers_the_estimators():
    s, stuck = stick_slip_signal(stick_s=0.3)
    stick = stick_mask(s["thetadot"], sign_law="smooth", width=1e-7, d1=30.0)
    assert np.array_equal(stick, stuck)
    references = {"rim_held_hz": 50.0, "free_hz": 100.0, "rolling_hz": 80.0}
    track = natural_track(s, FS, (40.0, 120.0))
    out = natural_summary(s, FS, track, stick=stick, references=references, predicted={"slip": 80.0, "stick": 50.0})
    assert out["stick_fraction"] == pytest.approx(np.mean(stuck)) and 0.4 < out["stick_fraction"] < 0.46
    assert out["slip_hz"] == pytest.approx(80.0, abs=0.3) and out["stick_hz"] == pytest.approx(50.0, abs=0.3)
    for phase in ("slip", "stick"):
        values = [v for v in out[f"{phase}_estimators"].values() if v is not None]
        assert len(values) >= 3
        assert out[f"{phase}_hz_err"] >= 0.5 * (max(values) - min(values))
    # Over the whole run the estimators disagree (the tone jumps): the error says so.
    values = [out["estimators"][name] for name in ESTIMATORS if out["estimators"][name] is not None]
    assert out["hz_err"] >= 0.5 * (max(values) - min(values)) > 1.0


def test_a_mode_that_rings_within_the_integrations_resolution_is_not_measured():
    """The same 1e-6 m ringing is measured when the run resolves w1 to 1e-12 m, and refused with
    the reason when its resolution is 2e-7 m (10 x that is above it): then it is the integrator's error, not the disk."""
    s, stuck = stick_slip_signal(stick_s=0.3)
    stick = stick_mask(s["thetadot"], sign_law="smooth", width=1e-7, d1=30.0)
    references = {"rim_held_hz": 50.0, "free_hz": 100.0, "rolling_hz": 80.0}
    track = natural_track(s, FS, (40.0, 120.0))

    def summary(resolution_m):
        return natural_summary(s, FS, track, stick=stick, references=references,
                               predicted={"slip": 80.0, "stick": 50.0}, resolution_m=resolution_m)

    fine, coarse = summary(1e-12), summary(2e-7)
    assert fine["slip_hz"] == pytest.approx(80.0, abs=0.3) and fine["stick_hz"] == pytest.approx(50.0, abs=0.3)
    assert fine["hz"] is not None
    for phase in ("slip", "stick"):
        assert coarse[f"{phase}_hz"] is None and coarse[f"{phase}_hz_err"] is None
        assert "does not ring above the integration's resolution" in coarse[f"{phase}_reason"]
    assert coarse["hz"] is None and "(2e-07 m)" in coarse["reason"]


def test_the_resolution_on_w1_is_its_atol_and_rtol_times_its_peak():
    solver = {"rtol": 1e-10, "atol": [0.0] * 11}
    solver["atol"][5] = 3e-19  # w1's slot in the state
    assert w1_resolution(np.array([1e-9, -4e-9, 2e-9]), solver) == pytest.approx(3e-19 + 4e-19)


def test_a_stick_too_short_to_measure_is_null_with_its_reason():
    s, stuck = stick_slip_signal(stick_s=0.015)
    stick = stick_mask(s["thetadot"], sign_law="smooth", width=1e-7, d1=30.0)
    track = natural_track(s, FS, (40.0, 120.0))
    out = natural_summary(s, FS, track, stick=stick, references={"rim_held_hz": 50.0, "free_hz": 100.0,
                                                                "rolling_hz": 80.0},
                          predicted={"slip": 80.0, "stick": 50.0})
    assert out["stick_hz"] is None and re.search(r"lasts 15(\.5)? ms = 0\.[78]\d? cycles", out["stick_reason"])
    assert out["slip_hz"] == pytest.approx(80.0, abs=0.5)
    assert "slip_reason" not in out


def test_nothing_sticks_without_d1():
    assert not stick_mask(np.zeros(5), sign_law="smooth", width=1e-7, d1=0.0).any()
    assert stick_mask(np.array([0.0, 1e-7, 1e-5]), sign_law="exact", width=1e-7, d1=1.0).tolist() == [True, False,
                                                                                                       False]


def test_ratios_are_binned_by_theta_in_degrees():
    theta = np.radians(np.array([20.2, 19.6, 19.4, 18.9, 10.0]))
    ratio = np.array([0.8, 0.9, np.nan, 1.0, 2.0])
    rows = ratio_by_theta(theta, {"r": ratio}, errors={"r": np.full(5, 0.04)})
    assert [row["theta_deg"] for row in rows] == [20.0, 19.0, 10.0]
    assert [row["frames"] for row in rows] == [2, 1, 1]  # the NaN frame is not counted
    assert rows[0]["r"] == pytest.approx(0.85) and rows[1]["r"] == pytest.approx(1.0)
    assert rows[0]["r_err"] == pytest.approx(np.hypot(0.04, 0.05)) and rows[1]["r_err"] == pytest.approx(0.04)
    assert rigid_nutation_ratio(np.radians(20.0)) / np.cos(np.radians(20.0)) == pytest.approx(0.8402, abs=1e-4)


def test_window_mean_of_a_line_is_its_centre_value():
    t = np.arange(1001) / 100.0
    np.testing.assert_allclose(window_mean(t, 3 * t + 1, np.array([2.0, 5.0]), 0.5), [7.0, 16.0], rtol=1e-12)


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    run_simulate(make_scene(t_end=6.0), out, fs=1000.0)
    return out


def test_end_to_end_summary_has_every_field_with_units(paper_run):
    summary = run_analyze(paper_run)
    on_disk = json.loads((paper_run / "analysis.json").read_text())
    assert on_disk["forced"]["ratio_psidot_median"] == pytest.approx(summary["forced"]["ratio_psidot_median"])
    for key in ("ratio_psidot_median", "ratio_psidot_p5", "ratio_psidot_p95", "correlation_psidot"):
        assert isinstance(on_disk["forced"][key], float)
    natural = on_disk["natural"]
    for key in ("hz", "hz_err", "predicted_hz", "rim_held_hz", "free_hz", "rolling_hz", "slip_hz", "slip_hz_err",
                "stick_fraction", "stick_predicted_hz"):
        assert isinstance(natural[key], float)
    # The references against their closed forms (modal masses m/3, m/12, 2m/15).
    disk = make_scene(t_end=6.0).disk
    for key, mass in (("rim_held_hz", 1 / 3), ("free_hz", 1 / 12), ("rolling_hz", 2 / 15)):
        assert natural[key] == pytest.approx(np.sqrt(disk.stiffness / (mass * disk.mass)) / (2 * np.pi), rel=1e-12)
    assert 0.02 < natural["stick_fraction"] < 0.2
    assert natural["stick_hz"] is None and "cycles" in natural["stick_reason"]
    assert natural["slip_hz"] == pytest.approx(natural["slip_predicted_hz"], abs=3 * natural["slip_hz_err"])
    assert natural["stick_predicted_hz"] == pytest.approx(natural["rim_held_hz"], rel=0.02)
    contact = on_disk["contact"]
    assert set(contact["slip_onset_s"]) == {"0.2", "0.3", "0.5"}
    assert {"liftoff_s", "min_normal_N", "min_normal_t"} <= set(contact)
    assert {"n", "n_err", "t0", "t0_err", "window_s", "window_spread", "t0_beyond_data_s"} <= set(on_disk["rise_fit"])
    rows = on_disk["forced"]["ratio_vs_theta"]
    assert rows[0]["theta_deg"] >= 18.0 and sum(row["frames"] for row in rows) == on_disk["forced"]["frames"]
    assert isinstance(on_disk["forced"]["ratio_wobble_pred_b0_median"], float)
    with np.load(paper_run / "analysis.npz") as npz:
        names = set(npz.files)
        for name in ("t", "f_forced", "f_forced_err", "psidot_hz", "phidot_hz", "f_wobble_pred", "f_natural",
                     "f_natural_err", "f_natural_pred"):
            assert name in names and on_disk["units"][name] in ("s", "Hz")
        # The paper's disk: forced frequency tracks psi' closely in shape, below it in value,
        # and agrees with the linearized wobble of the pseudosteady motion within a few per cent.
        assert 0.7 < on_disk["forced"]["ratio_psidot_median"] < 0.9
        assert on_disk["forced"]["correlation_psidot"] > 0.99
        assert 0.9 < on_disk["forced"]["ratio_wobble_pred_median"] < 1.1
        assert abs(natural["hz"] - natural["predicted_hz"]) <= 2 * natural["hz_err"] < 6.0
        assert natural["slip_hz_err"] < 1.5
        assert np.all(np.isfinite(npz["f_wobble_pred"]))


def test_scene_chooses_its_analyses(paper_run):
    s = dict(np.load(paper_run / "trajectory.npz"))
    result = measure(s, make_scene(t_end=6.0), 1000.0, analyses=("contact",))
    assert set(result.summary) == {"analyses", "contact", "units"}
    assert "f_forced" not in result.tracks and "friction_ratio" in result.tracks


def test_too_short_run_skips_the_forced_analysis_with_a_reason():
    traj_scene = make_scene(t_end=1.0)
    from pipeline import simulate
    s = simulate(traj_scene, fs=1000.0).signals
    result = measure(s, traj_scene, 1000.0, analyses=ANALYSES)
    assert "forced" in result.summary["skipped"] and "rise_fit" in result.summary["skipped"]
    natural = result.summary["natural"]
    # The first second sticks 28 % of the time: the whole-run estimators disagree, and say so.
    assert abs(natural["hz"] - 84.3) <= natural["hz_err"] and natural["slip_hz"] == pytest.approx(84.3, abs=1.5)


def test_missing_run_names_the_fix(tmp_path):
    with pytest.raises(SceneError, match="euler-disk simulate"):
        run_analyze(tmp_path)


def test_unknown_analysis_is_refused(tmp_path):
    bad = {"t_end": 0.1, "analysis": ["forced", "spectrum"]}
    run_simulate(make_scene(model="flexible", **bad), tmp_path / "flexible", fs=500.0)
    with pytest.raises(SceneError, match="unknown analysis 'spectrum'"):
        run_analyze(tmp_path / "flexible")
    assert not (tmp_path / "flexible" / "analysis.json").exists()
    # With model: auto the choice of the model reads the list: the simulate stage refuses it.
    with pytest.raises(SceneError, match="unknown analysis 'spectrum'"):
        run_simulate(make_scene(model="auto", **bad), tmp_path / "auto", fs=500.0)
    assert not (tmp_path / "auto" / "trajectory.npz").exists()


def test_rigid_model_says_it_has_no_natural_frequency():
    from pipeline import simulate
    scene = make_scene(model="rigid", t_end=9.0)
    result = measure(simulate(scene, fs=500.0).signals, scene, 500.0)
    assert "no bending mode" in result.summary["skipped"]["natural"] and "natural" not in result.summary
    assert result.summary["forced"]["source"] == "Fz"
    assert 0.7 < result.summary["forced"]["ratio_psidot_median"] < 0.9


def test_a_run_too_short_for_any_track_still_gives_the_contact_diagnostics():
    from pipeline import simulate
    scene = make_scene(t_end=0.01)
    result = measure(simulate(scene, fs=500.0).signals, scene, 500.0)
    assert {"forced", "natural", "rise_fit"} <= set(result.summary["skipped"])
    assert result.summary["contact"]["min_normal_N"] > 0


def test_each_phase_is_measured_around_its_own_prediction_when_the_other_dominates():
    # theta' sticks 1.0 s of every 1.4 s: the whole-run tracker sits at the stick's 50 Hz, and the
    # slip phase is still found at its 80 Hz.
    s, stuck = stick_slip_signal(stick_s=1.0, slip_s=0.4, duration=8.4)
    stick = stick_mask(s["thetadot"], sign_law="smooth", width=1e-7, d1=30.0)
    out = natural_summary(s, FS, natural_track(s, FS, (40.0, 120.0)), stick=stick,
                          references={"rim_held_hz": 50.0, "free_hz": 100.0, "rolling_hz": 80.0},
                          predicted={"slip": 80.0, "stick": 50.0})
    assert out["hz"] == pytest.approx(50.0, abs=0.5)
    assert out["slip_hz"] == pytest.approx(80.0, abs=0.5) and out["slip_hz_err"] < 1.0
    assert out["stick_hz"] == pytest.approx(50.0, abs=0.3) and out["stick_hz_err"] < 0.5


def test_a_phase_whose_band_is_not_sampled_says_so_instead_of_failing():
    s, _ = stick_slip_signal(stick_s=0.3)
    stick = stick_mask(s["thetadot"], sign_law="smooth", width=1e-7, d1=30.0)
    out = natural_summary(s, FS, natural_track(s, FS, (40.0, 120.0)), stick=stick,
                          references={"rim_held_hz": 50.0, "free_hz": 100.0, "rolling_hz": 80.0},
                          predicted={"slip": 850.0, "stick": 50.0})
    assert out["slip_hz"] is None and "sample rate" in out["slip_reason"]
    assert out["stick_hz"] == pytest.approx(50.0, abs=0.3)


def test_the_exact_friction_law_sticks_where_theta_dot_is_zero():
    from pipeline import simulate
    scene = make_scene(t_end=3.0, friction={"sign": "exact"})
    s = simulate(scene, fs=1000.0).signals
    natural = measure(s, scene, 1000.0, analyses=("natural",)).summary["natural"]
    assert natural["stick_fraction"] == pytest.approx(np.mean(s["thetadot"] == 0.0))
    assert 0.02 < natural["stick_fraction"] < 0.3
    assert natural["slip_hz"] == pytest.approx(natural["slip_predicted_hz"], abs=3 * natural["slip_hz_err"])
