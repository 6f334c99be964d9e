"""euler-disk listen: the rising pitch of a recording, measured on sounds whose answers are known."""
import json

import numpy as np
import pytest
import soundfile as sf
from scipy import signal

from pipeline.audio.synthesis import harmonic_tone
from pipeline.cli import main
from pipeline.stages.listen import listen, run_listen

from conftest import rattle_of

#: The known whirr: f = A (t0 - t)^-n from LEAD_S to STOP_S (file time), ending at F_STOP_HZ.
N, T0_S, LEAD_S, STOP_S, F_STOP_HZ = 0.5, 9.0, 0.6, 8.6, 600.0


def whirr(*, sr=16000, duration_s=9.5, snr_db=20.0, room=True, rt60_s=0.3, clatter=True, weak_fundamental=True,
          seed=0):
    """An independent recording of a rising whirr: a harmonic tone whose fundamental is weaker
    than its second harmonic, a hand noise at the start, a room's reverberation (a direct sound
    and an exponentially decaying noise response of ``rt60_s``), white noise at ``snr_db`` and a
    clatter of clicks after the tone stops."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration_s * sr)) / sr
    a = F_STOP_HZ * (T0_S - STOP_S) ** N
    on = (t >= LEAD_S) & (t < STOP_S)
    f = a * (T0_S - np.minimum(t, STOP_S)) ** -N
    phase = 2 * np.pi * np.cumsum(f) / sr
    gains = (0.3, 1.0, 0.5, 0.25) if weak_fundamental else (1.0, 0.5, 0.33, 0.25)
    x = sum(g * np.sin(k * phase) for k, g in enumerate(gains, start=1)) * on
    if room:
        tail = np.arange(int(rt60_s * sr)) / sr
        response = rng.standard_normal(tail.size) * np.exp(-6.9 * tail / rt60_s)
        response[0] = 20.0
        x = signal.fftconvolve(x, response / np.abs(response).sum() * 4)[:t.size]
    hand = (t < 0.4) * rng.standard_normal(t.size) * np.exp(-t / 0.1)
    x = x + hand * np.std(x[on])
    if clatter:
        clicks = STOP_S + np.cumsum(rng.uniform(0.005, 0.05, 30))
        for c in clicks[clicks < duration_s - 0.01]:
            i = int(c * sr)
            x[i:i + 40] += np.std(x[on]) * 3 * np.exp(-np.arange(40) / 8.0) * rng.choice((-1, 1))
    noise = rng.standard_normal(t.size)
    x = x + noise * np.std(x[on]) * 10 ** (-snr_db / 20)
    return x / np.abs(x).max() * 0.5, sr


#: The known rattle: impacts at f = A (t0 - t)^-n (Moffatt's air layer, n = 1/3) from 27 to 120 Hz.
RATTLE_N, RATTLE_T0_S, RATTLE_STOP_S, RATTLE_STOP_HZ = 1.0 / 3.0, 9.0, 8.9, 120.0


def rattle(*, kind="clicks", jitter=0.0, sr=16000, duration_s=9.5, seed=0):
    """The known rattle from LEAD_S (:func:`conftest.rattle_of`, at 20 dB)."""
    t = np.arange(int(duration_s * sr)) / sr
    a = RATTLE_STOP_HZ * (RATTLE_T0_S - RATTLE_STOP_S) ** RATTLE_N
    on = (t >= LEAD_S) & (t < RATTLE_STOP_S)
    rate = np.where(on, a * (RATTLE_T0_S - np.minimum(t, RATTLE_STOP_S)) ** -RATTLE_N, 0.0)
    return rattle_of(rate, sr, kind=kind, jitter=jitter, rng=np.random.default_rng(seed)), sr


def write(path, x, sr, **options):
    sf.write(str(path), x, sr, **options)
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The known whirr at 16 kHz, mono 16-bit WAV, listened to."""
    path = write(tmp_path_factory.mktemp("whirr") / "whirr.wav", *whirr(), subtype="PCM_16")
    return listen(path, fmin_hz=50.0)[0]


def within(value, err, truth, sigmas=3.0):
    return abs(value - truth) <= sigmas * err


def test_the_known_exponent_end_and_finite_time_come_back(reference):
    """Through harmonics stronger than the fundamental, reverberation, noise and the clatter. The
    room's tail (decay RT60 / 13.8 = 22 ms) is read after the stop, and t0 corrected for its delay
    of the track (it came 2.5 sigma late without)."""
    fit = reference["fit"]
    assert reference["settings"]["heard_in"] == "signal"  # its envelope beats at the pitch: no harmonic of it
    assert within(fit["n"], fit["n_err"], N) and fit["n_err"] < 0.02
    assert 0.6 < fit["room"]["tail_s"] / (0.3 / 13.8) < 1.5
    assert within(fit["t0"], fit["t0_err"], T0_S, sigmas=2.0) and fit["t0_err"] < 0.05
    assert abs(reference["end_s"] - STOP_S) <= max(3 * reference["end_err_s"], 0.03)
    assert reference["track"]["f_end_hz"] == pytest.approx(F_STOP_HZ, rel=0.02)
    local = fit["local_exponent"]
    assert len(local["n"]) >= 3
    for n, err in zip(local["n"], local["n_err"]):
        assert within(n, err, N, sigmas=4.0) or abs(n - N) < 0.02


@pytest.mark.parametrize("change", ["resampled", "stereo", "trimmed", "noisy", "very noisy", "drowned", "float"])
def test_the_same_recording_changed_gives_the_same_answers(change, tmp_path, reference):
    """At 0 dB SNR the default windows hear the whirr; at -8 dB only the longer ones do; at -20 dB
    no frame does, but the chirp search over the whole file (analysis.chirp) does."""
    snr_db = {"noisy": 0.0, "very noisy": -8.0, "drowned": -20.0}.get(change, 20.0)
    x, sr = whirr(snr_db=snr_db, seed=1 if snr_db < 20.0 else 0)
    shift = 0.0
    if change == "resampled":
        x, sr = signal.resample_poly(x, 441, 160), 44100
    elif change == "stereo":
        x = np.c_[x, 0.7 * x + 0.01 * np.random.default_rng(2).standard_normal(x.size)]
    elif change == "trimmed":
        shift = 0.5
        x = x[int(shift * sr):]
    path = write(tmp_path / f"{change}.{'flac' if change == 'stereo' else 'wav'}", x, sr,
                 subtype="FLOAT" if change == "float" else "PCM_24")
    summary = listen(path, fmin_hz=50.0)[0]
    fit, ref = summary["fit"], reference["fit"]
    assert summary["settings"]["cycles"] == (32.0 if change in ("very noisy", "drowned") else 8.0)
    assert (summary["settings"]["voicing"] == "along the chirp search's path") == (change == "drowned")
    assert abs(fit["n"] - ref["n"]) <= 3 * np.hypot(fit["n_err"], ref["n_err"])
    assert abs(fit["t0"] + shift - ref["t0"]) <= 3 * np.hypot(fit["t0_err"], ref["t0_err"])
    assert abs(summary["end_s"] + shift - STOP_S) <= 3 * summary["end_err_s"]


def test_a_reverberant_room_does_not_carry_the_end_on(tmp_path):
    """RT60 0.6 s, the reverberant power 1.7 x the direct sound's: the band's power halves where
    the direct sound stops (its level half-way in dB to the floor came 0.2 s late, 7 sigma), and
    the room's tail, which the path follows on, widens the end's uncertainty instead."""
    x, sr = whirr(rt60_s=0.6)
    summary = listen(write(tmp_path / "room.wav", x, sr, subtype="PCM_24"), fmin_hz=50.0)[0]
    methods = summary["end_methods"]
    assert abs(methods["level_s"] - STOP_S) < 0.04
    assert methods["followed_s"] > STOP_S + 0.1
    assert abs(summary["end_s"] - STOP_S) <= summary["end_err_s"] < 0.15
    fit = summary["fit"]
    assert 0.6 < fit["room"]["tail_s"] / (0.6 / 13.8) < 1.8  # read late, where the tail bends into the floor
    assert within(fit["n"], fit["n_err"], N) and within(fit["t0"], fit["t0_err"], T0_S, sigmas=1.0)


@pytest.mark.parametrize("direct, seed", [(20.0, 0), (5.0, 1)])
def test_a_room_s_fade_is_no_stop(direct, seed, tmp_path):
    """A pure tone rising slowly (337 -> 892 Hz over 10.5 s, n = 1/3) in a room of RT60 0.8 s: the
    room's response fades it for a while, the frames lose it and the band's power halves, 3-5.6 s
    before it stops (the end was 5.6 s early at 0.04 s, 127 sigma, on the first). The coarse path
    still follows the whirr's law there, which contradicts that stop."""
    rng = np.random.default_rng(seed)
    sr, n, t0, stop = 16000, 1.0 / 3.0, 11.3, 10.7
    t = np.arange(int(11.8 * sr)) / sr
    on = (t >= 0.25) & (t < stop)
    x = np.sin(2 * np.pi * np.cumsum(892.0 * ((t0 - np.minimum(t, stop)) / (t0 - stop)) ** -n) / sr) * on
    tail = np.arange(int(0.8 * sr)) / sr
    response = rng.standard_normal(tail.size) * np.exp(-6.9 * tail / 0.8)
    response[0] = direct
    x = signal.fftconvolve(x, response)[:t.size]
    x = x + rng.standard_normal(t.size) * np.std(x[on]) * 0.1
    summary = listen(write(tmp_path / "fade.wav", x / np.abs(x).max() * 0.5, sr, subtype="PCM_16"),
                     fmin_hz=150.0, fmax_hz=1800.0)[0]
    methods = summary["end_methods"]
    assert "level_s" in methods["contradicted"] and methods["level_s"] < stop - 2.0
    assert abs(summary["end_s"] - stop) <= 3 * summary["end_err_s"]
    assert within(summary["fit"]["n"], summary["fit"]["n_err"], n)


@pytest.mark.parametrize("snr_db", [0.0, -3.0])
def test_in_noise_the_end_is_followed_past_the_last_frame_to_the_stop(snr_db, tmp_path):
    """The fast end falls below the frames' SNR before the tone stops (0.2 s early at 0 dB, 1 s at
    -3 dB): followed along the fit, the end comes back within its uncertainty."""
    x, sr = whirr(snr_db=snr_db, seed=1)
    summary = listen(write(tmp_path / "noisy.wav", x, sr, subtype="PCM_24"), fmin_hz=50.0)[0]
    methods = summary["end_methods"]
    assert methods["heard_s"] < STOP_S - 0.15                   # the frames alone stop short
    assert methods["followed_s"] > methods["heard_s"] + 0.15
    assert abs(summary["end_s"] - STOP_S) <= 3 * summary["end_err_s"] and summary["end_err_s"] < 0.1


@pytest.mark.parametrize("kind, jitter", [("clicks", 0.0), ("clicks", 0.02), ("modulated", 0.0)])
def test_a_rattle_is_heard_at_its_rate_in_its_power_s_envelope(kind, jitter, tmp_path):
    """The signal holds the impacts' comb from 150 Hz to 4 kHz and no line at their rate: its frames
    locked on harmonics of it (190 -> 296 Hz for 27 -> 89, n 0.336 +- 0.025), and with a jitter of
    2 % of a period, or as modulated noise, heard nothing. The envelope's fundamental is the rate."""
    x, sr = rattle(kind=kind, jitter=jitter)
    summary = listen(write(tmp_path / "rattle.wav", x, sr, subtype="PCM_16"), fmin_hz=15.0, fmax_hz=400.0)[0]
    fit, track = summary["fit"], summary["track"]
    assert summary["settings"]["heard_in"] == "envelope"
    assert within(fit["n"], fit["n_err"], RATTLE_N) and fit["n_err"] < (0.05 if jitter else 0.02)
    assert within(fit["t0"], fit["t0_err"], RATTLE_T0_S)
    a = RATTLE_STOP_HZ * (RATTLE_T0_S - RATTLE_STOP_S) ** RATTLE_N
    assert track["f_start_hz"] == pytest.approx(a * (RATTLE_T0_S - track["start_s"]) ** -RATTLE_N, rel=0.1)
    assert abs(summary["end_s"] - RATTLE_STOP_S) <= 3 * summary["end_err_s"]


def test_the_project_s_own_tone_is_heard_at_its_pitch(tmp_path):
    """The renderer's phase-continuous tone (fundamental and 3 harmonics, 1/k) of a known rise."""
    sr = 22050
    t = np.arange(int(8.0 * sr)) / sr
    f = 600.0 / (8.5 - t)  # n = 1 (the paper's constant moments), 71 Hz to 1.2 kHz
    path = write(tmp_path / "tone.wav", 0.5 * harmonic_tone(f, sr), sr)
    summary = run_listen(path, tmp_path / "out", fmin_hz=50.0)
    fit = summary["fit"]
    assert summary["settings"]["heard_in"] == "signal"
    assert within(fit["n"], fit["n_err"], 1.0) and fit["n_err"] < 0.01
    assert within(fit["t0"], fit["t0_err"], 8.5)
    written = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"listen.json", "listen.npz", "tracks.csv", "listen.html", "spectrogram.png", "rise.png"} <= written
    track = np.genfromtxt(tmp_path / "out" / "tracks.csv", delimiter=",", names=True)
    assert np.nanmedian(np.abs(track["f"] - 600.0 / (8.5 - track["t"])) / track["f_err"]) < 2.0
    assert json.loads((tmp_path / "out" / "listen.json").read_text())["fit"]["n"] == fit["n"]
    assert "<td>heard in</td><td>the signal</td>" in (tmp_path / "out" / "listen.html").read_text()


def _bad(tmp_path, capsys, path, *extra):
    out = tmp_path / "out"
    code = main(["listen", str(path), "-o", str(out), *extra])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith("error: ")
    assert not out.exists() or not any(out.iterdir())
    return err


def test_unusable_recordings_get_one_line_naming_what_is_wrong(tmp_path, capsys):
    sr = 16000
    (tmp_path / "notes.wav").write_text("not audio")
    assert "is not a sound file" in _bad(tmp_path, capsys, tmp_path / "notes.wav")
    assert "does not exist" in _bad(tmp_path, capsys, tmp_path / "missing.wav")
    assert "holds no samples" in _bad(tmp_path, capsys, write(tmp_path / "empty.wav", np.zeros(0), sr))
    assert "shorter than" in _bad(tmp_path, capsys, write(tmp_path / "short.wav", np.ones(400) * 0.1, sr))
    assert "is silent" in _bad(tmp_path, capsys, write(tmp_path / "silent.wav", np.zeros(sr * 2), sr))
    tone = np.sin(2 * np.pi * 300 * np.arange(sr * 3) / sr)
    clipped = np.clip(3 * tone, -1, 1)
    assert "clipped on" in _bad(tmp_path, capsys, write(tmp_path / "clipped.wav", clipped, sr, subtype="PCM_16"))
    steady = _bad(tmp_path, capsys, write(tmp_path / "steady.wav", 0.5 * tone, sr))
    assert "no rising tone found" in steady and "searched 20-2000 Hz" in steady
    noise = np.random.default_rng(0).standard_normal(sr * 3) * 0.1
    assert "no rising tone found" in _bad(tmp_path, capsys, write(tmp_path / "noise.wav", noise, sr))
    assert "--fmax" in _bad(tmp_path, capsys, tmp_path / "steady.wav", "--fmin", "500", "--fmax", "600")


def test_coloured_noise_is_no_whirr(tmp_path, capsys):
    """20 s of brown noise (a room's rumble): its stray combs near 20-40 Hz once passed for a rising
    tone of 25 frames scattered over 0.6 s; a whirr now lasts 0.5 s and holds half its frames."""
    white = np.random.default_rng(3).standard_normal(16000 * 20)
    brown = np.cumsum(white)
    brown -= np.convolve(brown, np.ones(801) / 801, mode="same")
    path = write(tmp_path / "rumble.wav", 0.3 * brown / np.abs(brown).max(), 16000)
    assert "no rising tone found" in _bad(tmp_path, capsys, path)
