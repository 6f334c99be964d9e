"""Frequency tracks of synthetic rolling-disk signals (pipeline.analysis.spectral).

The signals are sampled at 2000 Hz for 15 s: a forced chirp rising 2 -> 20 Hz like
f(t) = 2 (1 - t/16.5)^-n (n = ln 10 / ln 11, so f(15) = 20 Hz exactly, phase integrated
in closed form) on a drifting offset, a weak fixed tone at 80.3 Hz and white noise.
"""
import math

import numpy as np
import pytest

from pipeline.analysis.spectral import Track, instantaneous_ratio, track_adaptive, track_frequency

FS = 2000.0
T_END = 15.0
T = np.arange(int(T_END * FS)) / FS
T0 = 16.5
N_EXP = math.log(10.0) / math.log(11.0)
TONE_HZ = 80.3


def forced_hz(t):
    return 2.0 * (1.0 - np.asarray(t) / T0) ** -N_EXP


def forced_phase(t):
    # integral of 2 pi f: 2 pi * 2 T0 / (1 - n) * (1 - (1 - t/T0)^(1 - n))
    return 2.0 * np.pi * 2.0 * T0 / (1.0 - N_EXP) * (1.0 - (1.0 - t / T0) ** (1.0 - N_EXP))


def disk_signal(noise=1e-8, seed=0):
    rng = np.random.default_rng(seed)
    return (1e-4 * (0.5 + 0.2 * T / 15.0) + 1e-5 * np.sin(forced_phase(T))
            + 2e-7 * np.sin(2.0 * np.pi * TONE_HZ * T) + noise * rng.standard_normal(T.size))


def linear_chirp_hz(t):
    return 5.0 + 35.0 / 15.0 * np.asarray(t)             # 5 -> 40 Hz over 15 s


def linear_chirp(seed=1):
    rng = np.random.default_rng(seed)
    return 1e-5 * np.sin(2.0 * np.pi * (5.0 * T + 35.0 / 30.0 * T ** 2)) + 1e-8 * rng.standard_normal(T.size)


def pure_tone(seed=2):
    rng = np.random.default_rng(seed)
    return 2e-7 * np.sin(2.0 * np.pi * TONE_HZ * T + 0.3) + 1e-8 * rng.standard_normal(T.size)


def errors(track, truth):
    ok = np.isfinite(track.hz)
    return track.hz[ok] - truth(track.t[ok]), track.hz_err[ok]


def bias_and_scatter(track, truth):
    e, _ = errors(track, truth)
    bias = float(np.median(e))
    return bias, float(1.4826 * np.median(np.abs(e - bias)))


@pytest.fixture(scope="module")
def disk():
    return disk_signal()


@pytest.fixture(scope="module")
def forced(disk):
    return track_adaptive(disk, FS, f_guess=lambda t: 1.1 * forced_hz(t))


# --------------------------------------------------------------------------- the two tracks


def test_forced_track_follows_the_chirp_from_a_10_percent_off_guess(forced):
    assert isinstance(forced, Track) and forced.method == "adaptive-gauss-logparabola"
    assert np.isfinite(forced.hz).all() and len(forced) > 100
    rel = np.abs(forced.hz / forced_hz(forced.t) - 1.0)
    assert np.median(rel) < 5e-3
    assert np.max(rel) < 1.5e-3                                # measured 4.7e-4 median, 5.4e-4 max
    # the window adapts: 8 cycles of the (10 % high) guess, long early and short late
    assert forced.window_s == pytest.approx(8.0 / (1.1 * forced_hz(forced.t)), abs=2.01 / FS)
    assert forced.window_s[0] > 5.0 * forced.window_s[-1]
    assert forced.t[0] >= forced.window_s[0] / 2 and forced.t[-1] <= T_END - forced.window_s[-1] / 2
    # amplitude in signal units, drifting offset not leaking in
    assert np.median(forced.amplitude) == pytest.approx(1e-5, rel=2e-3)
    assert np.all(np.abs(forced.amplitude / 1e-5 - 1) < 0.02)


def test_guess_as_arrays_equals_guess_as_callable(disk, forced):
    tg = np.linspace(0.0, T_END, 301)
    from_arrays = track_adaptive(disk, FS, f_guess=(tg, 1.1 * forced_hz(tg)), hop_s=forced.hop_s)
    np.testing.assert_allclose(from_arrays.t, forced.t)
    np.testing.assert_allclose(from_arrays.hz, forced.hz, rtol=2e-4)


def test_scalar_only_guess_is_called_element_wise(disk):
    track = track_adaptive(disk[: int(4 * FS)], FS, f_guess=lambda t: 2.2 * math.pow(1.0 - t / T0, -N_EXP))
    assert np.median(np.abs(track.hz / forced_hz(track.t) - 1)) < 5e-3


def test_bending_tone_is_recovered_under_the_chirp_and_offset(disk):
    track = track_frequency(disk, FS, fmin=50, fmax=150)
    assert track.method == "stft-gauss-logparabola"
    assert track.window_s == pytest.approx(10.0 / 50.0, abs=1.5 / FS)       # 10 cycles of fmin
    assert track.hop_s == pytest.approx(track.window_s / 8, abs=1.5 / FS)
    assert np.isfinite(track.hz).mean() > 0.99
    assert abs(np.nanmedian(track.hz) - TONE_HZ) < 0.1            # measured -0.0009 Hz
    assert abs(np.nanmedian(track.hz) - TONE_HZ) < 0.01
    assert np.nanmedian(track.amplitude) == pytest.approx(2e-7, rel=0.01)


# --------------------------------------------------------------------------- bias and resolution

# (signal, truth, tracker) -> (bound on |bias|, bound on scatter), Hz. Measured values are in the
# module docstring of pipeline.analysis.spectral; the bounds are about 3x the measurement (bias of the
# noisy tone: 3 standard errors of a median over ~75 independent frames).
CASES = {
    "tone/track_frequency": (pure_tone, lambda t: TONE_HZ + 0 * t,
                             lambda x: track_frequency(x, FS, fmin=50, fmax=150), 0.01, 0.1),
    "tone/track_adaptive": (pure_tone, lambda t: TONE_HZ + 0 * t,
                            lambda x: track_adaptive(x, FS, f_guess=lambda t: 80.0 + 0 * t), 0.03, 0.3),
    "chirp/track_frequency": (linear_chirp, linear_chirp_hz,
                              lambda x: track_frequency(x, FS, fmin=4, fmax=60), 2e-5, 1e-4),
    "chirp/track_adaptive": (linear_chirp, linear_chirp_hz,
                             lambda x: track_adaptive(x, FS, f_guess=linear_chirp_hz), 1e-4, 1e-3),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bias_and_resolution(case):
    make, truth, tracker, max_bias, max_scatter = CASES[case]
    track = tracker(make())
    assert np.isfinite(track.hz).mean() > 0.99
    bias, scatter = bias_and_scatter(track, truth)
    assert abs(bias) < max_bias, f"{case}: bias {bias:.3g} Hz"
    assert 0 < scatter < max_scatter, f"{case}: scatter {scatter:.3g} Hz"


def test_default_window_shortens_for_a_fast_chirp():
    t = T[: int(5 * FS)]
    rate = 20.0                                                 # Hz/s: 10 -> 110 Hz in 5 s
    x = np.sin(2 * np.pi * (10.0 * t + rate / 2 * t ** 2)) + 1e-4 * np.random.default_rng(3).standard_normal(t.size)
    track = track_frequency(x, FS, fmin=8, fmax=150)
    matched = 10.0 / math.sqrt(2.0 * math.pi * rate)           # chirp smear = resolution
    assert track.window_s == pytest.approx(matched, rel=0.15)
    assert track.window_s < 0.8 * 10.0 / 8.0                    # shorter than 10 cycles of fmin
    e, _ = errors(track, lambda tt: 10.0 + rate * tt)
    assert np.median(np.abs(e)) < 1e-3
    # the matched window halves the peak's curvature; the amplitude is corrected for it (x 2^(1/4))
    assert np.nanmedian(track.amplitude) == pytest.approx(1.0, rel=0.01)


def test_forced_chirp_with_fixed_band_default_window():
    """track_frequency on the forced chirp: the default window sits between 4 and 7.5 s."""
    track = track_frequency(disk_signal(), FS, fmin=1, fmax=30)
    assert 4.0 <= track.window_s < 7.5
    rel = np.abs(track.hz / forced_hz(track.t) - 1)
    assert np.nanmedian(rel) < 5e-3


def test_short_windows_keep_the_offset_out():
    """4 cycles per window: the trend is refitted jointly with the peak, so the drifting
    offset's removal does not also remove part of the chirp (which would pull the peak by
    ~2.5 %)."""
    track = track_adaptive(disk_signal(), FS, f_guess=lambda t: 1.1 * forced_hz(t), cycles=4)
    e, err = errors(track, forced_hz)
    assert np.median(np.abs(e) / forced_hz(track.t)) < 3e-4        # measured 1.1e-4
    assert np.mean(np.abs(e) < 3 * err) > 0.9
    fixed = track_frequency(disk_signal(), FS, fmin=1, fmax=30, window_s=1.0)   # 2 cycles at 2 Hz
    assert np.nanmedian(np.abs(fixed.hz / forced_hz(fixed.t) - 1)) < 5e-3


@pytest.mark.parametrize("fs", [200.0, 20000.0])
def test_other_sample_rates(fs):
    t = np.arange(int(8.0 * fs)) / fs
    noise = 1e-8 * np.random.default_rng(7).standard_normal(t.size)
    x = 1e-4 * (0.5 + 0.2 * t / 15) + 1e-5 * np.sin(forced_phase(t)) + noise
    track = track_adaptive(x, fs, f_guess=lambda tt: 1.1 * forced_hz(tt))
    assert np.median(np.abs(track.hz / forced_hz(track.t) - 1)) < 5e-3
    assert np.all(np.abs(track.t * fs - np.round(track.t * fs)) < 1e-6)          # centres on samples


# --------------------------------------------------------------------------- uncertainty


@pytest.mark.parametrize("noise", [1e-8, 1e-6, 3e-6])
def test_hz_err_covers_the_forced_chirp(noise):
    track = track_adaptive(disk_signal(noise=noise, seed=4), FS, f_guess=lambda t: 1.1 * forced_hz(t))
    e, err = errors(track, forced_hz)
    assert np.all(np.isfinite(err)) and np.all(err > 0)
    assert np.mean(np.abs(e) < 3 * err) > 0.9
    assert np.median(np.abs(e) / err) > 0.2                     # a real uncertainty, not a huge bound


def test_hz_err_is_calibrated_for_a_tone_in_noise():
    track = track_frequency(pure_tone(seed=5), FS, fmin=50, fmax=150)
    e, err = errors(track, lambda t: TONE_HZ + 0 * t)
    assert np.mean(np.abs(e) < 3 * err) > 0.95
    assert np.mean(np.abs(e) < err) == pytest.approx(0.68, abs=0.1)   # Gaussian 1-sigma coverage
    assert np.std(e) / np.median(err) == pytest.approx(1.0, abs=0.25)


def test_hz_err_covers_the_tone_under_the_chirp_and_the_linear_chirp(disk):
    for track, truth in [(track_frequency(disk, FS, fmin=50, fmax=150), lambda t: TONE_HZ + 0 * t),
                         (track_frequency(linear_chirp(), FS, fmin=4, fmax=60), linear_chirp_hz),
                         (track_adaptive(linear_chirp(), FS, f_guess=linear_chirp_hz), linear_chirp_hz)]:
        e, err = errors(track, truth)
        assert np.all(err > 0) and np.mean(np.abs(e) < 3 * err) > 0.9


def test_noise_alone_gives_no_peaks():
    x = 1e-8 * np.random.default_rng(6).standard_normal(T.size)
    for track in (track_frequency(x, FS, fmin=50, fmax=150), track_adaptive(x, FS, f_guess=forced_hz)):
        assert np.isnan(track.hz).all() and np.isnan(track.hz_err).all() and np.isnan(track.amplitude).all()


def test_detrend_removes_a_curved_offset():
    x = 1e-3 * (1 + 3 * (T / T_END) ** 2) + 1e-5 * np.sin(2 * np.pi * 3.0 * T)
    good = track_frequency(x, FS, fmin=2, fmax=10)
    raw = track_frequency(x, FS, fmin=2, fmax=10, window_s=good.window_s, detrend=False)
    assert np.nanmax(np.abs(good.hz - 3.0)) < 1e-3
    assert np.nanmax(np.abs(raw.hz - 3.0)) > 10 * np.nanmax(np.abs(good.hz - 3.0))


def test_track_is_frozen(forced):
    with pytest.raises(AttributeError):
        forced.hz = np.zeros(3)
    with pytest.raises(ValueError):
        forced.hz[0] = 0.0


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("kwargs, x, words", [
    (dict(fmin=150, fmax=50), None, ["fmin", "fmax"]),
    (dict(fmin=50, fmax=50), None, ["fmin", "fmin < fmax"]),
    (dict(fmin=50, fmax=1500), None, ["fmax", "Nyquist", "lower fmax"]),
    (dict(fmin=0, fmax=100), None, ["fmin", "> 0"]),
    (dict(fmin=50, fmax=150), np.zeros(100), ["x", "longer signal", "4 cycles"]),
    (dict(fmin=50, fmax=150, window_s=1.0), np.zeros(1000), ["x", "shorter window_s"]),
    (dict(fmin=50, fmax=150), np.zeros(5), ["x", "at least"]),
    (dict(fmin=50, fmax=150), np.r_[np.zeros(1000), np.nan, np.zeros(1000)], ["x", "non-finite", "1000"]),
    (dict(fmin=50, fmax=150), np.r_[np.zeros(1000), np.inf], ["x", "non-finite"]),
    (dict(fmin=50, fmax=150), np.zeros((2, 1000)), ["x", "1-D"]),
    (dict(fmin=50, fmax=150, window_s=-1), None, ["window_s", "positive"]),
    (dict(fmin=50, fmax=150, hop_s=0), None, ["hop_s"]),
    (dict(fmin=50, fmax=150, detrend="quadratic"), None, ["detrend", "True"]),
])
def test_track_frequency_rejects_bad_input(kwargs, x, words):
    x = np.zeros(4000) if x is None else x
    with pytest.raises(ValueError) as info:
        track_frequency(x, FS, **kwargs)
    message = str(info.value)
    for word in words:
        assert word in message, message
    assert ";" in message                                       # problem; fix


@pytest.mark.parametrize("kwargs, fs, words", [
    (dict(f_guess=lambda t: 0 * t), FS, ["f_guess", "positive"]),
    (dict(f_guess=lambda t: np.where(t > 1, np.nan, 10.0)), FS, ["f_guess", "t = 1"]),
    (dict(f_guess=([0, 1, 1], [5, 5, 5])), FS, ["f_guess", "increasing"]),
    (dict(f_guess=([0, 1], [5, 5, 5])), FS, ["f_guess", "equal length"]),
    (dict(f_guess=5.0), FS, ["f_guess", "callable"]),
    (dict(f_guess=lambda t: 10 + 0 * t, rel_band=1.5), FS, ["rel_band", "(0, 1)"]),
    (dict(f_guess=lambda t: 10 + 0 * t, cycles=2), FS, ["cycles", ">= 4"]),
    (dict(f_guess=lambda t: 0.1 + 0 * t), FS, ["x", "fewer cycles"]),
    (dict(f_guess=lambda t: 10 + 0 * t), -1.0, ["fs", "positive"]),
    (dict(f_guess=lambda t: 10 + 0 * t), float("nan"), ["fs"]),
])
def test_track_adaptive_rejects_bad_input(kwargs, fs, words):
    with pytest.raises(ValueError) as info:
        track_adaptive(np.zeros(4000), fs, **kwargs)
    message = str(info.value)
    for word in words:
        assert word in message, message


def test_non_finite_samples_are_refused_by_both():
    x = disk_signal()
    x[12345] = np.nan
    for call in (lambda: track_frequency(x, FS, fmin=50, fmax=150), lambda: track_adaptive(x, FS, f_guess=forced_hz)):
        with pytest.raises(ValueError, match=r"x: 1 non-finite samples \(first at index 12345"):
            call()


# --------------------------------------------------------------------------- ratio


def test_instantaneous_ratio_against_own_truth(forced):
    tt = np.linspace(0, T_END, 1501)
    stats = instantaneous_ratio(forced, tt, forced_hz(tt))
    assert abs(stats["median"] - 1.0) < 1e-3
    assert stats["p5"] <= stats["median"] <= stats["p95"] and stats["p95"] - stats["p5"] < 2e-3
    assert stats["correlation"] > 0.99
    assert stats["n_frames"] == len(forced)
    half = instantaneous_ratio(forced, tt, 2.0 * forced_hz(tt))
    assert half["median"] == pytest.approx(0.5, rel=1e-3)


def test_instantaneous_ratio_uses_only_frames_inside_the_reference(forced):
    tt = np.linspace(5.0, 10.0, 101)
    stats = instantaneous_ratio(forced, tt, forced_hz(tt))
    assert stats["n_frames"] == np.sum((forced.t >= 5.0) & (forced.t <= 10.0))
    with pytest.raises(ValueError, match="reference_hz"):
        instantaneous_ratio(forced, tt, -forced_hz(tt))
    with pytest.raises(ValueError, match="increasing"):
        instantaneous_ratio(forced, tt[::-1], forced_hz(tt))
    with pytest.raises(ValueError, match="only 0 finite frames"):
        instantaneous_ratio(forced, np.array([20.0, 21.0]), np.array([1.0, 1.0]))
