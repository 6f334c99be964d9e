"""The bending mode's frequency: over the whole run, while theta' slips and while it sticks.

Phases
    With the paper's friction, d1 sgn(theta') holds theta' at zero part of the time: theta'
    *sticks* in the friction law's knee, and the bending mode, with theta pinned, rings
    toward the rim-held frequency; while theta' *slips* it rings near the rolling one
    (``docs/model.md``). A sample sticks when d1 > 0 and ``|theta'| <= KNEE_WIDTHS x width``
    (tanh(10) = 1 - 4e-9: the moment is not saturated), or theta' = 0 under the exact law.
Estimators
    No single method is the measurement; the spread between honest ones is part of the
    uncertainty. Each phase is measured around its own predicted frequency (the whole run
    around the median of :func:`natural_track`) by

    * ``tracker``: a Gaussian-window peak track of w1 within ``NATURAL_REFINE`` of that
      frequency, median of the frames whose window core (+-2 sigma_t) lies in the phase for
      ``PHASE_PURITY`` of its time;
    * ``instantaneous``: the instantaneous frequency of w1 band-passed around the mode
      (zero-phase Butterworth, +-``BANDPASS_REL``; Hilbert phase), median over the phase's
      samples with amplitude above ``AMPLITUDE_GATE`` x its median;
    * ``phase_advance``: the Hilbert phase gained over the phase's spans divided by their
      duration (a mean frequency that counts every cycle, weak ones too);
    * ``fft``: the peak of the Hann-windowed, zero-padded spectrum (log-parabolic
      interpolation) of ``FFT_WINDOW_S`` windows (the whole run if shorter), or of each span
      of a phase, median.

    A phase is measured on its spans that hold ``MIN_CYCLES`` cycles of its frequency after
    one cycle is cut from each end (the band-pass filter's memory), and only where the mode
    rings above the integration's resolution on w1: a ringing of ``RESOLVED_FACTOR`` x (w1's
    atol + rtol max|w1|) or less is the integrator's error, not the disk's motion (a stiff
    disk whose mode the run never excites rings at round-off, and every estimator then reads
    a different frequency out of noise). Each estimate is the
    median of the estimators; its 1-sigma error is the tracker's median per-frame error and
    half the estimators' range in quadrature. A phase without such a span, or measured by
    fewer than two estimators (one method alone cannot bound its error), gets ``null`` and a
    reason.
"""
import math

import numpy as np
from scipy import signal

from . import spectral
from ..physics import parameters as P
from ..physics.friction import EXACT, SIGN_LAWS
from .frequencies import window_mean

#: |theta'| within this many friction-law widths counts as stuck.
KNEE_WIDTHS = 10.0
#: The wide search band of the tracker: (lowest reference x first, highest x second).
SEARCH_BAND = (0.8, 1.2)
#: Second pass of the tracker: +- this fraction around where the mode rings clearly.
NATURAL_REFINE = 0.1
#: Half-width of the band-pass around a phase's centre frequency, relative.
BANDPASS_REL = 0.2
#: Fewest cycles of its predicted frequency a span of a phase needs to be measured.
MIN_CYCLES = 4.0
#: Share of a tracker frame's core that must lie in the phase.
PHASE_PURITY = 0.9
#: Samples with a band-passed amplitude below this fraction of the median are not used.
AMPLITUDE_GATE = 0.5
#: Window of the FFT estimator over the whole run, s.
FFT_WINDOW_S = 2.0

#: The band's envelope must exceed this many times the integration's resolution on w1 for at
#: least RINGING_SHARE of a phase's samples.
RESOLVED_FACTOR, RINGING_SHARE = 10.0, 0.1

ESTIMATORS = ("tracker", "instantaneous", "phase_advance", "fft")


def w1_resolution(w1, solver):
    """The integration's resolution on w1, m: its atol plus rtol x max|w1|.

    ``solver`` is the run's record of it (``run.json``'s ``solver``: ``rtol`` and the
    per-state ``atol``, the integrator's error control per step).
    """
    return float(solver["atol"][P.W1] + solver["rtol"] * (np.max(np.abs(w1)) if np.size(w1) else 0.0))


def natural_track(s, fs, band_hz):
    """Bending-mode track of w1 (:class:`pipeline.analysis.spectral.Track`, Hz and m).

    Two passes: the wide band ``band_hz`` = (low, high), Hz, finds the mode in the frames
    where it rings clearly (local SNR at or above the median); the track is then redone
    within ``NATURAL_REFINE`` of their median frequency, so frames in which the mode has
    decayed between excitations cannot lock onto harmonics of the forced vibration.
    """
    wide = spectral.track_frequency(s["w1"], fs, fmin=band_hz[0], fmax=min(band_hz[1], 0.45 * fs))
    good = np.isfinite(wide.hz)
    if not good.any():
        return wide
    clear = good & (wide.snr >= np.median(wide.snr[good]))
    return _phase_track(s["w1"], fs, float(np.median(wide.hz[clear])))


def stick_mask(thetadot, *, sign_law, width, d1):
    """Samples at which theta' sticks (bool array of the shape of ``thetadot``).

    Parameters
    ----------
    thetadot : ndarray, shape (n,)
        theta', rad/s.
    sign_law : str
        The scene's ``friction.sign`` (``smooth`` or ``exact``).
    width : float
        The smooth law's width, rad/s.
    d1 : float
        The friction moment about a1, N m; without it nothing sticks.
    """
    thetadot = np.asarray(thetadot, dtype=float)
    if d1 <= 0.0:
        return np.zeros(thetadot.shape, dtype=bool)
    if SIGN_LAWS.index(sign_law) == EXACT:
        return thetadot == 0.0
    return np.abs(thetadot) <= KNEE_WIDTHS * width


def spans(mask):
    """``(start, stop)`` sample index pairs of the runs of True in ``mask`` (stop exclusive)."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def band_phase(w1, fs, centre_hz):
    """Phase and amplitude of w1 band-passed to ``centre_hz (1 +- BANDPASS_REL)``.

    Parameters
    ----------
    w1 : ndarray, shape (n,)
        Bending amplitude, m, sampled at ``fs`` (Hz).
    centre_hz : float
        Centre of the band, Hz.

    Returns
    -------
    phase : ndarray, shape (n,)
        Unwrapped Hilbert phase of the zero-phase (forward-backward) 4th-order Butterworth
        band-pass, rad; its derivative over 2 pi is the instantaneous frequency.
    amplitude : ndarray, shape (n,)
        Its envelope, m.
    """
    high = min(centre_hz * (1 + BANDPASS_REL), 0.45 * fs)
    sos = signal.butter(4, [centre_hz * (1 - BANDPASS_REL), high], btype="band", fs=fs, output="sos")
    analytic = signal.hilbert(signal.sosfiltfilt(sos, w1 - np.mean(w1)))
    return np.unwrap(np.angle(analytic)), np.abs(analytic)


def instantaneous_frequency(t, w1, fs, centre_hz, where):
    """Instantaneous frequency of w1 band-passed around ``centre_hz``, where its envelope is clear.

    Parameters
    ----------
    t, w1 : ndarray, shape (n,)
        Time (s) and bending amplitude (m), sampled at ``fs`` (Hz).
    centre_hz : float
        Centre of the band (:func:`band_phase`), Hz.
    where : ndarray of bool, shape (n,)
        The samples to keep.

    Returns
    -------
    hz : ndarray, shape (n,)
        The derivative of the band's phase over 2 pi, Hz, on the samples of ``where`` whose
        envelope is at least ``AMPLITUDE_GATE`` x its median over ``where``; NaN elsewhere.
    phase, amplitude : ndarray, shape (n,)
        The band's unwrapped phase (rad) and envelope (m).
    """
    phase, amplitude = band_phase(w1, fs, centre_hz)
    clear = where & (amplitude >= AMPLITUDE_GATE * np.median(amplitude[where]))
    return np.where(clear, np.gradient(phase, t) / (2 * np.pi), np.nan), phase, amplitude


def _fft_peak(x, fs, lo_hz, hi_hz):
    """Frequency of the largest peak of ``x``'s Hann-windowed spectrum in [lo, hi], Hz (NaN if none)."""
    n = x.size
    spectrum = np.abs(np.fft.rfft(signal.detrend(x) * np.hanning(n), 8 * n))
    f = np.fft.rfftfreq(8 * n, 1.0 / fs)
    inside = np.flatnonzero((f >= lo_hz) & (f <= hi_hz))
    if inside.size < 3:
        return math.nan
    k = inside[np.argmax(spectrum[inside])]
    if k in (inside[0], inside[-1]):
        return math.nan               # the band's edge, not a peak
    a, b, c = np.log(spectrum[k - 1:k + 2] + 1e-300)
    return float(f[k] + 0.5 * (a - c) / (a - 2 * b + c) * (f[1] - f[0]))


def _combine(values, frame_err):
    """Median of the estimators and its error: ``frame_err`` and half their range in quadrature.

    ``(None, None)`` with fewer than two estimators: one method alone cannot bound its error.
    """
    finite = [v for v in values.values() if v is not None]
    if len(finite) < 2:
        return None, None
    half_range = 0.5 * (max(finite) - min(finite))
    return float(np.median(finite)), float(math.hypot(frame_err if frame_err is not None else 0.0, half_range))


def _clean(values):
    return {k: (float(v) if v is not None and math.isfinite(v) else None) for k, v in values.items()}


def _phase_track(w1, fs, centre_hz):
    """The tracker of :func:`natural_track`'s second pass, centred on ``centre_hz``."""
    return spectral.track_frequency(w1, fs, fmin=centre_hz * (1 - NATURAL_REFINE),
                                    fmax=min(centre_hz * (1 + NATURAL_REFINE), 0.45 * fs))


def phase_estimates(s, fs, in_phase, centre_hz, *, track=None, whole_run=False, resolution_m=0.0):
    """The estimators of :data:`ESTIMATORS` over the samples ``in_phase``, Hz.

    Parameters
    ----------
    s : mapping of str to ndarray
        Trajectory signals (``t``, ``w1``).
    fs : float
        Sample rate, Hz.
    in_phase : ndarray of bool, shape (n,)
        The phase's samples.
    centre_hz : float
        Where the phase's mode is looked for (band-pass centre, tracker band, span
        lengths), Hz.
    track : pipeline.analysis.spectral.Track, keyword-only
        The bending-mode track to take the tracker's frames from (default: one tracked
        within ``NATURAL_REFINE`` of ``centre_hz``).
    whole_run : bool, keyword-only
        Measure over the whole run: the FFT takes ``FFT_WINDOW_S`` windows instead of the
        phase's spans.
    resolution_m : float, keyword-only
        The integration's resolution on w1, m (its atol + rtol max|w1|): a phase whose band
        rings at no more than :data:`RESOLVED_FACTOR` times it is not measured.

    Returns
    -------
    values : dict
        Estimator name -> Hz (None where it has nothing to measure).
    frame_err : float or None
        Median per-frame 1-sigma of the tracker frames used, Hz.
    used_s : float
        Duration of the spans measured, s.
    reason : str or None
        Why nothing could be measured (None when something was).
    """
    nothing = {name: None for name in ESTIMATORS}
    t, w1 = s["t"], s["w1"]
    lo, hi = centre_hz * (1 - BANDPASS_REL), centre_hz * (1 + BANDPASS_REL)
    if hi > 0.45 * fs:
        return nothing, None, 0.0, (f"its band {lo:.4g}-{hi:.4g} Hz reaches above 0.45 x the sample rate "
                                    f"({fs:g} Hz); simulate with a higher --fs")
    period = int(math.ceil(fs / centre_hz))     # also the span cut from each end (the filter's memory)
    shortest = int(math.ceil(MIN_CYCLES * fs / centre_hz)) + 2 * period
    runs = spans(in_phase)
    usable = [(a + period, b - period) for a, b in runs if b - a >= shortest]
    if not usable:
        if not runs:
            return nothing, None, 0.0, "it never occurs in this run"
        longest = max(b - a for a, b in runs) / fs
        return nothing, None, 0.0, (f"its longest span lasts {1e3 * longest:.3g} ms = {longest * centre_hz:.2g} "
                                    f"cycles of {centre_hz:.4g} Hz; a span needs {MIN_CYCLES + 2:g} (one cycle is "
                                    f"cut from each end)")
    use = np.zeros(t.size, dtype=bool)
    for a, b in usable:
        use[a:b] = True
    instantaneous, phase, amplitude = instantaneous_frequency(t, w1, fs, centre_hz, use)
    ringing = float(np.quantile(amplitude[use], 1.0 - RINGING_SHARE))
    if ringing <= RESOLVED_FACTOR * resolution_m:
        return nothing, None, 0.0, (f"the mode does not ring above the integration's resolution: its band's "
                                    f"envelope is {ringing:.2g} m or less for {100 * (1 - RINGING_SHARE):g} % of "
                                    f"the phase, within {RESOLVED_FACTOR:g} x the resolution on w1 "
                                    f"({resolution_m:.2g} m); the run does not excite it")
    if whole_run:
        n = min(int(FFT_WINDOW_S * fs), t.size)
        peaks = [_fft_peak(w1[i:i + n], fs, lo, hi) for i in range(0, t.size - n + 1, n // 2)]
    else:
        peaks = [_fft_peak(w1[a:b], fs, lo, hi) for a, b in usable]
    advance = sum(phase[b - 1] - phase[a] for a, b in usable) / sum((b - 1 - a) / fs for a, b in usable)
    values = {"tracker": None, "instantaneous": np.nanmedian(instantaneous) if np.isfinite(instantaneous).any()
              else None, "phase_advance": advance / (2 * np.pi),
              "fft": np.nanmedian(peaks) if np.isfinite(peaks).any() else None}
    frame_err = None
    try:
        track = track if track is not None else _phase_track(w1, fs, centre_hz)
    except ValueError:  # the signal is shorter than one window
        track = None
    if track is not None and np.isfinite(track.hz).any():
        core = window_mean(t, use.astype(float), track.t, 0.2 * track.window_s)
        frames = np.isfinite(track.hz) & (core >= PHASE_PURITY)
        if frames.any():
            values["tracker"] = float(np.median(track.hz[frames]))
            frame_err = float(np.median(track.hz_err[frames]))
    values = _clean(values)
    measured = [name for name, v in values.items() if v is not None]
    reason = None if len(measured) >= 2 else (f"only {measured or 'no estimator'} measured it; a value needs two "
                                              f"estimators")
    return values, frame_err, sum(b - a for a, b in usable) / fs, reason


def natural_summary(s, fs, track, *, stick, references, predicted, resolution_m=0.0):
    """The bending mode's frequency overall, while theta' slips and while it sticks.

    Parameters
    ----------
    s : mapping of str to ndarray
        Trajectory signals (``t``, ``w1``).
    fs : float
        Sample rate, Hz.
    track : pipeline.analysis.spectral.Track
        The bending-mode track of w1 (:func:`natural_track`): the whole run is measured
        around its median.
    stick : ndarray of bool, shape (n,)
        Samples at which theta' sticks (:func:`stick_mask`).
    references : dict
        ``rim_held_hz``, ``free_hz``, ``rolling_hz`` of the disk, Hz.
    predicted : dict
        ``slip`` and ``stick``: the linearized bending frequencies with theta' free and
        with theta held, medians over the run, Hz (None where undefined); each phase is
        measured around its own (slip: the rolling reference without one).
    resolution_m : float, keyword-only
        The integration's resolution on w1, m (:func:`phase_estimates`).

    Returns
    -------
    dict
        ``hz``, ``hz_err`` and ``estimators`` over the whole run; ``slip_hz``,
        ``slip_hz_err``, ``slip_estimators``, ``slip_predicted_hz``, ``slip_measured_s``
        and the same for ``stick_`` (a value None with ``..._reason`` when the phase could
        not be measured); ``stick_fraction``; the references.
    """
    good = np.isfinite(track.hz)
    centre = float(np.median(track.hz[good])) if good.any() else references["rolling_hz"]
    everything = np.ones(s["t"].size, dtype=bool)
    overall, overall_err, _, reason = phase_estimates(s, fs, everything, centre, track=track, whole_run=True,
                                                           resolution_m=resolution_m)
    hz, hz_err = _combine(overall, overall_err)
    out = {"hz": hz, "hz_err": hz_err, "estimators": overall, "stick_fraction": float(np.mean(stick))}
    if hz is None:
        out["reason"] = f"the whole run: {reason}"
    looks = (("slip", ~stick, predicted["slip"] or references["rolling_hz"]), ("stick", stick, predicted["stick"]))
    for name, mask, centre_hz in looks:
        out[f"{name}_predicted_hz"] = predicted[name]
        if not mask.any():
            values, err, used_s, reason = {e: None for e in ESTIMATORS}, None, 0.0, "it never occurs in this run"
        elif centre_hz is None:
            values, err, used_s, reason = {e: None for e in ESTIMATORS}, None, 0.0, "nothing predicts where to look"
        else:
            values, err, used_s, reason = phase_estimates(s, fs, mask, centre_hz, resolution_m=resolution_m)
        out[f"{name}_hz"], out[f"{name}_hz_err"] = _combine(values, err)
        out[f"{name}_estimators"] = values
        out[f"{name}_measured_s"] = used_s
        if out[f"{name}_hz"] is None:
            out[f"{name}_reason"] = f"theta' {'slipping' if name == 'slip' else 'stuck'}: {reason}"
    return {**out, **references}
