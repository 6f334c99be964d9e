"""euler-disk fit: scene values back from a recording of a run whose values are known."""
import json

import numpy as np
import pytest
import soundfile as sf
import yaml

from pipeline import physics
from pipeline.analysis.frequencies import rigid_nutation_ratio, window_mean
from pipeline.audio.synthesis import harmonic_tone
from pipeline.physics import linearize
from pipeline.cli import main
from pipeline.io import read_json, read_npz, write_json, write_npz
from pipeline.schema.errors import SceneError
from pipeline.simulation import simulate
from pipeline.stages.listen import run_listen
from pipeline.studies.fit import (
    MOTION_PERIODS, aligned_offset, compare_fits, correlation_frames, fit_scene, parse_hypothesis, steady_wobble,
)

from conftest import REAL_DISKS, rattle_of, real_disk

#: The known toy: rigid, pivoting moment d2 only, from 20 deg; heard 8 times transposed, from LEAD_S.
D2, THETA_DEG, FACTOR, LEAD_S = 1e-3, 20.0, 8.0, 0.5


def toy(**changes):
    base = {"model": "rigid", "t_end": 200.0, "dissipation": {"d": [0, D2, 0], "beta": 0}}
    return real_disk("toy", **{**base, **changes})


@pytest.fixture(scope="module")
def heard(tmp_path_factory):
    """The toy's precession |phi'|/2pi, 8 times transposed, as a harmonic tone in noise, listened to."""
    out = tmp_path_factory.mktemp("fit")
    signals = simulate(toy(), fs=1000.0).signals
    sr = 16000
    t = np.arange(int((signals["t"][-1] + LEAD_S + 0.5) * sr)) / sr
    f = FACTOR * np.interp(t - LEAD_S, signals["t"], np.abs(signals["phidot"]) / (2 * np.pi), left=0.0, right=0.0)
    x = harmonic_tone(f, sr) * (f > 0) + 0.05 * np.random.default_rng(0).standard_normal(t.size)
    sf.write(str(out / "toy.wav"), 0.5 * x / np.abs(x).max(), sr)
    run_listen(out / "toy.wav", out, fmin_hz=40.0)
    return out


@pytest.fixture(scope="module")
def rattled(tmp_path_factory):
    """The toy's precession, 8 times transposed, as impacts ringing at 2 kHz through a room, a
    phone's high-pass and noise (:func:`conftest.rattle_of`), listened to."""
    out = tmp_path_factory.mktemp("rattle")
    signals = simulate(toy(), fs=1000.0).signals
    sr = 16000
    t = np.arange(int((signals["t"][-1] + LEAD_S + 0.5) * sr)) / sr
    rate = FACTOR * np.interp(t - LEAD_S, signals["t"], np.abs(signals["phidot"]) / (2 * np.pi), left=0.0, right=0.0)
    sf.write(str(out / "rattle.wav"), rattle_of(rate, sr, rng=np.random.default_rng(0)), sr)
    run_listen(out / "rattle.wav", out, fmin_hz=40.0)
    return out


def within(parameter, truth, sigmas=3.0):
    return abs(parameter["value"] - truth) <= sigmas * parameter["err"]


@pytest.mark.parametrize("free, start", [(["dissipation.d[1]"], {}),
                                         (["dissipation.d[1]", "initial.theta_deg"],
                                          {"initial": {"kind": "pseudosteady", "theta_deg": 18.0}}),
                                         (["dissipation.d[1]", "offset_s"], {})])
def test_the_known_values_come_back_within_their_uncertainty(heard, free, start):
    """From d2 50 % too large (and theta 2 deg low): the fit lands within its stated uncertainty,
    which holds the refits over spans and starts (the covariance alone was 12 sigma short)."""
    summary, tracks = fit_scene(heard, toy(dissipation={"d": [0, 1.5 * D2, 0], "beta": 0}, **start), free,
                                factor=FACTOR)
    parameters = summary["parameters"]
    assert within(parameters["dissipation.d[1]"], D2) and parameters["dissipation.d[1]"]["err"] < 0.1 * D2
    if "initial.theta_deg" in parameters:
        assert within(parameters["initial.theta_deg"], THETA_DEG) and parameters["initial.theta_deg"]["err"] < 1.0
    if "offset_s" in parameters:
        assert within(parameters["offset_s"], LEAD_S) and parameters["offset_s"]["err"] < 0.1
    assert summary["residual_rms_hz"] < 2.0 and summary["simulations"] < 600
    assert np.sqrt(np.mean(tracks["residual_hz"] ** 2)) == pytest.approx(summary["residual_rms_hz"])
    names = summary["correlation"]["names"]
    matrix = np.array(summary["correlation"]["matrix"])
    assert names == [k for k in free] and np.allclose(np.diag(matrix), 1.0)


def test_a_rattle_in_a_room_gives_the_dissipation_back(rattled):
    """The closed loop through the rattle: listen hears the impacts' rate (in the signal or its
    power's envelope), and the fit gives d2 back within its uncertainty."""
    summary, _ = fit_scene(rattled, toy(dissipation={"d": [0, 1.5 * D2, 0], "beta": 0}), ["dissipation.d[1]"],
                           factor=FACTOR)
    d2 = summary["parameters"]["dissipation.d[1]"]
    assert within(d2, D2) and d2["err"] < 0.1 * D2
    heard = json.loads((rattled / "listen.json").read_text())
    stop = simulate(toy(), fs=1000.0).t_stop + LEAD_S
    assert abs(heard["end_s"] - stop) <= 3 * heard["end_err_s"]


def test_the_heard_end_is_the_motion_s_end_within_its_uncertainty(heard):
    """The nutation's vibrato at the end loses the frames 0.6 s before the stop; the band's level
    finds it, and the uncertainty holds the methods' spread."""
    summary = json.loads((heard / "listen.json").read_text())
    stop = simulate(toy(), fs=1000.0).t_stop + LEAD_S
    assert summary["end_methods"]["heard_s"] < stop - 0.3
    assert abs(summary["end_s"] - stop) <= 3 * summary["end_err_s"] and summary["end_err_s"] < 0.5


def test_a_free_offset_starts_where_the_scene_reaches_the_first_heard_frequency():
    """A whirr heard only from 43 s of a recording whose disk was set spinning at 0 s: the offset's
    start is where the model's track first reaches the first frame's frequency."""
    tm = np.linspace(0.0, 100.0, 10001)
    fm = 5.0 * (101.0 - tm) ** -0.5 * 10.0               # a rising model track, Hz
    first = 43.5
    f_first = float(np.interp(first - 2.0, tm, fm))        # heard 2 s late on the model's clock
    assert aligned_offset(tm, fm, first, f_first) == pytest.approx(2.0, abs=0.011)
    assert aligned_offset(tm, fm, first, 1e3) == first   # never reached: the first frame's time


def test_a_disk_heard_long_after_its_start_comes_back_on_its_own_clock(heard, tmp_path):
    """The track's first 40 % of frames left out (a whirr found late in a recording), d2 20 % off:
    each grid point's offset is searched about where its own run reaches the first heard
    frequency, so the fit lands in the right one of the valleys a nutation period apart."""
    tracks, summary = read_npz(heard / "listen.npz"), read_json(heard / "listen.json")
    t = tracks["t"]
    late = t >= t[0] + 0.4 * (t[-1] - t[0])
    write_npz(tmp_path / "listen.npz", {key: value[late] if np.shape(value) == late.shape else value
                                        for key, value in tracks.items()})
    write_json(tmp_path / "listen.json", summary)
    fitted, _ = fit_scene(tmp_path, toy(dissipation={"d": [0, 1.2 * D2, 0], "beta": 0}),
                          ["dissipation.d[1]", "offset_s"], factor=FACTOR)
    parameters = fitted["parameters"]
    assert within(parameters["dissipation.d[1]"], D2) and within(parameters["offset_s"], LEAD_S)
    assert parameters["dissipation.d[1]"]["err"] < 0.01 * D2 and fitted["chi2_reduced"] < 1.0


def test_the_command_writes_the_fit_and_says_what_is_wrong(heard, tmp_path, capsys):
    scene = tmp_path / "toy.yaml"
    data = {**REAL_DISKS["toy"], "model": "rigid", "t_end": 200.0, "initial": {"kind": "pseudosteady", "theta_deg": 20},
            "dissipation": {"d": [0, 1.2 * D2, 0], "beta": 0}}
    scene.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["fit", str(heard), "--scene", str(scene), "--free", "dissipation.d[1]", "--factor", "8",
                 "-o", str(out), "-q"]) == 0
    written = json.loads((out / "fit.json").read_text())
    assert within(written["parameters"]["dissipation.d[1]"], D2)
    assert {"fit.json", "fit.npz", "fit.png", "fit.html"} <= {p.name for p in out.iterdir()}
    capsys.readouterr()
    assert main(["fit", str(heard), "--scene", str(scene), "--free", "disk.name", "-o", str(tmp_path / "bad")]) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("warning: ")]
    assert len(errors) == 1 and "--free" in errors[0] and "is not a number" in errors[0]
    assert main(["fit", str(tmp_path), "--scene", str(scene), "--free", "dissipation.d[1]"]) == 2
    assert "run 'euler-disk listen" in capsys.readouterr().err
    with pytest.raises(SceneError, match="--observable"):
        fit_scene(heard, toy(), ["dissipation.d[1]"], observable="pitch")


def test_the_dissipation_that_made_the_track_is_the_one_that_explains_it(heard, tmp_path):
    """The toy's track was made by d2 alone. Against the air layer alone it wins by far; against
    rolling resistance (a moment delta Fz, nearly d2 where Fz ~ m g, but not along the same rate)
    by the residuals' excess; adding the air to d2 buys less than the criterion charges for it
    (its fitted viscosity is consistent with none), so the simpler hypothesis is preferred."""
    start = toy(dissipation={"d": [0, 1.5 * D2, 0], "beta": 0, "air_viscosity": 1.8e-5, "rolling_resistance": 1e-6})
    off = {"d": "dissipation.d[1]=0", "air": "dissipation.air_viscosity=0", "rolling": "dissipation.rolling_resistance=0"}
    hypotheses = [f"dissipation.d[1],{off['air']},{off['rolling']}", f"dissipation.air_viscosity,{off['d']},{off['rolling']}",
                  f"dissipation.rolling_resistance,{off['d']},{off['air']}",
                  f"dissipation.d[1],dissipation.air_viscosity,{off['rolling']}"]
    summary, _ = compare_fits(heard, start, hypotheses, factor=FACTOR)
    rows = summary["hypotheses"]
    assert summary["preferred"] == 0 and summary["verdict"].startswith(f"the track prefers {hypotheses[0]} over")
    assert within(summary["parameters"]["dissipation.d[1]"], D2)
    assert rows[1]["delta_bic"] > 1000 and rows[2]["delta_bic"] > 10     # "very strong"
    assert 0 < rows[3]["delta_bic"] < 6                                   # the criterion's charge for a needless value
    assert within(rows[3]["parameters"]["dissipation.air_viscosity"], 0.0, sigmas=1.0)
    assert summary["noise"]["correlation_frames"] > 1  # the frames overlap
    # the command line: --free repeated, one hypothesis each, and a pin that is not a number
    scene = tmp_path / "start.yaml"
    scene.write_text(yaml.safe_dump({**REAL_DISKS["toy"], "model": "rigid", "t_end": 200.0,
                                     "initial": {"kind": "pseudosteady", "theta_deg": 20},
                                     "dissipation": {"d": [0, 1.5 * D2, 0], "beta": 0, "air_viscosity": 1.8e-5}}))
    assert main(["fit", str(heard), "--scene", str(scene), "--free", hypotheses[0], "--free", hypotheses[1],
                 "--factor", "8", "-o", str(tmp_path / "out"), "-q"]) == 0
    written = json.loads((tmp_path / "out" / "fit.json").read_text())
    assert [row["spec"] for row in written["hypotheses"]] == hypotheses[:2] and written["preferred"] == 0
    assert "Which hypothesis explains the track" in (tmp_path / "out" / "fit.html").read_text()
    with pytest.raises(SceneError, match="not a number"):
        parse_hypothesis("dissipation.d[1],dissipation.air_viscosity=none")
    with pytest.raises(SceneError, match="frees no value"):
        parse_hypothesis("dissipation.d[1]=0")


def test_the_wobble_observable_is_the_linearized_steady_wobble_along_the_run():
    """steady_wobble interpolates the steady motion's wobble between its points to 1e-3, and differs
    from the centre-at-rest ratio where the centre drifts (the toy under rolling resistance)."""
    scene = toy(dissipation={"d": [0, 0, 0], "beta": 0, "rolling_resistance": 2e-5}, t_end=60.0,
                initial={"kind": "pseudosteady", "theta_deg": 30.0})
    s = simulate(scene, fs=200.0).signals
    wobble = steady_wobble(s, scene)
    k = np.linspace(0, s["t"].size - 1, 60).astype(int)
    precession = np.abs(s["phidot"]) / (2 * np.pi)
    half = 0.5 * MOTION_PERIODS / precession[k]
    p = physics.deformable_parameters(scene)
    dense, _ = linearize.wobble_frequency_track(window_mean(s["t"], s["theta"], s["t"][k], half),
                                                window_mean(s["t"], s["phidot"], s["t"][k], half), p)
    reference = dense / np.abs(window_mean(s["t"], s["phidot"], s["t"][k], half)) * 2 * np.pi * precession[k]
    assert np.max(np.abs(wobble[k] / reference - 1.0)) < 1e-3
    at_rest = rigid_nutation_ratio(s["theta"][k]) * precession[k]
    assert np.max(np.abs(wobble[k] / at_rest - 1.0)) > 0.01


def test_the_covariance_counts_overlapping_frames_once():
    """White residuals are their own frames; residuals averaged over 25 frames (as overlapping
    windows make them) count one in about 25."""
    rng = np.random.default_rng(1)
    white = rng.standard_normal(20000)
    assert correlation_frames(white) == pytest.approx(1.0, abs=0.3)
    smoothed = np.convolve(white, np.ones(25) / 25, mode="valid")
    assert correlation_frames(smoothed) == pytest.approx(25.0, rel=0.2)
