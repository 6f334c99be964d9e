"""The verdicts on the paper's claims: from small synthetic inputs, and written by run_index."""
import json
import math

import numpy as np
import pytest

from pipeline.io import write_json
from pipeline.physics.kinematics import contact_path, frame
from pipeline.report import claims as C
from pipeline.report.html import index_page
from pipeline.stages import run_analyze, run_index, run_simulate

from conftest import make_scene, with_changes

SCENE = {
    "model": "flexible", "disk": {"E": 193e9, "rho": 7860.0, "nu": 0.3, "R": 0.5, "c": 0.01}, "g": 9.81,
    "dissipation": {"d": [30.0, 3.0, 0.0], "beta": 100.0},
    "initial": {"kind": "pseudosteady", "theta_deg": 20.0, "b": 0.0, "P": [1.0, 1.0], "phi_deg": 0.0,
                "psi_deg": 0.0},
    "t_end": 16.0, "friction": {"sign": "smooth", "width": 1e-7}, "mu": [0.2, 0.3, 0.5],
}
FORCED = {"ratio_psidot_median": 0.79, "ratio_psidot_p5": 0.78, "ratio_psidot_p95": 0.82,
          "correlation_psidot": 0.9999, "ratio_wobble_pred_median": 0.97}


def entry(changes=None, analysis=None, **arrays):
    """A ``runs`` value: the run record of SCENE with ``changes``, an analysis and arrays."""
    return {"run": {"scene": with_changes(SCENE, changes or {}), "t_stop_s": 16.0, "stop_reason": "t_end"},
            "analysis": analysis, **arrays}


def row(result, ident):
    (found,) = [r for r in result["claims"] if r["id"] == ident]
    return found


def rolling_path(a, b, *, theta=0.3, turns=6.5, n=3000, radius=0.5):
    """Signals of a disk whose contact point runs round the ellipse (a cos phi, b sin phi), m."""
    t = np.linspace(0.0, 6.0, n)
    phi = 2 * np.pi * turns * t / t[-1]
    x1 = a * np.cos(phi) - radius * np.cos(theta) * np.sin(phi)
    y1 = b * np.sin(phi) + radius * np.cos(theta) * np.cos(phi)
    return {"t": t, "x1": x1, "y1": y1, "z1": np.full(n, radius * np.sin(theta)), "phi": phi,
            "theta": np.full(n, theta), "psi": -1.8 * phi}


@pytest.mark.parametrize("ratio, correlation, verdict", [
    (0.79, 0.9999, C.SHAPE_ONLY), (1.01, 0.9999, C.HOLDS), (0.96, 0.995, C.HOLDS), (0.79, 0.9, C.FAILS),
])
def test_forced_against_psidot_by_the_thresholds(ratio, correlation, verdict):
    forced = {**FORCED, "ratio_psidot_median": ratio, "correlation_psidot": correlation}
    r = row(C.paper_claims({"pseudosteady": entry(analysis={"forced": forced})}), "4")
    assert r["verdict"] == verdict
    assert r["numbers"]["ratio_psidot_median"] == ratio and r["units"]["ratio_psidot_median"] == "1"
    assert r["decisive"] == ["ratio_psidot_median", "correlation_psidot"]


def test_missing_fields_give_null_verdicts_with_reasons():
    result = C.paper_claims({"pseudosteady": entry(analysis={"forced": {"ratio_psidot_median": 0.79}})})
    r = row(result, "4")
    assert r["verdict"] is None and r["numbers"]["correlation_psidot"] == C.NOT_MEASURED
    assert "correlation_psidot" in r["missing"] and "Not measured" in r["why"]
    for r in result["claims"]:
        assert r["verdict"] in (None, C.UNTESTABLE), r["id"]
        assert r["why"] and set(r["units"]) == set(r["numbers"])
    nothing = C.paper_claims({})
    assert set(nothing["scenes"].values()) == {None}
    assert all(r["verdict"] is None for r in nothing["claims"] if r["id"] != "7b")
    assert "no pseudosteady-start scene" in row(nothing, "1")["why"]


def test_liftoff_verdict_needs_the_late_normal_force_not_only_the_contact_block():
    analysis = {"contact": {"liftoff_s": None}, "stop_reason": "theta_min"}
    r = row(C.paper_claims({"pseudosteady": entry(analysis=analysis)}), "11")
    assert r["verdict"] is None and "min_normal_late_over_mg" in r["missing"]
    t = np.linspace(0.0, 4.0, 400)
    trajectory = {"t": t, "Fz": 605.0 + 10 * np.sin(9 * t), "theta": np.radians(20.0 - 4.5 * t)}
    r = row(C.paper_claims({"pseudosteady": entry(analysis=analysis, trajectory=trajectory)}), "11")
    assert r["verdict"] == C.FAILS
    assert r["numbers"]["min_normal_late_over_mg"] == pytest.approx(595.0 / (7860 * 0.01 * np.pi * 0.25 * 9.81),
                                                                    rel=1e-3)
    trajectory["Fz"] = 605.0 - 160.0 * t
    lifted = {"contact": {"liftoff_s": 3.78}, "stop_reason": "liftoff"}
    assert row(C.paper_claims({"pseudosteady": entry(analysis=lifted, trajectory=trajectory)}), "11")["verdict"] \
        == C.HOLDS


def test_scenes_are_found_by_what_they_are_not_by_name():
    runs = {"mild": entry({"disk.E": 96.5e9, "t_end": 8.0}), "steel": entry(),
            "damper": entry({"disk.E": 50e9, "dissipation.beta": 200.0}),  # not a material twin
            "spin": entry({"initial": {"kind": "axis_spin", "theta_deg": 20, "omega": -1.5, "P": [1, 1]}}),
            "lossless": entry({"dissipation": {"d": [0, 0, 0], "beta": 0}})}
    assert C.identify_scenes(runs) == {"reference": "steel", "softer": "mild", "sliding": None, "plate": None,
                                       "nonsteady": "spin", "conservative": "lossless"}
    del runs["mild"]
    assert C.identify_scenes(runs)["softer"] is None


def test_contact_path_is_the_rim_point_of_the_kinematics():
    s = rolling_path(0.5, 0.3)
    x, y = contact_path(s["x1"], s["y1"], s["phi"], s["theta"], 0.5)
    for i in (0, 777, 2999):
        _, _, _, rho = frame(s["phi"][i], s["theta"][i], 0.5)
        assert x[i] == pytest.approx(s["x1"][i] + rho[0], abs=1e-12)
        assert y[i] == pytest.approx(s["y1"][i] + rho[1], abs=1e-12)
    np.testing.assert_allclose(x, 0.5 * np.cos(s["phi"]), atol=1e-12)
    np.testing.assert_allclose(y, 0.3 * np.sin(s["phi"]), atol=1e-12)


@pytest.mark.parametrize("b, verdict", [(0.5, C.HOLDS), (0.48, C.HOLDS), (0.3, C.FAILS)])
def test_circular_path_holds_and_elongated_does_not(b, verdict):
    r = row(C.paper_claims({"pseudosteady": entry(trajectory=rolling_path(0.5, b))}), "8")
    assert r["verdict"] == verdict
    assert r["numbers"]["revolutions"] == 6  # the half turn at the end is not a revolution
    if b == 0.5:
        assert r["numbers"]["roundness_max"] < 1e-9 and r["numbers"]["radius_first_m"] == pytest.approx(0.5)
    if b == 0.3:
        assert r["numbers"]["roundness_max"] > C.ROUNDNESS_MAX


def bending(t, *, ring_rate):
    """w1: sag, a 2 Hz forced vibration, a ring from the unbent start and a steady 2e-7 m ring, m."""
    return (-1.2e-4 + 2.7e-6 * np.sin(2 * np.pi * 2.0 * t) + 1e-4 * np.exp(-ring_rate * t) * np.cos(2 * np.pi * 84 * t)
            + 2e-7 * np.cos(2 * np.pi * 84 * t + 1.0))


def test_natural_ringdown_envelope():
    t = np.arange(0, 4.0, 1 / 2000)
    ring = C.natural_ringdown(t, bending(t, ring_rate=50.0), 84.0)
    assert 0.6e-4 < ring["start_m"] < 1e-4
    assert ring["late_m"] == pytest.approx(2e-7, rel=0.1)
    assert C.natural_ringdown(t[:50], bending(t[:50], ring_rate=50.0), 84.0) == {"start_m": None, "late_m": None}


@pytest.mark.parametrize("ring_rate, verdict", [(50.0, C.HOLDS), (0.0, C.FAILS)])
def test_natural_weak_and_damped(ring_rate, verdict):
    t = np.arange(0, 4.0, 1 / 2000)
    analysis = {"forced": {**FORCED, "amplitude_m": 2.7e-6}, "natural": {"hz": 84.0, "amplitude_m": 2.2e-7}}
    r = row(C.paper_claims({"pseudosteady": entry(analysis=analysis, trajectory={"t": t, "w1": bending(
        t, ring_rate=ring_rate)})}), "5")
    assert r["verdict"] == verdict
    assert r["numbers"]["natural_over_forced_amplitude"] == pytest.approx(2.2e-7 / 2.7e-6)


def forced_tracks(theta, ratio, *, amplitude):
    psidot = 2.0 + 30.0 * (0.35 - theta)
    return {"t": np.linspace(1.0, 15.0, theta.size), "theta_mean": theta, "ratio_psidot": ratio,
            "psidot_hz": psidot, "f_forced": ratio * psidot, "amplitude_forced": amplitude}


@pytest.mark.parametrize("late_offset, verdict", [(1.0, C.HOLDS), (1.1, C.FAILS)])
def test_nonsteady_tracks_the_pseudosteady_ratio_after_its_transient(late_offset, verdict):
    def reference_ratio(theta):
        return 0.77 + 0.15 * theta

    theta = np.linspace(0.33, 0.02, 40)
    ref = forced_tracks(theta, reference_ratio(theta), amplitude=np.full(40, 2e-6))
    th_ns = np.linspace(0.25, 0.03, 40)
    ratio = reference_ratio(th_ns) * np.where(np.arange(40) < 10, 1.3, late_offset)
    ratio[3] = np.nan  # no forced peak in a frame of the transient
    ns = forced_tracks(th_ns, ratio, amplitude=np.where(np.arange(40) < 10, 1e-4, 1.3e-6))
    runs = {"pseudosteady": entry(tracks=ref),
            "nonsteady": entry({"initial": {"kind": "axis_spin", "theta_deg": 20, "omega": -1.5, "P": [1, 1]}},
                               tracks=ns)}
    r = row(C.paper_claims(runs), "10")
    assert r["verdict"] == verdict and r["scene"] == ["nonsteady", "pseudosteady"]
    if verdict == C.HOLDS:
        assert r["numbers"]["agrees_from_s"] == pytest.approx(ns["t"][10])
        assert r["numbers"]["agreeing_fraction"] == pytest.approx(30 / 39)
        assert r["numbers"]["late_correlation_psidot"] > 0.99


def test_material_pair_from_the_comparison_either_way_round_or_from_the_tracks():
    runs = {"pseudosteady": entry(), "soft": entry({"disk.E": 96.5e9})}
    comparison = {"a": "pseudosteady", "b": "soft", "E_ratio": 0.5, "span_s": [2.0, 6.0],
                  "forced_hz_ratio": {"median": 1.0001, "p5": 0.9998, "p95": 1.0003, "correlation": 0.99999},
                  "forced_amplitude_ratio": 1.99, "natural_hz_ratio": {"median": 0.705}, "natural_amplitude_ratio": 4.0}
    assert row(C.paper_claims(runs, comparisons=[comparison]), "9")["verdict"] == C.HOLDS
    flipped = {**comparison, "a": "soft", "b": "pseudosteady", "E_ratio": 2.0, "forced_amplitude_ratio": 1 / 1.99,
               "forced_hz_ratio": {"median": 1 / 1.0001}, "natural_hz_ratio": {"median": 1 / 0.705}}
    r = row(C.paper_claims(runs, comparisons=[flipped]), "9")
    assert r["verdict"] == C.HOLDS and r["numbers"]["forced_amplitude_ratio"] == pytest.approx(1.99)
    quieter = {**comparison, "forced_amplitude_ratio": 1.0}
    assert row(C.paper_claims(runs, comparisons=[quieter]), "9")["verdict"] == C.FAILS
    t = np.linspace(1.0, 7.0, 20)
    tracks = {"t": t, "f_forced": 2 + 0.1 * t, "amplitude_forced": np.full(20, 2.7e-6),
              "f_natural": np.full(20, 84.0), "amplitude_natural": np.full(20, 2e-7)}
    soft_tracks = {**tracks, "f_forced": 1.3 * tracks["f_forced"], "amplitude_forced": 2 * tracks["amplitude_forced"]}
    runs = {"pseudosteady": entry(tracks=tracks), "soft": entry({"disk.E": 96.5e9}, tracks=soft_tracks)}
    r = row(C.paper_claims(runs), "9")
    assert r["verdict"] == C.FAILS and r["numbers"]["forced_hz_ratio_median"] == pytest.approx(1.3)
    assert "tracks" in r["why"]
    assert row(C.paper_claims({"pseudosteady": entry()}), "9")["verdict"] is None


def test_structural_facts_lever_arm_and_nutation():
    runs = {"pseudosteady": entry(analysis={"natural": {"stick_fraction": 0.07}}),
            "conservative": entry({"dissipation": {"d": [0, 0, 0], "beta": 0}},
                                  analysis={"forced": {"ratio_psidot_median": 0.8399}})}
    facts = C.paper_claims(runs)["structural_facts"]
    m = 7860 * 0.01 * math.pi * 0.25
    assert facts["numbers"]["d1_lever_arm_m"] == pytest.approx(30 / (m * 9.81))
    assert 90 < facts["numbers"]["lever_arm_over_steel_rolling"] < 110
    th = math.radians(20)
    assert facts["numbers"]["nutation_over_psidot_at_start"] == pytest.approx(
        math.sqrt((3 + math.sin(th) ** 2) / 5) / math.cos(th))
    assert facts["numbers"]["stick_fraction"] == 0.07
    text = " ".join(facts["notes"])
    assert "cyclic" in text and "axisymmetric" in text and "5.0 cm" in text and "7.0 %" in text


def test_the_page_draws_the_claims_first_and_the_json_is_strict(tmp_path):
    result = C.paper_claims({"pseudosteady": entry(analysis={"forced": FORCED},
                                                   trajectory=rolling_path(0.5, 0.5))})
    write_json(tmp_path / "claims.json", result)  # allow_nan=False: no NaN may reach the file
    assert json.loads((tmp_path / "claims.json").read_text())["verdicts"]["4"] == C.SHAPE_ONLY
    page = index_page([], [], claims=result)
    assert page.index('id="claims"') < page.index("<h2>All scenes")
    assert 'class="verdict v-shape"' in page and 'class="verdict v-holds"' in page
    assert 'class="verdict v-none"' in page and "Structural facts" in page
    assert 'id="claims"' not in index_page([], [])


def test_run_index_writes_claims_json(tmp_path):
    data, reports = tmp_path / "data", tmp_path / "reports"
    run_simulate(make_scene(name="short", t_end=0.6), data / "short", fs=1000.0)
    run_analyze(data / "short")
    page, _ = run_index(["short"], data_dir=data, reports_dir=reports)
    result = json.loads((reports / "claims.json").read_text())
    assert result["scenes"]["reference"] == "short"
    assert len(result["claims"]) == 13 and all(r["verdict"] in (*C.VERDICTS, None) for r in result["claims"])
    assert row(result, "8")["verdict"] == C.HOLDS  # 0.6 s: P has gone round once
    assert row(result, "4")["verdict"] is None  # too short for a window of the forced frequency
    assert row(result, "9")["verdict"] is None and "only in the material" in row(result, "9")["why"]
    text = page.read_text()
    assert text.index('id="claims"') < text.index('<section id="short"')


def _sliding_twin(stop_s, stop_reason="theta_min"):
    """The reference under Coulomb contact that stops at ``stop_s``: sliding from 6.5 s, 1.6 of its 150 J of
    dissipated work by sliding."""
    twin = entry({"contact": {"law": "coulomb", "mu": 0.3, "width": 1e-6}, "analysis": ["forced", "contact"]},
                 trajectory={"dissipated": np.linspace(0.0, 150.0, 10)})
    twin["run"].update(t_stop_s=stop_s, stop_reason=stop_reason,
                       contact={"law": "coulomb", "mu": 0.3, "first_slide_s": 6.5, "sliding_fraction": 0.55,
                                "sliding_work_J": 1.6})
    return twin


@pytest.mark.parametrize("stop_s, stop_reason, verdict", [
    (15.98, "theta_min", C.FAILS), (15.0, "theta_min", C.HOLDS), (15.98, "liftoff", C.HOLDS)])
def test_slipping_ends_the_motion_only_if_it_brings_the_stop_forward(stop_s, stop_reason, verdict):
    """Claim 7b against the reference's sliding twin (found by what it is: the same scene but for the contact
    law): slipping that moves the stop by less than ABRUPT_MIN of the run has not ended it."""
    runs = {"pseudosteady": entry(), "pseudosteady_coulomb": _sliding_twin(stop_s, stop_reason),
            "other": entry({"contact": {"law": "coulomb", "mu": 0.3}, "dissipation.beta": 50.0})}
    assert C.identify_scenes(runs)["sliding"] == "pseudosteady_coulomb"
    r = row(C.paper_claims(runs), "7b")
    assert r["verdict"] == verdict, r["why"]
    assert r["numbers"]["stop_brought_forward"] == pytest.approx((16.0 - stop_s) / 16.0)
    assert r["numbers"]["sliding_work_share"] == pytest.approx(1.6 / 150.0)
    assert r["scene"] == ["pseudosteady", "pseudosteady_coulomb"]


def test_slipping_is_untestable_without_a_sliding_twin():
    assert row(C.paper_claims({"pseudosteady": entry()}), "7b")["verdict"] == C.UNTESTABLE


def _plate_twin(sweep_ratio, p5, p95):
    """The reference with model plate whose (2,0) members carry a sweep line at ``sweep_ratio`` x |psi'|."""
    sweep = {"ratio_psidot_median": sweep_ratio, "ratio_psidot_p5": p5, "ratio_psidot_p95": p95,
             "ratio_phidot_median": 2.005, "amplitude_median": 4.9e-4, "Fz_amplitude_median": 0.6, "forced_hz_median": 7.07,
             "ratio_vs_theta": [{"theta_deg": 18.0, "ratio_psidot": 1.998, "ratio_psidot_err": 0.011,
                                 "ratio_phidot": 1.910, "ratio_phidot_err": 0.021, "frames": 10}]}
    wobble = {"Fz_amplitude_median": 12.7, "forced_hz_median": 2.67, "amplitude_median": 1.5e-6}
    modes = [{"name": "w1", "mode": [0, 1], "member": "cos", "lines": {"wobble": wobble}},
             {"name": "q20c", "mode": [2, 0], "member": "cos", "lines": {"wobble": {}, "sweep": sweep}}]
    return entry({"model": "plate", "plate": {"modes": [[0, 1], [2, 0]], "shape": "free"}},
                 analysis={"forced": FORCED, "modes": modes})


@pytest.mark.parametrize("ratio, p5, p95, verdict", [(1.9989, 1.986, 2.015, C.HOLDS), (1.93, 1.90, 1.96, C.FAILS)])
def test_a_line_locked_to_psidot_with_rim_modes_needs_n_psidot_inside_its_range(ratio, p5, p95, verdict):
    """Claim 4b against the reference's plate twin (the same scene but for the model): a sweep line at
    n |psi'| within LOCK_TOLERANCE, n inside its 5-95 % range; its share of Fz against the wobble line's."""
    runs = {"pseudosteady": entry(), "pseudosteady_plate": _plate_twin(ratio, p5, p95)}
    assert C.identify_scenes(runs)["plate"] == "pseudosteady_plate"
    r = row(C.paper_claims(runs), "4b")
    assert r["verdict"] == verdict, r["why"]
    if verdict == C.HOLDS:
        assert r["numbers"]["Fz_sweep_over_wobble"] == pytest.approx(0.6 / 12.7)
        assert "psi', not phi'" in r["why"] and "below hearing" in r["why"]
        # the modal render's weights sqrt(c_k / m): 11.52 kg for (2,0), 27.75 kg for (0,1) on this disk
        assert r["numbers"]["modal_sound_sweep_over_wobble"] == pytest.approx(
            7.07 * 4.9e-4 * np.sqrt(11.516) / (2.67 * 1.5e-6 * np.sqrt(27.754)), rel=1e-3)


def test_rim_lines_are_untestable_without_a_plate_twin():
    assert row(C.paper_claims({"pseudosteady": entry()}), "4b")["verdict"] == C.UNTESTABLE
