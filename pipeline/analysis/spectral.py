"""Time-frequency tracks of a sampled signal: the forced chirp and the bending tone.

Pure functions, no I/O. Three entry points:

* :func:`track_frequency` -- one fixed Gaussian window, strongest peak inside
  ``[fmin, fmax]`` (the bending mode, a fixed-ish tone near 50-150 Hz);
* :func:`track_adaptive` -- a window of a fixed number of cycles of a known guess
  ``f_guess(t)`` of the local frequency, searching ``f_guess * (1 +- rel_band)`` (the
  forced oscillation, a chirp rising roughly like ``A (t0 - t)^-n``);
* :func:`instantaneous_ratio` -- statistics of a track over a reference frequency.

Method (both trackers)
----------------------
A frame is the segment of ``n = 2 m + 1`` samples centred on sample ``c``, so its time
is exactly ``t = c / fs``. It is multiplied by a Gaussian of standard deviation
``sigma = m / 5`` samples (truncated at +-5 sigma, edge value 3.7e-6, so the
truncation sidelobes of a strong chirp stay ~1e-7 below its peak), transformed with
``scipy.fft.rfft`` zero-padded 4x, and the largest bin within the search band that is
also a local maximum of the whole spectrum is refined by a parabola through the
log-magnitude of it and its two neighbours. For a Gaussian window the log-magnitude of
a tone -- and of a *linear* chirp, whose windowed spectrum is again Gaussian -- is
exactly a parabola, so the refinement has no model bias: the truncated window misses by
at most 1.2e-7 bin. What remains is the pull of a curved chirp (``f'' sigma_t^2 / 2``),
of the negative-frequency image, and of noise; all three are in ``hz_err``.

Detrend. The local mean and slope are removed before the FFT by a fit *weighted by the
window*, so a drifting offset (static sag) leaves no trace in the lowest bins. When the
peak lies within 4.5 spectral widths of DC (windows shorter than ~0.7 periods per
sigma, i.e. fewer than ~7 cycles) the mean and slope are refitted jointly with the
peak's sinusoid (and its first and second order amplitude/phase modulation) and the
peak is picked again (up to 4 times); otherwise removing the mean would also remove
the sinusoid's own projection on it and pull the peak (2.5 % at 4 cycles).

Window length (``window_s`` is the full length ``n / fs``; ``sigma_t = window_s / 10``;
the spectral peak's 1-sigma width, the resolution, is ``1 / (2 pi sigma_t)``):

* :func:`track_frequency`, default: between 10 and 4 cycles of ``fmin`` (``sigma_t``
  from 1 to 0.4 periods of ``fmin``; at 0.4 the image at ``-f`` is still 5 peak widths
  away). It starts at 10 cycles (capped at half the signal), measures the chirp rate
  ``alpha`` (Hz/s: 90th percentile of ``|d hz / dt|`` over frames half a window apart)
  on that track, and shortens the window to ``10 / sqrt(2 pi alpha)`` -- the Gaussian
  whose chirp smear ``alpha sigma_t`` equals its resolution, the narrowest peak a
  linear chirp of that rate can have -- repeating up to three times; never below 4
  cycles of ``fmin``. A steady tone therefore gets ``10 / fmin`` (0.2 s for 50 Hz).
  Hop: ``window_s / 8``.
* :func:`track_adaptive`: ``window_s(t) = cycles / f_guess(t)`` (default 8 cycles:
  ``sigma_t`` = 0.8 local periods, resolution ``0.2 f``, inside the +-30 % band; the
  chirp smear relative to the resolution is ``2 pi alpha sigma_t^2``, 0.11 at the end
  of a 2 -> 20 Hz run). Only frames whose whole window lies inside the signal are
  returned. Hop: a quarter of the shortest window.

Uncertainty. ``hz_err`` (Hz, 1 sigma) is the quadrature sum of

* a Cramer-Rao-like term from the peak's measured curvature and the local SNR: for a
  window ``w_k`` the peak of ``|X|`` of a sinusoid in white noise moves by
  ``var(omega) = P_n sum(w^2 k^2) / (2 sum(w^2) |X_0|^2 c^2)`` (rad/sample)^2, with
  ``|X_0|`` the interpolated peak, ``c`` the measured second derivative of ``ln|X|``
  there (so a chirp's broadening is included) and ``P_n`` the local noise power per bin
  (median of ``|X|^2`` / ln 2 over bins 5-15 peak widths, or a band's width, from the
  peak). For a rectangular window this is the textbook bound ``24 s^2 / (A^2 N^3)``;
* the curvature bias of a Gaussian window, ``|f''| sigma_t^2 / 2``, with ``f''`` from a
  local quadratic fit to the track over +-1 window (a bound, not a correction: ``hz``
  is the uncorrected peak);
* a floor: the worst-case pull of the negative-frequency image,
  ``sigma_u^2 |W'(2 u)| / W(0)`` (``u`` the peak in bins, ``sigma_u`` the window's
  width), plus 1.2e-7 + 1e-9 bin and 1e-12 of the frequency.

On a tone in white noise it is calibrated (std of the errors / median ``hz_err`` =
0.92-1.04 over 8 noise draws, 68 % of frames within 1 ``hz_err``); on the high-SNR
forced chirp it is dominated by the curvature term, which matches the actual bias.

Reliability. A frame is NaN (``hz``, ``hz_err``, ``amplitude``) when the band holds no
local maximum, the refined peak falls outside the band, or the local SNR
``|X_0|^2 / P_n`` is below ``min_snr`` (default 20, 13 dB; noise alone exceeds it in a
band of ~1000 bins with probability ~2e-6 per frame). ``amplitude`` is
``2 |X_0| / sum(w)`` corrected by ``(c_window / c)^(1/4)`` for the chirp's broadening of
the peak (exact for a linear chirp).

Measured bias and resolution (``tests/test_spectral.py``; fs = 2000 Hz, 15 s, white
noise of standard deviation 1e-8; bias = median signed error, scatter = 1.4826 x
median absolute deviation of the frame errors, resolution = spectral peak width
``1 / (2 pi sigma_t)``; "noise-free" repeats the case without noise):

=====================  ==========================  =========  ==========  ===========  ==========
signal                 method                      bias, Hz   noise-free  scatter, Hz  resol., Hz
=====================  ==========================  =========  ==========  ===========  ==========
tone 80.3 Hz, A 2e-7   track_frequency [50, 150]   -6.9e-5    1.6e-7      0.034        7.9
tone 80.3 Hz, A 2e-7   track_adaptive, 8 cycles    3.3e-3     1.9e-8      0.098        15.8
chirp 5->40 Hz, A 1e-5 track_frequency [4, 60]     -4.4e-6    5.7e-8      3.4e-5       0.64 (*)
chirp 5->40 Hz, A 1e-5 track_adaptive, 8 cycles    -5.8e-7    2.3e-7      2.3e-4       0.2 f
=====================  ==========================  =========  ==========  ===========  ==========

(*) window of 2.5 s; the 2.33 Hz/s chirp broadens the peak to 0.86 Hz. Over 8 other
noise draws |bias| stays below 7.8e-4, 4.7e-3, 6.4e-6 and 2.0e-5 Hz respectively, and
the mean of the 8 is within 2.5 standard errors of zero (the largest, chirp with
track_frequency: -2.1e-6 +- 0.9e-6 Hz, 1e-7 relative): no bias shows above the noise.

On the full disk signal (offset 5e-5 -> 7e-5 drifting, forced chirp 2 -> 20 Hz of 1e-5,
tone 80.3 Hz of 2e-7, noise 1e-8): :func:`track_adaptive` from a guess 10 % high has a
median relative error of 4.7e-4 (max 5.4e-4; bias +1.8e-3 Hz, the curvature term
``f'' sigma_t^2 / 2``; 4 cycles per window bring it to 1.1e-4), the tone in
``[50, 150]`` comes out at 80.3 Hz - 0.0008 Hz (scatter 0.031 Hz per frame, amplitude
2.00e-7), and :func:`track_frequency` on ``[1, 30]`` Hz picks a 4.8 s window and
follows the chirp to 1.3e-3 (median).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import fft as sp_fft

__all__ = ["Track", "track_frequency", "track_adaptive", "instantaneous_ratio", "DEFAULT_MIN_SNR"]

#: Half a window holds this many standard deviations of the Gaussian (``sigma = m / 5``).
SIGMAS_PER_HALF_WINDOW = 5.0
#: Default window of :func:`track_frequency`: at most / at least this many cycles of ``fmin``.
CYCLES_LONG = 10.0
CYCLES_SHORT = 4.0
#: Fewest cycles :func:`track_adaptive` accepts.
CYCLES_MIN = 4.0
#: Zero padding of every frame's FFT.
PAD = 4
#: Local SNR (peak power over median-based noise power per bin) below which a frame is NaN.
DEFAULT_MIN_SNR = 20.0
#: Shortest window, samples.
MIN_WINDOW_SAMPLES = 17
#: Noise power never below this fraction of the peak power (SNR cap 1e28, float64 range).
_NOISE_FLOOR_REL = 1e-28
#: Floor of hz_err: fraction of a bin and of the frequency.
_ERR_FLOOR_BIN = 1e-9
_ERR_FLOOR_REL = 1e-12
#: Peaks closer to DC than this many window widths get the trend refitted jointly with them.
JOINT_DETREND_WIDTHS = 4.5
JOINT_DETREND_ITERATIONS = 4
#: FFT work per block, complex values.
_BLOCK_VALUES = 1 << 22


@dataclass(frozen=True)
class Track:
    """A frequency track: one row per analysis frame.

    Attributes
    ----------
    t : ndarray, shape (n_frames,)
        Window centres, s (sample ``c`` is at ``c / fs``).
    hz : ndarray, shape (n_frames,)
        Peak frequency, Hz; NaN where no reliable peak.
    hz_err : ndarray, shape (n_frames,)
        1-sigma uncertainty of ``hz``, Hz (see the module docstring); NaN where ``hz`` is.
    amplitude : ndarray, shape (n_frames,)
        Amplitude of the sinusoid at the peak, in the signal's units (``A`` of
        ``A sin(...)``); NaN where ``hz`` is.
    window_s : float or ndarray, shape (n_frames,)
        Full window length, s (Gaussian standard deviation ``window_s / 10``): a float
        for :func:`track_frequency`, one value per frame for :func:`track_adaptive`.
    hop_s : float
        Spacing of the window centres, s.
    method : str
        ``"stft-gauss-logparabola"`` or ``"adaptive-gauss-logparabola"``.
    snr : ndarray, shape (n_frames,)
        Local SNR of the peak, peak power over noise power per bin (NaN where the band
        holds no peak).
    """

    t: np.ndarray
    hz: np.ndarray
    hz_err: np.ndarray
    amplitude: np.ndarray
    window_s: float | np.ndarray
    hop_s: float
    method: str
    snr: np.ndarray

    def __post_init__(self):
        for name in ("t", "hz", "hz_err", "amplitude", "snr") + (
                ("window_s",) if isinstance(self.window_s, np.ndarray) else ()):
            getattr(self, name).setflags(write=False)

    def __len__(self) -> int:
        return int(self.t.size)


# --------------------------------------------------------------------------- validation


def _check_signal(x, fs) -> tuple[np.ndarray, float]:
    fs = _check_positive("fs", fs, "pass the sample rate in Hz")
    x = np.asarray(x)
    if np.iscomplexobj(x):
        raise ValueError("x: complex samples are not supported; pass a real signal (e.g. x.real)")
    try:
        x = x.astype(float, copy=False)
    except (TypeError, ValueError):
        raise ValueError("x: samples are not numbers; pass a 1-D array of floats") from None
    if x.ndim != 1:
        raise ValueError(f"x: shape {x.shape} is not 1-D; pass one channel as a 1-D array")
    bad = ~np.isfinite(x)
    if bad.any():
        first = int(np.argmax(bad))
        raise ValueError(f"x: {int(bad.sum())} non-finite samples (first at index {first}, t = {first / fs:.6g} s); "
                         "remove, interpolate or zero them before tracking")
    if x.size < MIN_WINDOW_SAMPLES:
        raise ValueError(f"x: {x.size} samples is too short; pass at least {MIN_WINDOW_SAMPLES} samples")
    return x, fs


def _check_positive(name: str, value, fix: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: {value!r} is not a number; {fix}") from None
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: {value!r} is not a positive finite number; {fix}")
    return value


def _check_detrend(detrend) -> str | None:
    if detrend is True or detrend == "linear":
        return "linear"
    if detrend == "constant":
        return "constant"
    if detrend is False or detrend is None:
        return None
    raise ValueError(f"detrend: {detrend!r} is not one of True, False, 'linear', 'constant'; "
                     "pass True (remove local mean and slope) or 'constant' (mean only)")


def _check_min_snr(min_snr) -> float:
    try:
        min_snr = float(min_snr)
    except (TypeError, ValueError):
        raise ValueError(f"min_snr: {min_snr!r} is not a number; pass a power ratio such as 20") from None
    if not math.isfinite(min_snr) or min_snr < 0:
        raise ValueError(f"min_snr: {min_snr!r} is not a finite power ratio >= 0; pass e.g. 20 (13 dB)")
    return min_snr


# --------------------------------------------------------------------------- core


def _window(m: int):
    k = np.arange(-m, m + 1, dtype=float)
    s = m / SIGMAS_PER_HALF_WINDOW
    w = np.exp(-0.5 * (k / s) ** 2)
    return k, w, s


@lru_cache(maxsize=None)
def _interpolation_floor(m: int = 4096) -> float:
    """Largest error, bins, of the log-parabola peak of a pure tone seen through the window.

    The truncated Gaussian is not exactly Gaussian, so the 3-point parabola through
    ``ln|W|`` misses the true offset by a little (1.2e-7 bin at +-5 sigma and 4x
    padding, the same for every window length); this is the worst case over sub-bin
    offsets, used in the floor of ``hz_err``.
    """
    nfft = sp_fft.next_fast_len(PAD * (2 * m + 1), real=True)
    k, w, _ = _window(m)
    worst = 0.0
    for offset in np.linspace(0.0, 0.5, 11):
        u = np.array([-1.0, 0.0, 1.0]) - offset
        a, b, c = np.log(np.abs(np.cos(2.0 * np.pi * np.outer(u, k) / nfft) @ w))
        worst = max(worst, abs(0.5 * (a - c) / (a - 2.0 * b + c) - offset))
    return worst


def _pick(P, lo_hz, hi_hz, df):
    """Largest local maximum of ``P`` within the band, refined: (u bins, p2, peak power) or None."""
    n_bins = P.size
    i_lo = max(1, math.ceil(lo_hz / df))
    i_hi = min(n_bins - 2, math.floor(hi_hz / df))
    if i_hi < i_lo:
        return None
    i = i_lo + int(np.argmax(P[i_lo:i_hi + 1]))
    if not (P[i] > 0 and P[i] >= P[i - 1] and P[i] >= P[i + 1]):
        return None
    a, b, c = 0.5 * np.log(P[i - 1:i + 2] + P[i] * 1e-300)     # ln|X|
    den = a - 2.0 * b + c
    if not den < 0:
        return None
    delta = 0.5 * (a - c) / den
    if not lo_hz <= (i + delta) * df <= hi_hz:
        return None
    return i + delta, 0.5 * den, math.exp(2.0 * (b - 0.25 * (a - c) * delta))


def _joint_detrend(seg, w, k, omega, detrend):
    """Window-weighted fit of mean (and slope) *together with* a sinusoid at ``omega``.

    Returns the segment minus the fitted mean (and slope) only. Fitting them alone would
    also remove the sinusoid's own projection on ``1`` and ``k``, which for windows of
    fewer than ~6 cycles pulls the peak by up to a few per cent.
    """
    q = k / k[-1]
    cos, sin = np.cos(omega * k), np.sin(omega * k)
    basis = [np.ones_like(q), q, cos, sin, q * cos, q * sin, q * q * cos, q * q * sin]
    if detrend == "constant":
        basis.pop(1)
    B = np.stack(basis, axis=1)
    Bw = B * w[:, None]
    coef = np.linalg.lstsq(Bw.T @ B, Bw.T @ seg, rcond=None)[0]
    trend = coef[0] + (coef[1] * q if detrend == "linear" else 0.0)
    return seg - trend


def _frames(x, fs, centres, m, lo, hi, detrend, min_snr):
    """Peak of every frame ``x[c - m : c + m + 1]`` within ``[lo[i], hi[i]]`` Hz.

    Returns an array of shape (4, len(centres)): hz, the Cramer-Rao-like and floor part
    of hz_err, amplitude, snr.
    """
    n = 2 * m + 1
    k, w, s = _window(m)
    nfft = sp_fft.next_fast_len(PAD * n, real=True)
    df = fs / nfft
    n_bins = nfft // 2 + 1
    sum_w, sum_w2 = w.sum(), (w * w).sum()
    sum_wk2, sum_w2k2 = (w * k * k).sum(), (w * w * k * k).sum()
    wk = w * k * (2.0 * math.pi / nfft)
    p2_window = -0.5 * (s * 2.0 * math.pi / nfft) ** 2     # ln|W| = p2 u^2, u in bins
    width_bins = nfft / (2.0 * math.pi * s)                 # 1-sigma width of ln|W|, bins
    c2 = (nfft / (2.0 * math.pi)) ** 2                      # bins^-2 -> (rad/sample)^-2
    floor = (_interpolation_floor() + _ERR_FLOOR_BIN) * df
    lo_edge = 3.0 * width_bins                              # keep away from DC / Nyquist
    hi_edge = n_bins - 1 - 3.0 * width_bins

    count = len(centres)
    out = np.full((4, count), np.nan)
    offsets = np.arange(-m, m + 1)
    block = max(1, _BLOCK_VALUES // nfft)
    for b0 in range(0, count, block):
        raw = x[centres[b0:b0 + block, None] + offsets]
        seg = raw
        if detrend is not None:
            seg = seg - (seg @ w / sum_w)[:, None]
            if detrend == "linear":
                seg = seg - (seg @ (w * k) / sum_wk2)[:, None] * k
        spec = sp_fft.rfft(seg * w, n=nfft, axis=1)
        power = spec.real ** 2 + spec.imag ** 2
        for j in range(power.shape[0]):
            i_frame = b0 + j
            P = power[j]
            peak = _pick(P, lo[i_frame], hi[i_frame], df)
            # a peak within ~JOINT_DETREND_WIDTHS widths of DC: refit the trend jointly with it
            for _ in range(JOINT_DETREND_ITERATIONS):
                if peak is None or detrend is None or peak[0] > JOINT_DETREND_WIDTHS * width_bins:
                    break
                y = _joint_detrend(raw[j], w, k, 2.0 * math.pi * peak[0] / nfft, detrend) * w
                X = sp_fft.rfft(y, n=nfft)
                P = X.real ** 2 + X.imag ** 2
                previous, peak = peak[0], _pick(P, lo[i_frame], hi[i_frame], df)
                if peak is not None and abs(peak[0] - previous) < 1e-6:
                    break
            if peak is None:
                continue
            u, p2, mag2 = peak
            # local noise power per bin: bins 5..15 peak widths away (or a band's width)
            width = max(width_bins, math.sqrt(-0.5 / p2))
            near, reach = 5.0 * width, 5.0 * width + max(10.0 * width_bins, (hi[i_frame] - lo[i_frame]) / df)
            j0, j1 = max(math.ceil(lo_edge), math.ceil(u - reach)), min(math.floor(hi_edge), math.floor(u + reach))
            idx = np.arange(j0, j1 + 1)
            idx = idx[np.abs(idx - u) >= near]
            if idx.size < 8:
                idx = np.arange(math.ceil(lo_edge), math.floor(hi_edge) + 1)
                idx = idx[np.abs(idx - u) >= near]
            if idx.size < 8:
                continue
            noise = max(float(np.median(P[idx])) / math.log(2.0), _NOISE_FLOOR_REL * mag2)
            snr = mag2 / noise
            out[3, i_frame] = snr
            if snr < min_snr:
                continue
            curv = 2.0 * p2 * c2                                   # d2 ln|X| / d omega^2
            var_omega = noise * sum_w2k2 / (sum_w2 * 2.0 * mag2 * curv * curv)
            ratio = min(1.0, max(1e-6, p2 / p2_window))            # chirp broadening of the peak
            # worst-case pull of the negative-frequency image (cos 2 phi = 1): sigma_u^2 d/du W(u + u0) / W(0)
            image = width_bins ** 2 * abs(float(np.sin(2.0 * math.pi * 2.0 * u * k / nfft) @ wk)) / sum_w
            out[0, i_frame] = u * df
            out[1, i_frame] = math.hypot(fs / (2.0 * math.pi) * math.sqrt(var_omega), floor + image * df)
            out[2, i_frame] = 2.0 * math.sqrt(mag2) / sum_w * ratio ** -0.25
    return out


def _curvature_bias(t, hz, window_s, hop_s):
    """``|f''| sigma_t^2 / 2`` per frame: the pull of a curved chirp on a Gaussian window's peak.

    ``f''`` comes from a quadratic fit to the finite frames within +-1 window (at least
    +-2.5 hops) of the frame; frames with fewer than 5 neighbours get 0.
    """
    window_s = np.broadcast_to(np.asarray(window_s, dtype=float), t.shape)
    bias = np.zeros_like(t)
    ok = np.isfinite(hz)
    tf, hf = t[ok], hz[ok]
    for i in np.flatnonzero(ok):
        sel = np.abs(tf - t[i]) <= max(window_s[i], 2.5 * hop_s)
        if sel.sum() < 5:
            continue
        dt = tf[sel] - t[i]
        second = 2.0 * np.polyfit(dt, hf[sel], 2)[0]
        sigma_t = window_s[i] / (2.0 * SIGMAS_PER_HALF_WINDOW)
        bias[i] = abs(second) * sigma_t ** 2 / 2.0
    return bias


def _finish(t, raw, window_s, hop_s, method) -> Track:
    hz, err, amp, snr = raw
    err = np.sqrt(err ** 2 + _curvature_bias(t, hz, window_s, hop_s) ** 2) + _ERR_FLOOR_REL * np.abs(hz)
    return Track(t=t, hz=hz, hz_err=err, amplitude=amp, window_s=window_s, hop_s=hop_s, method=method, snr=snr)


def _chirp_rate(t, hz, window_s) -> float:
    """90th percentile of |d hz / dt| over finite frames about half a window apart, Hz/s."""
    ok = np.isfinite(hz)
    if ok.sum() < 3:
        return 0.0
    tf, hf = t[ok], hz[ok]
    lag = max(1, int(round(0.5 * window_s / max(np.median(np.diff(tf)), 1e-300))))
    if tf.size <= lag:
        lag = tf.size - 1
    rate = np.abs(hf[lag:] - hf[:-lag]) / (tf[lag:] - tf[:-lag])
    return float(np.percentile(rate, 90))


# --------------------------------------------------------------------------- API


def track_frequency(x, fs, *, fmin, fmax, window_s=None, hop_s=None, detrend=True,
                    min_snr=DEFAULT_MIN_SNR) -> Track:
    """Track the strongest spectral peak within ``[fmin, fmax]`` with one fixed window.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
        Real signal, any units, sampled uniformly; sample ``k`` is at ``k / fs``.
    fs : float
        Sample rate, Hz.
    fmin, fmax : float
        Search band, Hz, ``0 < fmin < fmax <= fs / 2``.
    window_s : float, optional
        Full window length, s (Gaussian standard deviation ``window_s / 10``). Default:
        between 4 and 10 cycles of ``fmin``, shortened from 10 cycles as far as the chirp
        rate seen in the signal asks (module docstring, "Window length").
    hop_s : float, optional
        Spacing of the window centres, s. Default ``window_s / 8``.
    detrend : bool or {'linear', 'constant'}, optional
        Remove each frame's local mean and slope (``True``/``'linear'``) or mean
        (``'constant'``) by a window-weighted fit before the FFT. Default True.
    min_snr : float, optional
        Local SNR (power ratio) below which a frame is NaN. Default 20 (13 dB).

    Returns
    -------
    Track
        ``method = "stft-gauss-logparabola"``; ``window_s`` and ``hop_s`` are floats
        (rounded to whole samples).

    Raises
    ------
    ValueError
        Bad band (``fmin >= fmax``, ``fmax`` above Nyquist), a signal shorter than the
        window, non-finite samples, bad ``window_s``/``hop_s``; the message names the
        argument and the fix.
    """
    x, fs = _check_signal(x, fs)
    fmin = _check_positive("fmin", fmin, "pass the lower edge of the search band in Hz (> 0)")
    fmax = _check_positive("fmax", fmax, "pass the upper edge of the search band in Hz")
    nyquist = fs / 2.0
    if fmin >= fmax:
        raise ValueError(f"fmin: {fmin:g} Hz is not below fmax = {fmax:g} Hz; pass fmin < fmax (swap them?)")
    if fmax > nyquist:
        raise ValueError(f"fmax: {fmax:g} Hz is above the Nyquist frequency fs/2 = {nyquist:g} Hz; "
                         "lower fmax or sample faster")
    detrend = _check_detrend(detrend)
    min_snr = _check_min_snr(min_snr)
    duration = x.size / fs

    def run(length_s, hop, clamp=False):
        m = max((MIN_WINDOW_SAMPLES - 1) // 2, int(round(length_s * fs / 2.0)))
        if clamp:
            m = min(m, (x.size - 1) // 2)
        if 2 * m + 1 > x.size:
            raise ValueError(f"x: {duration:.4g} s ({x.size} samples) is shorter than the window "
                             f"{(2 * m + 1) / fs:.4g} s; pass a longer signal or a shorter window_s")
        step = max(1, int(round((hop if hop is not None else length_s / 8.0) * fs)))
        centres = np.arange(m, x.size - m, step)
        lo, hi = np.full(centres.size, fmin), np.full(centres.size, fmax)
        raw = _frames(x, fs, centres, m, lo, hi, detrend, min_snr)
        return centres / fs, raw, (2 * m + 1) / fs, step / fs

    if hop_s is not None:
        hop_s = _check_positive("hop_s", hop_s, "pass the spacing of the window centres in s")
    if window_s is not None:
        window_s = _check_positive("window_s", window_s, "pass the window length in s, or None for the default")
        t, raw, length, hop = run(window_s, hop_s)
        return _finish(t, raw, length, hop, "stft-gauss-logparabola")

    short, long_ = CYCLES_SHORT / fmin, CYCLES_LONG / fmin
    upper = min(long_, duration / 2.0)
    if upper < short:
        upper = min(long_, duration)
    if upper < short:
        raise ValueError(f"x: {duration:.4g} s is shorter than {CYCLES_SHORT:g} cycles of fmin = {fmin:g} Hz "
                         f"({short:.4g} s); pass a longer signal, raise fmin or set window_s")
    length = upper
    result = run(length, hop_s, clamp=True)
    for _ in range(3):
        rate = _chirp_rate(result[0], result[1][0], result[2])
        wanted = 2.0 * SIGMAS_PER_HALF_WINDOW / math.sqrt(2.0 * math.pi * rate) if rate > 0 else math.inf
        wanted = min(max(wanted, short), upper)
        if wanted >= 0.9 * length:
            break
        length = wanted
        result = run(length, hop_s, clamp=True)
    t, raw, length, hop = result
    return _finish(t, raw, length, hop, "stft-gauss-logparabola")


def _guess_function(f_guess) -> Callable[[np.ndarray], np.ndarray]:
    if callable(f_guess):
        def g(t):
            t = np.asarray(t, dtype=float)
            try:
                out = np.asarray(f_guess(t), dtype=float)
                if out.shape != t.shape:
                    out = np.broadcast_to(out, t.shape).astype(float)
            except (TypeError, ValueError):
                out = np.array([float(f_guess(float(v))) for v in t])
            return out
        return g
    try:
        tg, hg = (np.asarray(a, dtype=float) for a in f_guess)
    except (TypeError, ValueError):
        raise ValueError("f_guess: not a callable nor a pair (t, hz) of arrays; pass f(t) -> Hz or (t_s, hz)") from None
    if tg.ndim != 1 or tg.shape != hg.shape or tg.size < 2:
        raise ValueError(f"f_guess: t and hz must be 1-D of equal length >= 2, got shapes {tg.shape} and {hg.shape}; "
                         "pass (t_s, hz) sampled along the run")
    if not (np.all(np.isfinite(tg)) and np.all(np.diff(tg) > 0)):
        raise ValueError("f_guess: t must be finite and strictly increasing; sort it and drop repeats")
    return lambda t: np.interp(np.asarray(t, dtype=float), tg, hg)


def track_adaptive(x, fs, *, f_guess, rel_band=0.3, cycles=8, hop_s=None, detrend=True,
                   min_snr=DEFAULT_MIN_SNR) -> Track:
    """Follow a chirp whose instantaneous frequency is approximately known.

    Each frame's window holds ``cycles`` cycles of the guessed local frequency
    (``window_s(t) = cycles / f_guess(t)``, Gaussian standard deviation
    ``window_s / 10``), so slow early parts get long windows and the fast end short
    ones; its peak is searched only within ``f_guess(t) * (1 +- rel_band)``.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
        Real signal, any units; sample ``k`` is at ``k / fs``.
    fs : float
        Sample rate, Hz.
    f_guess : callable or tuple of array_like
        Approximate instantaneous frequency, Hz: ``f_guess(t)`` for ``t`` in s (called
        with an array, element-wise as a fallback), or ``(t, hz)`` arrays of equal
        length, linearly interpolated (held constant beyond the ends). Must be
        positive and finite wherever a frame is placed.
    rel_band : float, optional
        Half-width of the search band relative to the guess, ``0 < rel_band < 1``.
        Default 0.3.
    cycles : float, optional
        Cycles of the guessed frequency per window, >= 4. Default 8 (``sigma_t`` is 0.8
        local periods); fewer cycles lower the curvature bias of a fast chirp, more
        lower the noise.
    hop_s : float, optional
        Spacing of the window centres, s. Default: a quarter of the shortest window
        that fits in the signal.
    detrend : bool or {'linear', 'constant'}, optional
        As in :func:`track_frequency`. Default True.
    min_snr : float, optional
        Local SNR (power ratio) below which a frame is NaN. Default 20 (13 dB).

    Returns
    -------
    Track
        ``method = "adaptive-gauss-logparabola"``; ``window_s`` has one value per frame.
        Only frames whose whole window lies within the signal are returned.

    Raises
    ------
    ValueError
        Bad ``f_guess`` (non-positive or non-finite where frames go), ``rel_band`` or
        ``cycles`` out of range, a signal too short for one window, non-finite samples.
    """
    x, fs = _check_signal(x, fs)
    g = _guess_function(f_guess)
    rel_band = float(rel_band) if isinstance(rel_band, (int, float, np.floating, np.integer)) else rel_band
    if not isinstance(rel_band, float) or not 0.0 < rel_band < 1.0:
        raise ValueError(f"rel_band: {rel_band!r} is not in (0, 1); pass the relative half-width of the band, e.g. 0.3")
    cycles = _check_positive("cycles", cycles, "pass the number of cycles per window, e.g. 8")
    if cycles < CYCLES_MIN:
        raise ValueError(f"cycles: {cycles:g} is below {CYCLES_MIN:g}; a Gaussian window of so few cycles overlaps "
                         f"DC and the negative frequency, pass cycles >= {CYCLES_MIN:g}")
    detrend = _check_detrend(detrend)
    min_snr = _check_min_snr(min_snr)
    nyquist = fs / 2.0
    last = x.size - 1

    def half_lengths(centres):
        guess = g(centres / fs)
        bad = ~(np.isfinite(guess) & (guess > 0))
        if bad.any():
            at = centres[np.argmax(bad)] / fs
            raise ValueError(f"f_guess: {guess[np.argmax(bad)]!r} Hz at t = {at:.6g} s is not positive and finite; "
                             "pass a guess that is positive over the whole signal")
        m = np.maximum((MIN_WINDOW_SAMPLES - 1) // 2, np.round(cycles * fs / guess / 2.0)).astype(np.int64)
        fits = (centres - m >= 0) & (centres + m <= last)
        return guess, m, fits

    if hop_s is None:
        probe = np.unique(np.round(np.linspace(0, last, 2001)).astype(np.int64))
        _, m_probe, fits = half_lengths(probe)
        if not fits.any():
            raise ValueError(f"x: {x.size / fs:.4g} s is shorter than one window of {cycles:g} cycles of f_guess "
                             f"(at least {(2 * m_probe.min() + 1) / fs:.4g} s); pass a longer signal or fewer cycles")
        step = max(1, int(round((2 * m_probe[fits].min() + 1) / 4.0)))
    else:
        step = max(1, int(round(_check_positive("hop_s", hop_s, "pass the spacing of the window centres in s") * fs)))
    centres = np.arange(0, last + 1, step, dtype=np.int64)
    guess, m, fits = half_lengths(centres)
    if not fits.any():
        raise ValueError(f"x: {x.size / fs:.4g} s is shorter than one window of {cycles:g} cycles of f_guess; "
                         "pass a longer signal or fewer cycles")
    centres, guess, m = centres[fits], guess[fits], m[fits]
    lo, hi = guess * (1.0 - rel_band), np.minimum(guess * (1.0 + rel_band), nyquist)
    raw = np.full((4, centres.size), np.nan)
    for i in range(centres.size):
        if lo[i] >= nyquist:
            continue
        raw[:, i:i + 1] = _frames(x, fs, centres[i:i + 1], int(m[i]), lo[i:i + 1], hi[i:i + 1], detrend, min_snr)
    return _finish(centres / fs, raw, (2 * m + 1) / fs, step / fs, "adaptive-gauss-logparabola")


def instantaneous_ratio(track: Track, t, reference_hz) -> dict:
    """Statistics of ``track.hz / reference(track.t)`` over the track's finite frames.

    Parameters
    ----------
    track : Track
        A frequency track.
    t : array_like, shape (n,)
        Times of the reference, s, strictly increasing.
    reference_hz : array_like, shape (n,)
        Reference frequency at ``t``, Hz, positive; linearly interpolated at ``track.t``.
        Frames outside ``[t[0], t[-1]]`` are not used.

    Returns
    -------
    dict
        ``median``, ``p5``, ``p95`` of the ratio (dimensionless), ``correlation`` (Pearson
        correlation of ``track.hz`` with the interpolated reference; NaN if either is
        constant) and ``n_frames`` (frames used).

    Raises
    ------
    ValueError
        Mismatched or unsorted ``t``/``reference_hz``, non-positive reference, or fewer
        than 3 usable frames.
    """
    t = np.asarray(t, dtype=float)
    ref = np.asarray(reference_hz, dtype=float)
    if t.ndim != 1 or t.shape != ref.shape or t.size < 2:
        raise ValueError(f"t: shapes {t.shape} and reference_hz {ref.shape} must be 1-D, equal and >= 2 long; "
                         "pass the reference sampled at t")
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise ValueError("t: must be finite and strictly increasing; sort it and drop repeats")
    inside = (track.t >= t[0]) & (track.t <= t[-1]) & np.isfinite(track.hz)
    r = np.interp(track.t[inside], t, ref)
    good = np.isfinite(r) & (r > 0)
    if not good.all():
        raise ValueError("reference_hz: non-positive or non-finite values where the track has frames; "
                         "pass a positive reference frequency in Hz")
    hz = track.hz[inside]
    if hz.size < 3:
        raise ValueError(f"track: only {hz.size} finite frames overlap t = [{t[0]:g}, {t[-1]:g}] s; "
                         "pass a reference covering the track, or a track with more reliable frames")
    return ratio_statistics(hz, r)


def ratio_statistics(hz, reference_hz) -> dict:
    """Median, 5-95 % range and correlation of ``hz / reference_hz`` over frames where both are finite.

    Parameters
    ----------
    hz, reference_hz : array_like, shape (k,)
        A track and a reference on the same frames, Hz.

    Returns
    -------
    dict
        As :func:`instantaneous_ratio`; every value None when fewer than 3 frames are usable.
    """
    hz, r = np.asarray(hz, dtype=float), np.asarray(reference_hz, dtype=float)
    use = np.isfinite(hz) & np.isfinite(r) & (r > 0)
    hz, r = hz[use], r[use]
    if hz.size < 3:
        return {"median": None, "p5": None, "p95": None, "correlation": None, "n_frames": int(hz.size)}
    ratio = hz / r
    p5, median, p95 = np.percentile(ratio, [5, 50, 95])
    if np.ptp(hz) > 0 and np.ptp(r) > 0:
        correlation = float(np.corrcoef(hz, r)[0, 1])
    else:
        correlation = float("nan")
    return {"median": float(median), "p5": float(p5), "p95": float(p95),
            "correlation": correlation, "n_frames": int(hz.size)}
