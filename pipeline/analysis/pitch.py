"""The fundamental of a recorded whirr: a rising harmonic tone in room noise.

Pure functions on arrays (no files). Two passes:

1. :func:`coarse_pitch` -- a harmonic-sum salience on an STFT: for each candidate f0 on a
   log grid (:data:`GRID_CENTS` apart) the sum over harmonics k = 1..:data:`HARMONICS` of the
   compressed magnitude at k f0, minus the same sum half-way between the harmonics (a
   subharmonic f0 / 2 collects the true harmonics at its even k and loses them at the
   half-way points; 2 f0 loses the odd ones). A fundamental weaker than its harmonics, or
   missing, still gets the salience of the whole comb. Dynamic programming then picks the
   path of greatest total salience that moves by at most :data:`MAX_JUMP_CENTS` per frame,
   so a click or a hand noise cannot pull single frames away.
2. :func:`harmonic_track` -- each of the first :data:`REFINED_HARMONICS` harmonics is
   followed by :func:`pipeline.analysis.spectral.track_adaptive` within +-0.3 f0 of k x the
   coarse path, with windows of the same duration (:data:`CYCLES` periods of f0), and each
   gives an estimate f_k / k with its own 1-sigma. The frame's f0 is their inverse-variance
   mean; its ``f_err`` is the mean's 1-sigma and the spread of the harmonics' estimates
   about it (their weighted standard deviation), in quadrature: where the harmonics disagree
   (a mistracked one, a room mode pulling one) the uncertainty says so.

The whirr (:func:`whirr`) is the longest stretch of refined frames with gaps of at most
:data:`MAX_GAP_S`, lasting at least :data:`MIN_WHIRR_S`; it ends where the tone stops: the
motion's end. In noise the fast end of the whirr falls below the refined frames' SNR before
it stops, so :func:`continuation_end` follows the tone past its last refined frame along the
coarse path, for as long as it stands above a control path.
"""
from dataclasses import dataclass

import numpy as np
from scipy import ndimage, signal

from .spectral import track_adaptive

#: Harmonics summed by the coarse salience, and refined one by one.
HARMONICS, REFINED_HARMONICS = 6, 3
#: Spacing of the coarse candidates, cents, and the largest move of the coarse path per frame.
GRID_CENTS, MAX_JUMP_CENTS = 10.0, 60.0
#: Periods of f0 per refinement window (the same duration for every harmonic), and the longer
#: windows tried in turn where these find no whirr (a tone in noise: each doubling ~3 dB of SNR).
CYCLES, LOW_SNR_CYCLES = 8.0, (16.0, 32.0)
#: With the longer windows a frame is also a tone where two harmonics' estimates of f0 agree
#: within this many combined sigma (in noise their bands' peaks are unrelated).
AGREE_SIGMAS = 3.0
#: Local SNR (power ratio) a harmonic's peak needs in a refined frame: 10 dB.
MIN_SNR = 10.0
#: Longest gap inside the whirr, s.
MAX_GAP_S = 0.25
#: Frames transformed at once by the coarse pass.
FRAME_BLOCK = 256
#: Shortest whirr, s (a disk's lasts seconds; a stray comb in coloured noise, a tenth of one).
MIN_WHIRR_S = 0.5
#: Least share of the frames it spans that a whirr holds.
MIN_WHIRR_DENSITY = 0.5
#: A coarse frame holds the tone where its path's salience, as a running median over
#: :data:`CONTRAST_FRAMES` frames, stands this many robust standard deviations above the frame's
#: candidates (in white noise alone the path, the largest of ~700, sits at 1.8, at most ~4).
VOICED_CONTRAST, CONTRAST_FRAMES = 5.0, 5


#: Following the tone past its last refined frame (:func:`continuation_end`): the band about the
#: coarse path (relative half-width), the factor of the control path (the band about 0.8 x the
#: path holds no harmonic of it up to the fourth), the running median (frames) and the margin
#: (dB) by which the path's SNR must stand above the control's.
CONTINUATION_BAND, CONTROL_FACTOR, CONTINUATION_FRAMES, CONTINUATION_DB = 0.06, 0.8, 15, 3.0
#: How far past the last refined frame the tone is followed, s (a tone still heard there, or at
#: the end of the file, has no end this can tell).
CONTINUATION_LOOK_S = 5.0
#: The tone's level in its band (:func:`level_end`): its level over the last LEVEL_ON_S s before
#: the last frame, the smoothing of the band's power, s, how long its power must stay below
#: half-way to the floor after it, s, the least contrast between level and floor, dB, and the
#: multiple of the last frame's pitch the band reaches up to (in harmonics: the pitch goes on rising).
LEVEL_ON_S, LEVEL_SMOOTH_S, LEVEL_HOLD_S, LEVEL_CONTRAST_DB, LEVEL_TOP = 0.5, 0.05, 0.1, 10.0, 2.0
#: The tail after the stop (:func:`tail_decay`): the power's smoothing, s; the stretch skipped
#: after the stop (the band filter's own ring), s; the windows of its low envelope, s, and their
#: percentile; how far above the floor it is read, dB; the fewest windows; how far it is read, s;
#: the least contrast between the tone's level and the floor, dB.
TAIL_SMOOTH_S, TAIL_SKIP_S, TAIL_WINDOW_S, TAIL_PERCENTILE, TAIL_FLOOR_DB, TAIL_POINTS, TAIL_LOOK_S = (
    0.005, 0.005, 0.01, 20.0, 6.0, 4, 1.0)
TAIL_CONTRAST_DB = 20.0
#: The whirr has stopped where the coarse path is off it for this long, s (:func:`voiced_end`),
#: on it meaning within this relative band of its law; a stop claimed this much or more before
#: the coarse path's last frame on it is contradicted, s.
VOICED_GAP_S, VOICED_BAND, VOICED_SLACK_S = 1.0, 0.1, 0.5


@dataclass(frozen=True)
class PitchTrack:
    """The refined fundamental, one row per frame.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Frame centres, s from the start of the signal.
    f, f_err : ndarray, shape (n,)
        Fundamental and its 1-sigma, Hz (NaN where no harmonic was found).
    harmonics : ndarray, shape (REFINED_HARMONICS, n)
        Each harmonic's estimate of the fundamental, f_k / k, Hz (NaN where it was not found).
    snr : ndarray, shape (n,)
        Largest local SNR (power ratio) over the harmonics.
    amplitude : ndarray, shape (n,)
        Largest amplitude over the harmonics, in the signal's units (0 where none was found).
    agree : ndarray of bool, shape (n,)
        Two of the harmonics' estimates agree within :data:`AGREE_SIGMAS` combined sigma.
    cycles : float
        Periods of f0 per window.
    """

    t: np.ndarray
    f: np.ndarray
    f_err: np.ndarray
    harmonics: np.ndarray
    snr: np.ndarray
    amplitude: np.ndarray
    agree: np.ndarray
    cycles: float


def salience_map(x, sr, *, fmin, fmax, frame_s, hop_s):
    """The harmonic-sum salience of every candidate fundamental in every frame (module docstring, pass 1).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Signal sampled at ``sr`` Hz.
    fmin, fmax : float, keyword-only
        Search band of the fundamental, Hz.
    frame_s, hop_s : float, keyword-only
        STFT frame length and hop, s.

    Returns
    -------
    t : ndarray, shape (n_frames,)
        Frame centres, s.
    grid : ndarray, shape (n_candidates,)
        The candidates, Hz, :data:`GRID_CENTS` apart from ``fmin``.
    salience : ndarray, shape (n_candidates, n_frames)
        Comb minus half-way comb of the compressed magnitude (float32).
    """
    n_frame = int(round(frame_s * sr))
    hop = max(1, int(round(hop_s * sr)))
    nfft = 1 << int(np.ceil(np.log2(2 * n_frame)))
    df = sr / nfft
    grid = fmin * 2.0 ** (np.arange(0.0, 1200.0 * np.log2(fmax / fmin) + GRID_CENTS, GRID_CENTS) / 1200.0)
    taps = [(k, k * grid / df) for k in np.r_[np.arange(1, HARMONICS + 1), np.arange(0.5, HARMONICS)]]
    top_bin = min(int(max(bins.max() for _, bins in taps)) + 2, nfft // 2 + 1)
    window = signal.get_window("hann", n_frame).astype(np.float32)
    frames = np.lib.stride_tricks.sliding_window_view(np.asarray(x, dtype=np.float32), n_frame)[::hop]
    t = (np.arange(frames.shape[0]) * hop + (n_frame - 1) / 2.0) / sr
    salience = np.empty((grid.size, t.size), dtype=np.float32)
    for start in range(0, t.size, FRAME_BLOCK):  # blocks of frames: memory bounded by the salience
        block = frames[start:start + FRAME_BLOCK]
        block = (block - block.mean(axis=1, keepdims=True)) * window
        magnitude = np.abs(np.fft.rfft(block, nfft, axis=1))[:, :top_bin].T ** 0.5  # compressed
        total = np.zeros((grid.size, block.shape[0]), dtype=np.float32)
        for k, bins in taps:
            inside = bins < top_bin - 1
            lo = np.floor(bins[inside]).astype(int)
            frac = (bins[inside] - lo)[:, None].astype(np.float32)
            comb = (1 - frac) * magnitude[lo] + frac * magnitude[lo + 1]
            total[inside] += comb if float(k).is_integer() else -comb
        salience[:, start:start + block.shape[0]] = total
    return t, grid, salience


def standardized(salience):
    """Each frame's salience in robust standard deviations above its median over the candidates."""
    centre = np.median(salience, axis=0)
    scale = 1.4826 * np.median(np.abs(salience - centre), axis=0)
    return (salience - centre) / np.maximum(scale, 1e-30)


def coarse_pitch(x, sr, *, fmin, fmax, frame_s, hop_s):
    """The harmonic-sum path of the fundamental (module docstring, pass 1), through the salience of
    :func:`salience_map` (the same parameters) by dynamic programming.

    Returns
    -------
    t, f0, contrast : ndarray, shape (n_frames,)
        Frame centres (s), the path (Hz), and how far the path's salience stands above the
        frame's other candidates (in robust standard deviations: median and MAD over the
        candidates); :data:`VOICED_CONTRAST` and above is a tone.
    """
    t, grid, salience = salience_map(x, sr, fmin=fmin, fmax=fmax, frame_s=frame_s, hop_s=hop_s)
    jump = int(MAX_JUMP_CENTS // GRID_CENTS)
    score = salience[:, 0].copy()
    back = np.zeros((t.size, grid.size), dtype=np.int64)
    for j in range(1, t.size):
        padded = np.pad(score, jump, constant_values=-np.inf)
        window = np.lib.stride_tricks.sliding_window_view(padded, 2 * jump + 1)
        best = np.argmax(window, axis=1)
        back[j] = np.arange(grid.size) + best - jump
        score = window[np.arange(grid.size), best] + salience[:, j]
    path = np.empty(t.size, dtype=np.int64)
    path[-1] = int(np.argmax(score))
    for j in range(t.size - 1, 0, -1):
        path[j - 1] = back[j, path[j]]
    contrast = ndimage.median_filter(standardized(salience)[path, np.arange(t.size)], CONTRAST_FRAMES, mode="nearest")
    return t, grid[path], contrast


def harmonic_track(x, sr, *, coarse_t, coarse_f0, hop_s, cycles=CYCLES, rel_band=0.3, min_snr=MIN_SNR):
    """Refine a coarse path of the fundamental on its first harmonics (module docstring, pass 2).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Signal sampled at ``sr`` Hz.
    coarse_t, coarse_f0 : ndarray, shape (m,)
        The coarse path (s, Hz), interpolated linearly between its frames.
    hop_s : float, keyword-only
        Spacing of the refined frames, s.
    cycles : float, keyword-only
        Periods of f0 per window (:data:`CYCLES`; :data:`LOW_SNR_CYCLES` in noise).
    rel_band, min_snr : float, keyword-only
        The band searched about the path (relative half-width for the fundamental; k times
        narrower for harmonic k) and the local SNR (power ratio) a harmonic's peak needs.

    Returns
    -------
    PitchTrack
    """
    estimates, errors, snrs, amplitudes, t = [], [], [], [], None
    nyquist = sr / 2.0
    for k in range(1, REFINED_HARMONICS + 1):
        if k * np.min(coarse_f0) * 1.3 >= nyquist:
            break
        track = track_adaptive(x, sr, f_guess=(coarse_t, k * coarse_f0), rel_band=rel_band / k, cycles=cycles * k,
                               hop_s=hop_s, min_snr=min_snr)
        if t is None:
            t = track.t
        estimates.append(np.interp(t, track.t, track.hz / k, left=np.nan, right=np.nan))
        errors.append(np.interp(t, track.t, track.hz_err / k, left=np.nan, right=np.nan))
        snrs.append(np.interp(t, track.t, np.nan_to_num(track.snr), left=0.0, right=0.0))
        amplitudes.append(np.interp(t, track.t, np.nan_to_num(track.amplitude), left=0.0, right=0.0))
    estimates, errors = np.array(estimates), np.array(errors)
    weights = np.where(np.isfinite(estimates) & (errors > 0), 1.0 / np.where(errors > 0, errors, 1.0) ** 2, 0.0)
    total = weights.sum(axis=0)
    found = total > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(found, np.nansum(weights * np.nan_to_num(estimates), axis=0) / total, np.nan)
        spread2 = np.where(found, np.nansum(weights * (np.nan_to_num(estimates) - mean) ** 2, axis=0) / total, np.nan)
        f_err = np.sqrt(1.0 / total + spread2)
    agree = np.zeros(t.size, dtype=bool)
    for i in range(len(estimates)):
        for j in range(i + 1, len(estimates)):
            with np.errstate(invalid="ignore"):
                agree |= np.abs(estimates[i] - estimates[j]) <= AGREE_SIGMAS * np.hypot(errors[i], errors[j])
    return PitchTrack(t=t, f=mean, f_err=np.where(found, f_err, np.nan), harmonics=estimates,
                      snr=np.max(np.array(snrs), axis=0), amplitude=np.max(np.array(amplitudes), axis=0),
                      agree=agree, cycles=float(cycles))


def whirr(track, *, max_gap_s=MAX_GAP_S):
    """Indices ``(first, last)`` of the longest stretch of finite frames with gaps of at most
    ``max_gap_s``, or None when it lasts less than :data:`MIN_WHIRR_S` or holds fewer than
    :data:`MIN_WHIRR_DENSITY` of the frames it spans (a tone is heard in most of them; stray
    combs in coloured noise come and go)."""
    good = np.flatnonzero(np.isfinite(track.f))
    if good.size < 2:
        return None
    breaks = np.flatnonzero(np.diff(track.t[good]) > max_gap_s)
    starts, ends = np.r_[0, breaks + 1], np.r_[breaks, good.size - 1]
    spans = track.t[good[ends]] - track.t[good[starts]]
    longest = int(np.argmax(spans))
    hop = float(np.median(np.diff(track.t)))
    if spans[longest] < MIN_WHIRR_S or ends[longest] - starts[longest] + 1 < MIN_WHIRR_DENSITY * spans[longest] / hop:
        return None
    return int(good[starts[longest]]), int(good[ends[longest]])


def path_snr(x, sr, t, f0, *, hop_s, rel_band, cycles=CYCLES):
    """Local SNR (power ratio) of the strongest of the first harmonics of a given path.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Signal sampled at ``sr`` Hz.
    t, f0 : ndarray, shape (m,)
        The path: times (s, spaced by ``hop_s``) and its fundamental (Hz).
    hop_s, rel_band, cycles : float, keyword-only
        Spacing of the frames, s, the band searched about ``k f0`` (relative half-width), and the
        periods of f0 per window.

    Returns
    -------
    ndarray, shape (m,)
        Largest SNR over the harmonics (``track_adaptive``'s); 0 where no harmonic's band holds a
        peak, NaN where no window fits in the signal.
    """
    snr = []
    for k in range(1, REFINED_HARMONICS + 1):
        if k * np.max(f0) * (1.0 + rel_band) >= sr / 2.0:
            break
        track = track_adaptive(x, sr, f_guess=(t, k * f0), rel_band=rel_band, cycles=cycles * k, hop_s=hop_s,
                               min_snr=0.0)
        snr.append(np.interp(t, track.t, np.nan_to_num(track.snr, nan=0.0), left=np.nan, right=np.nan))
    with np.errstate(all="ignore"):
        return np.nanmax(np.array(snr), axis=0) if snr else np.full(t.shape, np.nan)


def continuation_end(x, sr, *, t_last, path, hop_s, cycles=CYCLES):
    """Where the tone stops, followed past its last refined frame along the coarse path.

    From ``t_last`` on, the coarse path (:func:`coarse_pitch`, which stays on a tone far below the
    refined frames' SNR) is compared with a control path :data:`CONTROL_FACTOR` x below it in the
    same frames (the same noise, clatter and room): the tone goes on while the running median over
    :data:`CONTINUATION_FRAMES` frames of their SNRs' ratio (:func:`path_snr`) stays
    :data:`CONTINUATION_DB` above 0 dB; past the stop the path wanders in the noise. A tone below
    the refined frames' SNR is so still heard (a whirr at 0 dB SNR, its last refined frame 0.2 s
    before its stop, is followed to within 0.06 s of it), and no model of the pitch is assumed.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Signal sampled at ``sr`` Hz.
    t_last : float, keyword-only
        The last refined frame's time, s.
    path : tuple of ndarray, keyword-only
        The coarse path ``(t, f0)``: s, Hz.
    hop_s, cycles : float, keyword-only
        Spacing of the frames, s, and the periods of f0 per window.

    Returns
    -------
    float or None
        The last frame at which the tone stands above the control, s (``t_last`` when none after
        it does); None where the path does not hold the tone over the :data:`CONTINUATION_FRAMES`
        frames before ``t_last``, where it sounds (a silence after it would tell nothing: at
        -20 dB the path's SNR is below the margin all along), or still holds it
        :data:`CONTINUATION_LOOK_S` later or at the end of the path.
    """
    path_t, path_f0 = path
    lead = CONTINUATION_FRAMES * hop_s  # the frames before t_last, where the tone is known to sound
    t = np.arange(t_last - lead, min(t_last + CONTINUATION_LOOK_S, path_t[-1], x.size / sr), hop_s)
    if t.size < CONTINUATION_FRAMES + 2:
        return None
    f0 = np.interp(t, path_t, path_f0)
    on = path_snr(x, sr, t, f0, hop_s=hop_s, rel_band=CONTINUATION_BAND, cycles=cycles)
    off = path_snr(x, sr, t, CONTROL_FACTOR * f0, hop_s=hop_s, rel_band=CONTINUATION_BAND, cycles=cycles)
    floor = 1e-3  # a band without a peak: 30 dB below a unit SNR
    ratio_db = 10.0 * np.log10(np.maximum(np.nan_to_num(on), floor) / np.maximum(np.nan_to_num(off), floor))
    heard = ndimage.median_filter(ratio_db, CONTINUATION_FRAMES, mode="nearest") > CONTINUATION_DB
    known = t < t_last - 0.5 * hop_s
    if not heard[known].all():  # the path does not hold the tone where it sounds: its silence tells nothing
        return None
    gone = np.flatnonzero(~heard & ~known)
    return max(t_last, float(t[gone[0] - 1])) if gone.size else None


def voiced_end(t, f0, contrast, *, t_from, law):
    """The last coarse frame on the whirr before the first stretch of :data:`VOICED_GAP_S` without
    one, from ``t_from`` on, s; None where that stretch starts at ``t_from``.

    A frame is on the whirr where the coarse path is a tone (:data:`VOICED_CONTRAST`) within
    :data:`VOICED_BAND` of the whirr's law ``(A, n, t0)``, f = A (t0 - t)^-n, before t0: a tone
    that the refined frames lose (a room's fades) goes on rising along it here, where a clatter
    or a room's tail after the stop, however tonal, does not.
    """
    a, n, t0 = law
    ahead = t0 - t
    on_law = np.zeros(t.size, dtype=bool)
    rising = ahead > 0
    on_law[rising] = np.abs(np.log(f0[rising] / (a * ahead[rising] ** -n))) < np.log1p(VOICED_BAND)
    voiced = (contrast >= VOICED_CONTRAST) & on_law & (t >= t_from)
    hop = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    gap = max(1, int(round(VOICED_GAP_S / hop)))
    silent = ndimage.minimum_filter1d((~voiced).astype(np.int8), gap, origin=-(gap // 2)) > 0  # none for gap from here
    after = np.flatnonzero(silent & (t >= t_from))
    first = after[0] if after.size else t.size
    last = np.flatnonzero(voiced[:first])
    return float(t[last[-1]]) if last.size else None


def tone_band(x, sr, *, f_last):
    """``x`` band-passed from 0.7 ``f_last`` to :data:`LEVEL_TOP` x the :data:`REFINED_HARMONICS`-th
    harmonic of ``f_last`` (the tone's harmonics as its pitch goes on rising), or None where no
    such band fits below Nyquist."""
    lo, hi = 0.7 * f_last, min(0.45 * sr, 1.1 * LEVEL_TOP * REFINED_HARMONICS * f_last)
    if not lo < hi:
        return None
    return signal.sosfiltfilt(signal.butter(4, [lo, hi], btype="band", fs=sr, output="sos"), x)


def tail_decay(x, sr, *, stop_s, f_last):
    """The decay time (power, 1/e) of what sounds on after the tone stops at ``stop_s``, s, or None.

    A room (or the disk's own ringing) answers the tone with a tail h(tau) and so delays every
    frame's pitch by the tail's energy centroid, between 0 (no tail) and its decay time (all tail,
    exponential); :func:`pipeline.stages.listen.listen` corrects t0 by half of it, with half of it
    as its 1-sigma. In :func:`tone_band` the power, smoothed over :data:`TAIL_SMOOTH_S`, is read
    from :data:`TAIL_SKIP_S` after the stop as its :data:`TAIL_PERCENTILE` th percentile over
    windows of :data:`TAIL_WINDOW_S` (a clatter's clicks lie above it; the percentile of the tail's
    noise-like power runs parallel to its mean), down to :data:`TAIL_FLOOR_DB` above the floor
    (the 10th percentile over :data:`TAIL_LOOK_S`, at least :data:`TAIL_CONTRAST_DB` below the
    tone), and the decay is the Theil-Sen slope of that level in dB. On exponential tails of RT60
    0.3, 0.6 and 1 s (decays of 22, 43 and 72 ms), with and without a clatter, it read 0.86-1.4 x
    the decay, and 1.7 x from a stop found 25 ms late (read later, where the tail bends into the
    floor): the correction's 1-sigma of half the decay holds the delay either way. None where
    fewer than :data:`TAIL_POINTS` windows stand above the floor (no tail to read: a dry recording).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Signal sampled at ``sr`` Hz.
    stop_s, f_last : float, keyword-only
        When the tone stops, s, and its last fundamental, Hz.
    """
    from scipy.stats import theilslopes  # here: scipy.stats takes a third of a second to load

    start, stop = max(0, int((stop_s - LEVEL_ON_S) * sr)), min(x.size, int((stop_s + TAIL_LOOK_S) * sr))
    band = tone_band(x[start:stop], sr, f_last=f_last)
    if band is None:
        return None
    power = ndimage.uniform_filter1d(band * band, max(1, int(TAIL_SMOOTH_S * sr)))
    t = (start + np.arange(band.size)) / sr
    on = np.median(power[(t > stop_s - LEVEL_ON_S) & (t < stop_s - TAIL_SKIP_S)]) if t[0] < stop_s - TAIL_SKIP_S else 0.0
    after = t > stop_s
    if not on > 0 or after.sum() < sr * TAIL_WINDOW_S * TAIL_POINTS:
        return None
    level = 10.0 * np.log10(power / on + 1e-30)
    floor = np.percentile(level[after], 10)
    if floor > -TAIL_CONTRAST_DB:  # the noise hides the tail's slope (at 10 dB SNR it read 0.09-0.5 s for 0.02 s)
        return None
    centres = np.arange(stop_s + TAIL_SKIP_S, t[-1] - 0.5 * TAIL_WINDOW_S, 0.2 * TAIL_WINDOW_S)
    envelope = np.array([np.percentile(level[np.abs(t - c) < 0.5 * TAIL_WINDOW_S], TAIL_PERCENTILE) for c in centres])
    below = np.flatnonzero(envelope < floor + TAIL_FLOOR_DB)
    points = below[0] if below.size else envelope.size
    if points < TAIL_POINTS:
        return None
    slope = theilslopes(envelope[:points], centres[:points])[0]  # dB/s
    return float(-10.0 / np.log(10.0) / slope) if slope < 0 else None


def level_end(x, sr, *, t_last, f_last):
    """Where the tone's band falls silent after its last refined frame, or None.

    The band from 0.7 ``f_last`` to :data:`LEVEL_TOP` x the :data:`REFINED_HARMONICS`-th
    harmonic of ``f_last`` (band-passed, its power smoothed over :data:`LEVEL_SMOOTH_S`) holds the
    tone at its level over the :data:`LEVEL_ON_S` s before ``t_last``; after it, the floor is the
    band's 10th percentile. The tone ends at the first moment past ``t_last`` from which the band's
    power stays below half-way between the two for :data:`LEVEL_HOLD_S`: the smoothing spreads a
    step evenly about it, so an abrupt stop crosses half its power where it stops, and a room
    that carries on less than the direct sound's power does not delay it (half-way in dB did:
    by half the smoothing, and by 0.2 s in a room of RT60 0.6 s). Model-free: it follows
    a tone whose pitch the frames lost (a nutation's fast vibrato at the end of a toy's whirr),
    and it says nothing (None) where level and floor lie less than :data:`LEVEL_CONTRAST_DB`
    apart (a tone at a few dB above broadband noise).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Signal sampled at ``sr`` Hz.
    t_last, f_last : float, keyword-only
        The last refined frame: its time (s) and fundamental (Hz).

    Returns
    -------
    float or None
        The time the band falls silent, s (>= ``t_last``).
    """
    start = max(0, int((t_last - LEVEL_ON_S - 4.0 * LEVEL_SMOOTH_S) * sr))
    band = tone_band(x[start:], sr, f_last=f_last)
    if band is None or band.size < 8 * int(LEVEL_SMOOTH_S * sr):
        return None
    power = ndimage.uniform_filter1d(band * band, max(1, int(LEVEL_SMOOTH_S * sr)))
    hop = max(1, int(0.1 * LEVEL_SMOOTH_S * sr))
    t = (start + np.arange(0, band.size, hop)) / sr
    level = 10.0 * np.log10(power[::hop] + 1e-30)
    before, after = (t >= t_last - LEVEL_ON_S) & (t <= t_last), t > t_last
    if before.sum() < 2 or after.sum() < 2:
        return None
    on, floor = float(np.median(level[before])), float(np.percentile(level[after], 10))
    if on - floor < LEVEL_CONTRAST_DB:
        return None
    hold = max(1, int(round(LEVEL_HOLD_S * sr / hop)))
    quiet = after & (power[::hop] < 0.5 * (10.0 ** (0.1 * on) + 10.0 ** (0.1 * floor)))
    stays = ndimage.minimum_filter1d(quiet.astype(np.int8), hold, origin=-(hold // 2))  # quiet from here on for hold
    where = np.flatnonzero(stays > 0)
    return float(t[where[0]]) if where.size else None
