"""Audio building blocks: free-plate eigenvalues and shapes, modal synthesis, resampling, tones, WAV files."""
import numpy as np
import pytest
import soundfile as sf

from pipeline.audio.check import pitch_check, spectral_centroid, track_check
from pipeline.physics.free_plate import free_plate_modes, plate_frequency_scale, shape
from pipeline.audio.synthesis import harmonic_tone, modal_synthesis, resonator, to_audio_rate
from pipeline.audio.wav import PEAK, finish, read_mono, write_wav

# lambda^2 = omega R^2 sqrt(rho h / D) of the completely free circular plate, keyed by
# (nodal diameters n, nodal circles s).
# nu = 0.33: Leissa, Vibration of Plates (NASA SP-160, 1969), Table 2.3 (Colwell & Hardy's
# values; also Blevins, Formulas for Natural Frequency and Mode Shape, Table 11-1).
LEISSA_NU033 = {(2, 0): 5.253, (0, 1): 9.084, (3, 0): 12.23, (1, 1): 20.52, (2, 1): 35.25, (0, 2): 38.55,
                (3, 1): 52.91, (1, 2): 59.86, (0, 3): 87.80}
# nu = 0.3: the values tabulated for steel-like plates (e.g. Amabili, Pasqualini & Dalpiaz,
# J. Sound Vib. 188 (1995) 685, Table 1; Itao & Crandall's method, J. Appl. Mech. 46 (1979) 448).
PUBLISHED_NU03 = {(2, 0): 5.358, (0, 1): 9.003, (3, 0): 12.439, (1, 1): 20.475, (4, 0): 21.835, (0, 2): 38.443}


@pytest.mark.parametrize("nu, table", [(0.3, PUBLISHED_NU03), (0.33, LEISSA_NU033)])
def test_free_plate_eigenvalues_match_published_values(nu, table):
    modes = {(m.n, m.s): m for m in free_plate_modes(nu, 16)}
    for key, published in table.items():
        assert modes[key].lam2 == pytest.approx(published, rel=5e-3), key
    lam2 = [m.lam2 for m in modes.values()]
    assert lam2 == sorted(lam2) and (0, 0) not in modes and (1, 0) not in modes   # rigid modes left out


def test_mode_shapes_satisfy_the_free_edge_conditions():
    """Radial moment and Kirchhoff shear vanish at the rim, by finite differences of W."""
    nu = 0.3
    for m in free_plate_modes(nu, 10):
        h = 1e-3
        u = 1.0 + h * np.arange(-4, 1)                  # one-sided stencil ending at the rim
        W = shape(m, u, nu)
        x = m.lam                                        # work in x = lam r / R
        c1 = np.polyfit((u - 1) * x, W, 4)[::-1]         # Taylor coefficients at the rim
        W0, W1, W2, W3 = c1[0], c1[1], 2 * c1[2], 6 * c1[3]
        n2 = m.n ** 2
        moment = W2 + nu * (W1 / x - n2 * W0 / x ** 2)                  # M_r / (-D)
        d_laplacian = W3 + W2 / x - W1 / x ** 2 - n2 * (W1 / x ** 2 - 2 * W0 / x ** 3)
        shear = d_laplacian - (1 - nu) * n2 / x ** 2 * (W1 - W0 / x)     # V_r / (-D)
        scale = abs(W0) + abs(W1) + abs(W2) + abs(W3)
        assert abs(moment) < 1e-4 * scale and abs(shear) < 1e-3 * scale, (m.n, m.s, moment, shear)


def test_plate_formula_frequency_of_the_paper_disk():
    # sqrt(D / (rho h)) / (2 pi R^2) for E 193 GPa, rho 7860, nu 0.3, R 0.5 m, h 1 cm
    D = 193e9 * 0.01 ** 3 / (12 * (1 - 0.09))
    assert plate_frequency_scale(193e9, 7860, 0.3, 0.5, 0.01) == pytest.approx(
        np.sqrt(D / (7860 * 0.01)) / (2 * np.pi * 0.25), rel=1e-12)
    w1 = next(m for m in free_plate_modes(0.3, 3) if (m.n, m.s) == (0, 1))
    assert w1.lam2 * plate_frequency_scale(193e9, 7860, 0.3, 0.5, 0.01) == pytest.approx(85.95, abs=0.05)


def _peak_near(y, sr, f0, rel=0.02):
    n = 16 * y.size
    spec = np.abs(np.fft.rfft(y * np.hanning(y.size), n))
    f = np.fft.rfftfreq(n, 1 / sr)
    band = np.flatnonzero((f > f0 * (1 - rel)) & (f < f0 * (1 + rel)))
    k = band[np.argmax(spec[band])]
    l0, l1, l2 = np.log(spec[k - 1:k + 2])
    return f[k] + 0.5 * (l0 - l2) / (l0 - 2 * l1 + l2) * (f[1] - f[0])


def test_modal_synthesis_from_an_impulse_rings_at_the_mode_frequencies():
    sr = 48000
    modes = free_plate_modes(0.3, 8)
    freqs = [m.lam2 * 9.5463 for m in modes]           # the paper's disk (plate formula)
    weights = [m.rim ** 2 / m.mass_factor for m in modes]
    force = np.zeros(3 * sr)
    force[100] = 1.0
    y = modal_synthesis(force, sr, freqs, weights, 0.002)
    for f in freqs:
        assert _peak_near(y, sr, f) == pytest.approx(f, rel=5e-3)
        assert abs(_peak_near(y, sr, f) / f - 1) < 2e-4          # in fact much closer than 0.5 %


def test_modal_synthesis_from_a_simulation_rate_force_keeps_the_frequencies():
    """A noise force at 2 kHz brought to 48 kHz: the response peaks stay at the modes."""
    fs, sr = 2000.0, 48000
    rng = np.random.default_rng(1)
    force = to_audio_rate(rng.standard_normal(int(4 * fs)), fs, sr)
    freqs = [51.2, 85.9, 118.7, 195.5, 336.6]
    y = modal_synthesis(force, sr, freqs, np.ones(5), 0.002)
    for f in freqs:
        assert _peak_near(y, sr, f) == pytest.approx(f, rel=5e-3)


def test_resonator_decays_at_eta_omega_over_two():
    sr, f, eta = 48000, 200.0, 0.01
    b, a = resonator(f, eta, sr)
    x = np.zeros(sr)
    x[0] = 1.0
    from scipy.signal import hilbert, lfilter
    env = np.abs(hilbert(lfilter(b, a, x)))
    t = np.arange(sr) / sr
    sel = (t > 0.05) & (t < 0.5)
    slope = np.polyfit(t[sel], np.log(env[sel]), 1)[0]
    assert -slope == pytest.approx(eta * 2 * np.pi * f / 2, rel=1e-2)


@pytest.mark.parametrize("fs", [2000.0, 1000.0, 1234.5])
def test_resampling_to_audio_rate_keeps_timing_and_length(fs):
    sr = 48000
    n = int(3 * fs)
    t = np.arange(n) / fs
    y = to_audio_rate(np.sin(2 * np.pi * 37.0 * t), fs, sr)
    assert y.size == round(n * sr / fs)
    ta = np.arange(y.size) / sr
    inner = (ta > 0.2) & (ta < ta[-1] - 0.2)
    assert np.max(np.abs(y[inner] - np.sin(2 * np.pi * 37.0 * ta[inner]))) < 2e-3


def test_harmonic_tone_is_phase_continuous_and_on_pitch(tmp_path):
    sr = 48000
    t = np.arange(4 * sr) / sr
    f = 220 * 2 ** (t / 4)                              # one octave up in 4 s
    y = harmonic_tone(f, sr)
    assert np.max(np.abs(np.diff(y))) < 2 * np.pi * 4 * f.max() / sr * 1.2   # no phase jumps
    write_wav(tmp_path / "tone.wav", finish(y, sr), sr)
    grid = np.arange(0, 4.0, 0.01)
    res = pitch_check(tmp_path / "tone.wav", grid, 220 * 2 ** (grid / 4))
    assert res["passed"] and res["median_abs_cents"] < 10 and res["rises"]
    res = track_check(tmp_path / "tone.wav", grid, 220 * 2 ** (grid / 4))
    assert res["passed"] and res["median_abs_cents"] < 1


def test_pitch_check_notices_a_wrong_pitch_and_a_fall(tmp_path):
    sr = 48000
    t = np.arange(3 * sr) / sr
    write_wav(tmp_path / "flat.wav", finish(harmonic_tone(np.full(t.size, 300.0 * 2 ** (50 / 1200)), sr), sr), sr)
    grid = np.arange(0, 3.0, 0.01)
    res = pitch_check(tmp_path / "flat.wav", grid, np.full(grid.size, 300.0))
    assert res["median_abs_cents"] == pytest.approx(50, abs=8) and not res["passed"]
    write_wav(tmp_path / "fall.wav", finish(harmonic_tone(400 * 2 ** (-t / 3), sr), sr), sr)
    res = pitch_check(tmp_path / "fall.wav", grid, 200 * 2 ** (grid / 3))
    assert not res["rises"] and not res["passed"]


@pytest.mark.parametrize("fmt, subtype, sr", [("pcm24", "PCM_24", 48000), ("float", "FLOAT", 44100)])
def test_written_files_read_back_with_rate_length_and_peak(tmp_path, fmt, subtype, sr):
    rng = np.random.default_rng(0)
    duration = 1.2345
    n = int(round(duration * sr))
    y = finish(rng.standard_normal(n) * np.linspace(0, 3, n), sr)
    info = write_wav(tmp_path / "x.wav", y, sr, fmt)
    assert info["duration_s"] * sr == pytest.approx(n, abs=1)
    meta = sf.info(str(tmp_path / "x.wav"))
    assert meta.samplerate == sr and meta.frames == n and meta.subtype == subtype and meta.channels == 1
    back, rate = read_mono(tmp_path / "x.wav")
    assert rate == sr and np.all(np.isfinite(back))
    assert np.max(np.abs(back)) == pytest.approx(10 ** (-1 / 20), abs=1e-4)
    assert abs(back[0]) < 1e-3 and abs(back[-1]) < 1e-3                 # raised-cosine fades
    assert np.max(np.abs(back)) < 1.0


def test_finish_and_write_refuse_broken_signals(tmp_path):
    with pytest.raises(ValueError, match="NaN"):
        finish(np.array([0.0, np.nan, 1.0]), 48000)
    with pytest.raises(ValueError, match="silent"):
        finish(np.zeros(1000), 48000)
    with pytest.raises(ValueError, match="clip"):
        write_wav(tmp_path / "loud.wav", np.array([0.0, 1.5, 0.0]), 48000)
    assert not (tmp_path / "loud.wav").exists()
    assert np.abs(finish(np.sin(np.arange(10000.0)), 48000)).max() == pytest.approx(PEAK, abs=1e-12)


def test_spectral_centroid_of_a_tone_is_its_frequency(tmp_path):
    sr = 48000
    t = np.arange(2 * sr) / sr
    write_wav(tmp_path / "sine.wav", finish(np.sin(2 * np.pi * 440 * t), sr), sr)
    assert spectral_centroid(tmp_path / "sine.wav") == pytest.approx(440, rel=0.03)
