"""The render stage end to end: the paper's disk and its soft twin, 9 s each, simulated and analyzed."""
import json
import shutil

import numpy as np
import pytest
import soundfile as sf

from pipeline.audio.check import load_librosa, modulation_peak, onset_envelope, pitch_check
from pipeline.physics.free_plate import free_plate_modes
from pipeline.audio.wav import read_mono
from pipeline.scene import SceneError
from pipeline.stages import run_analyze, run_simulate
from pipeline.audio.renders import default_transpose
from pipeline.audio.settings import audio_settings
from pipeline.stages import render as render_stage
from pipeline.stages.common import file_digest, read_audio_record
from pipeline.stages.render import AUDIO, FILENAMES, run_render

from conftest import make_scene

ALL = {"kinds": ["physical", "pitch", "audification"]}
T_END = 9.0


def _run(tmp_path_factory, name, E):
    out = tmp_path_factory.mktemp(name)
    run_simulate(make_scene(name=name, t_end=T_END, disk={"E": E}, audio=ALL), out, fs=2000.0)
    run_analyze(out)
    calls = []
    result = run_render(out, progress=lambda done, total: calls.append((done, total)))
    return out, result, calls


@pytest.fixture(scope="module")
def steel(tmp_path_factory):
    load_librosa()
    return _run(tmp_path_factory, "steel", 193e9)


@pytest.fixture(scope="module")
def soft(tmp_path_factory):
    return _run(tmp_path_factory, "soft", 96.5e9)


def _entry(result, kind):
    return next(e for e in result["files"] if e["kind"] == kind)


def test_every_file_is_as_stated_in_audio_json(steel):
    out, result, calls = steel
    on_disk = json.loads((out / AUDIO).read_text())
    assert [e["kind"] for e in on_disk["files"]] == ["physical", "pitch", "audification"]
    with np.load(out / "trajectory.npz") as npz:
        simulated = npz["t"].size / 2000.0
    for entry in on_disk["files"]:
        info = sf.info(str(out / entry["path"]))
        assert info.samplerate == entry["sample_rate"] == 48000 and info.subtype == "PCM_24"
        assert abs(info.frames - entry["duration_s"] * entry["sample_rate"]) <= 1
        y, _ = read_mono(out / entry["path"])
        assert np.all(np.isfinite(y)) and np.max(np.abs(y)) == pytest.approx(10 ** (-1 / 20), abs=1e-4)
        assert abs(y[0]) < 1e-3 and abs(y[-1]) < 1e-3
        assert {"path", "kind", "sample_rate", "duration_s", "factor"} <= set(entry)
        expected = simulated / (entry["factor"] if entry["kind"] == "audification" else 1.0)
        assert entry["duration_s"] == pytest.approx(expected, abs=1.0 / entry["sample_rate"])
    assert _entry(on_disk, "physical")["factor"] == 1 and _entry(on_disk, "audification")["factor"] == 16
    assert calls and calls[-1][0] == calls[-1][1] and [c[0] for c in calls] == sorted(c[0] for c in calls)


def test_intended_track_is_the_forced_track_times_the_factor(steel):
    out, result, _ = steel
    pitch = _entry(result, "pitch")
    with np.load(out / "analysis.npz") as npz:
        t, f = npz["t"], npz["f_forced"]
    factor = pitch["factor"]
    assert factor == default_transpose(f)[0] == 128.0        # 2.2 Hz x 128 = 280 Hz
    assert "stays below 20 Hz" in pitch["factor_rule"]
    assert 2 ** np.log2(factor) == factor and np.nanmedian(f) * factor >= 200 > np.nanmedian(f) * factor / 2
    it, ih = np.asarray(pitch["intended_t"]), np.asarray(pitch["intended_hz"])
    assert np.all(np.diff(it) > 0) and it[-1] <= pitch["duration_s"] and it[0] == 0
    good = np.isfinite(f)
    np.testing.assert_allclose(np.interp(t[good], it, ih), factor * f[good], rtol=1e-9)
    assert ih[0] == pytest.approx(factor * f[good][0]) and ih[-1] == pytest.approx(factor * f[good][-1])
    aud = _entry(result, "audification")
    np.testing.assert_allclose(np.interp(t[good] / 16, aud["intended_t"], aud["intended_hz"]), 16 * f[good],
                               rtol=1e-9)


def test_closed_loop_the_sonified_pitch_follows_its_intended_track(steel, soft):
    for out, result, _ in (steel, soft):
        pitch = _entry(result, "pitch")
        check = pitch["check"]
        assert check["passed"] and check["median_abs_cents"] < 20 and check["fraction_within"] > 0.9
        assert check["rises"] and check["intended_rises"] and check["tracked_rises"]
        again = pitch_check(out / pitch["path"], pitch["intended_t"], pitch["intended_hz"])  # from the file alone
        assert again["median_abs_cents"] == pytest.approx(check["median_abs_cents"])
        assert pitch["check_tracker"]["median_abs_cents"] < 1
        assert _entry(result, "audification")["check"]["median_abs_cents"] < 20


def test_physical_modes_are_the_free_plate_modes_placed_at_the_measured_w1(steel):
    out, result, _ = steel
    natural = json.loads((out / "analysis.json").read_text())["natural"]["slip_hz"]  # where the rolling w1 rings
    modes = result["plate"]["modes"]
    w1 = next(m for m in modes if (m["n"], m["s"]) == (0, 1))
    assert w1["hz"] == pytest.approx(natural, rel=1e-12)
    expected = free_plate_modes(0.3, len(modes))
    for m, e in zip(modes, expected):
        assert m["hz"] / w1["hz"] == pytest.approx(e.lam2 / expected[1].lam2, rel=1e-12)
        assert m["plate_hz"] == pytest.approx(e.lam2 * 9.5463, rel=1e-4)
    assert _entry(result, "physical")["modes_hz"] == [m["hz"] for m in modes]


def test_steel_and_soft_share_the_rhythm_but_not_the_timbre(steel, soft):
    (out_a, res_a, _), (out_b, res_b, _) = steel, soft
    pa, pb = _entry(res_a, "physical"), _entry(res_b, "physical")
    ratio = pb["spectral_centroid_hz"] / pa["spectral_centroid_hz"]
    assert ratio == pytest.approx(np.sqrt(0.5), rel=0.1)          # frequencies scale as sqrt(E)
    # rhythm: dominant modulation of the spectral flux after the start-up, measured again from the files
    rates = []
    for out, entry in ((out_a, pa), (out_b, pb)):
        y, sr = read_mono(out / entry["path"])
        env, fs_env = onset_envelope(y, sr)
        rates.append(modulation_peak(env, fs_env, fmin=1.0, fmax=30.0, start_s=1.0))
    assert rates[1] == pytest.approx(rates[0], rel=0.05)
    assert pa["rhythm"]["dominant_hz"] == pytest.approx(pb["rhythm"]["dominant_hz"], rel=0.05)
    with np.load(out_a / "analysis.npz") as npz:
        assert rates[0] == pytest.approx(np.nanmedian(npz["f_forced"]), rel=0.1)   # the rhythm is the wobble
    assert pa["rhythm"]["ratio_to_forced_median"] == pytest.approx(1, abs=0.05)
    assert pb["rhythm"]["ratio_to_forced_median"] == pytest.approx(1, abs=0.05)
    # and the pitch files share the pitch track (the forced frequency does not depend on E)
    ia, ib = _entry(res_a, "pitch"), _entry(res_b, "pitch")
    common = np.linspace(2.5, 6.5, 50)
    np.testing.assert_allclose(np.interp(common, ib["intended_t"], ib["intended_hz"]),
                               np.interp(common, ia["intended_t"], ia["intended_hz"]), rtol=0.01)


def _copy_with_audio(src, dst, audio):
    shutil.copytree(src, dst)
    record = json.loads((dst / "run.json").read_text())
    record["scene"]["audio"] = audio
    (dst / "run.json").write_text(json.dumps(record))
    return dst


def test_rerender_with_fewer_kinds_and_other_format(steel, tmp_path):
    out = _copy_with_audio(steel[0], tmp_path / "run", {"kinds": ["pitch"], "format": "float",
                                                         "sample_rate": 44100, "transpose": 100})
    result = run_render(out)
    assert [e["kind"] for e in result["files"]] == ["pitch"]
    assert not (out / FILENAMES["physical"]).exists() and not (out / FILENAMES["audification"]).exists()
    info = sf.info(str(out / FILENAMES["pitch"]))
    assert info.subtype == "FLOAT" and info.samplerate == 44100
    entry = result["files"][0]
    assert entry["factor"] == 100 and entry["check"]["passed"]


@pytest.mark.parametrize("audio, key", [
    ({"kinds": ["physical", "noise"]}, "audio.kinds"),
    ({"sample_rate": 22050}, "audio.sample_rate"),
    ({"format": "mp3"}, "audio.format"),
    ({"transpose": -2}, "audio.transpose"),
    ({"speed": 0.5}, "audio.speed"),
    ({"loss_factor": 0}, "audio.loss_factor"),
    ({"modes": 1.5}, "audio.modes"),
    ({"loudnes": "constant"}, "audio.loudnes"),
])
def test_bad_audio_settings_name_the_key(audio, key):
    with pytest.raises(SceneError) as err:
        audio_settings(audio)
    assert str(err.value).startswith(key + ":") and ";" in str(err.value) and "\n" not in str(err.value)


def test_bad_settings_found_at_render_time_write_nothing(steel, tmp_path):
    for i, (audio, key) in enumerate([({"kinds": ["pitch"], "transpose": 1e5}, "audio.transpose"),
                                      ({"kinds": ["pitch"], "transpose": 2}, "audio.transpose"),
                                      ({"kinds": ["audification"], "speed": 1e4}, "audio.speed"),
                                      ({"sample_rate": "fast"}, "audio.sample_rate"),
                                      ({"kinds": ["physical"], "settle_s": 1e300}, "audio.settle_s"),
                                      ({"kinds": ["audification"], "settle_s": T_END + 1}, "audio.settle_s")]):
        out = _copy_with_audio(steel[0], tmp_path / f"run{i}", audio)
        before = _contents(out)
        with pytest.raises(SceneError, match=key.replace(".", r"\.")):
            run_render(out)
        assert _contents(out) == before           # old outputs kept, nothing new


def _contents(folder):
    return {p.relative_to(folder).as_posix(): file_digest(p) for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_render_that_fails_midway_keeps_the_last_good_one(steel, tmp_path, monkeypatch):
    out = _copy_with_audio(steel[0], tmp_path / "run", {"kinds": ["physical", "pitch"], "transpose": 32})
    before = _contents(out)

    def broken(*args, **kwargs):  # the pitch file is written, the physical one made and measured
        raise RuntimeError("the check broke")

    monkeypatch.setattr(render_stage.audio_check, "pitch_check", broken)
    with pytest.raises(RuntimeError, match="the check broke"):
        run_render(out)
    assert _contents(out) == before and read_audio_record(out)["files"][0]["kind"] == "physical"


def test_audio_json_vouches_for_its_files(steel, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(steel[0], out)
    assert all(e["sha256"] == file_digest(out / e["path"]) for e in read_audio_record(out)["files"])
    y, sr = read_mono(out / FILENAMES["pitch"])
    sf.write(str(out / FILENAMES["pitch"]), 0.5 * y, sr, subtype="PCM_24")        # edited by hand
    with pytest.raises(SceneError, match="audio: holds files audio.json does not vouch for.*render"):
        read_audio_record(out)


def test_render_needs_a_current_analysis(steel, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(steel[0], out)
    (out / "analysis.json").unlink()
    with pytest.raises(SceneError, match="analyze"):
        run_render(out)


def test_audio_settings_can_come_from_the_current_scene(steel, tmp_path):
    """As DVC reruns render alone when only ``audio`` changed: the given scene's audio wins."""
    out = tmp_path / "run"
    shutil.copytree(steel[0], out)
    scene = make_scene(name="steel", t_end=T_END, disk={"E": 193e9}, audio={"kinds": ["pitch"], "transpose": 64})
    result = run_render(out, scene=scene)
    assert [e["kind"] for e in result["files"]] == ["pitch"] and result["files"][0]["factor"] == 64
    assert result["input_digest"] != steel[1]["input_digest"]
    with pytest.raises(SceneError, match="simulate"):
        run_render(out, scene=make_scene(name="steel", t_end=T_END, disk={"E": 100e9}))


def test_a_whirr_that_rises_into_hearing_plays_at_true_pitch():
    rising = np.geomspace(5.0, 80.0, 200)            # a real disk's forced frequency, Hz
    factor, rule = default_transpose(rising)
    assert factor == 1.0 and "true pitch" in rule and "75.66 Hz" in rule  # the 5th highest frame
    stray = np.full(200, 5.0)
    stray[100] = 30.0                                  # one stray frame in hearing decides nothing
    assert default_transpose(stray)[0] == 64.0
    factor, rule = default_transpose(rising / 8.0)   # stays below 20 Hz: transposed up
    assert factor == 2 ** np.ceil(np.log2(200.0 / np.median(rising / 8.0))) and "power of two" in rule


def test_the_modal_render_is_the_members_rates_weighted_by_their_rms_shape():
    """Two members ringing at 60 and 90 Hz: the modal render's spectrum holds both lines, in the
    ratio of sqrt(c_k / m) x their rate amplitudes (audio.json states the weights)."""
    from types import SimpleNamespace

    from pipeline.audio.renders import render_modal
    from pipeline.physics.modes import plate_members

    disk = SimpleNamespace(E=193e9, rho=7860.0, nu=0.3, R=0.5, c=0.01)
    members = plate_members(disk, ((0, 1), (2, 0)), "free")
    mass = disk.rho * disk.c * np.pi * disk.R ** 2
    fs, t = 2000.0, np.arange(8000) / 2000.0
    signals = {"t": t, "w1dot": 1e-3 * np.sin(2 * np.pi * 60.0 * t), "q20cdot": 3e-3 * np.sin(2 * np.pi * 90.0 * t),
               "q20sdot": np.zeros_like(t)}
    settings = audio_settings({"kinds": ["modal"], "settle_s": 0.0})
    y, extra = render_modal(signals, fs, settings, members, mass)
    assert extra["weights"]["w1dot"] == pytest.approx(np.sqrt(members[0].mass / mass))
    assert extra["weights"]["q20cdot"] == pytest.approx(np.sqrt(members[1].mass / mass))
    assert y.size == pytest.approx(t.size * settings.sample_rate / fs, abs=1)
    spectrum = np.abs(np.fft.rfft(y * np.hanning(y.size)))
    hz = np.fft.rfftfreq(y.size, 1.0 / settings.sample_rate)
    line = {f: spectrum[np.argmin(np.abs(hz - f))] for f in (60.0, 90.0)}
    expected = (3e-3 * extra["weights"]["q20cdot"]) / (1e-3 * extra["weights"]["w1dot"])
    assert line[90.0] / line[60.0] == pytest.approx(expected, rel=0.02)


def test_the_modal_render_of_a_one_mode_scene_is_skipped_with_the_reason(steel, tmp_path):
    out = _copy_with_audio(steel[0], tmp_path / "run", {"kinds": ["pitch", "modal"]})
    result = run_render(out)
    assert [e["kind"] for e in result["files"]] == ["pitch"]
    assert "model plate only" in result["skipped"]["modal"] and not (out / FILENAMES["modal"]).exists()
