"""Listening with code: measurements made on the written WAV files themselves.

* :func:`pitch_check` -- the pitch of a file tracked by ``librosa.pyin`` against the
  fundamental it was meant to have (cents error, how much of it lies within tolerance,
  and whether it rises where the intended track rises).
* :func:`spectral_centroid` -- median ``librosa.feature.spectral_centroid`` of a file.
* :func:`onset_envelope` / :func:`modulation_peak` / :func:`modulation_track` -- the
  rhythm of a render: its spectral flux (new excitation per moment; the RMS envelope of a
  render whose modes ring longer than a wobble shows little of it) and the flux's dominant
  modulation frequency, over the whole file and in sliding windows.

pyin settings (for speed and to stay honest): the file is decimated by the largest whole
factor that keeps :data:`PYIN_RATE_PER_HZ` x the highest intended pitch and
:data:`PYIN_MIN_RATE_HZ` (the fundamental and its first five harmonics; pyin's cost grows with
the frame, which holds a fixed time, so with the rate); the search range is ``[0.8 min, 1.25 max]`` of the intended fundamental; the frame
holds at least four periods of the lowest pitch; the hop is ~32 ms (frames are compared
with the intended track at their centre times). Frames closer than one frame length to
either end (fades) and unvoiced frames are left out.
"""
import math

import numpy as np
from scipy import signal

from .wav import read_mono

#: Cents tolerance of the closed-loop check (median absolute error).
TOLERANCE_CENTS = 20.0
#: Step of the rise comparison, s, and the least change of the intended track in one step
#: (cents) for that step to count as a rise or fall.
RISE_STEP_S = 0.5
RISE_MIN_CENTS = 10.0
#: pyin's analysis rate: at least this many times the highest intended pitch, and this many Hz.
#: The fundamental and five harmonics fit below Nyquist; the median error agrees with a 16 kHz
#: analysis's to about half a cent on the shipped renders.
PYIN_RATE_PER_HZ, PYIN_MIN_RATE_HZ = 12.0, 2000.0


def load_librosa():
    """``librosa``, imported on first use (it is slow to import and only the checks need it)."""
    import librosa

    return librosa


def _decimated(y, sr, top_hz):
    """``y`` at ``sr / q``, the lowest rate of a whole factor that holds ``top_hz`` (see the module)."""
    q = int(sr // max(PYIN_MIN_RATE_HZ, PYIN_RATE_PER_HZ * top_hz))
    if q > 1:
        return signal.resample_poly(y, 1, q), sr / q
    return y, float(sr)


def pitch_check(wav_path, intended_t, intended_hz, *, tolerance_cents=TOLERANCE_CENTS):
    """Track the pitch of ``wav_path`` with pyin and compare it with ``(intended_t, intended_hz)``.

    Returns
    -------
    dict
        ``median_abs_cents``, ``median_cents`` (signed bias), ``p95_abs_cents``,
        ``fraction_within`` (of compared frames within ``tolerance_cents``),
        ``voiced_fraction``, ``frames`` (compared), ``rise_agreement`` (fraction of
        ``RISE_STEP_S`` steps where the intended track moves by more than
        ``RISE_MIN_CENTS`` in which the tracked pitch moves the same way; None if none),
        ``intended_rises`` / ``tracked_rises`` (last quarter's median above the first
        quarter's), ``rises`` (the tracked pitch rises where the intended one does:
        agreement >= 0.9 and the overall rise matches), ``passed`` (median within
        tolerance and ``rises``), and the pyin settings used.
    """
    lr = load_librosa()
    intended_t = np.asarray(intended_t, dtype=float)
    intended_hz = np.asarray(intended_hz, dtype=float)
    y, sr = read_mono(wav_path)
    lo, hi = float(np.min(intended_hz)), float(np.max(intended_hz))
    y, sr_a = _decimated(y, sr, hi)
    fmin, fmax = 0.8 * lo, 1.25 * hi
    if fmax < 4 * fmin:          # pyin's transition band needs a range of two octaves or more
        centre = math.sqrt(lo * hi)
        fmin, fmax = min(fmin, centre / 2), max(fmax, centre * 2)
    fmax = min(fmax, 0.45 * sr_a)
    frame_length = int(2 ** np.ceil(np.log2(4 * sr_a / fmin)))
    hop = max(64, int(round(0.032 * sr_a)))
    f0, voiced, _ = lr.pyin(y, fmin=fmin, fmax=fmax, sr=sr_a, frame_length=frame_length, hop_length=hop)
    ft = lr.times_like(f0, sr=sr_a, hop_length=hop)
    duration = y.size / sr_a
    edge = frame_length / sr_a
    inside = (ft > edge) & (ft < duration - edge)
    good = inside & voiced & np.isfinite(f0)
    settings = {"method": "librosa.pyin", "analysis_rate_hz": sr_a, "fmin_hz": fmin, "fmax_hz": fmax,
                "frame_length": frame_length, "hop_length": hop, "tolerance_cents": tolerance_cents}
    if np.count_nonzero(good) < 3:
        return {"median_abs_cents": None, "median_cents": None, "p95_abs_cents": None, "fraction_within": 0.0,
                "voiced_fraction": float(np.count_nonzero(good) / max(1, np.count_nonzero(inside))),
                "frames": int(np.count_nonzero(good)), "rise_agreement": None, "intended_rises": None,
                "tracked_rises": None, "rises": False, "passed": False, **settings}
    want = np.interp(ft[good], intended_t, intended_hz)
    cents = 1200 * np.log2(f0[good] / want)
    rise = _rise_agreement(ft[good], f0[good], want)
    return {"median_abs_cents": float(np.median(np.abs(cents))), "median_cents": float(np.median(cents)),
            "p95_abs_cents": float(np.percentile(np.abs(cents), 95)),
            "fraction_within": float(np.mean(np.abs(cents) <= tolerance_cents)),
            "voiced_fraction": float(np.count_nonzero(good) / np.count_nonzero(inside)),
            "frames": int(np.count_nonzero(good)), **rise,
            "passed": bool(np.median(np.abs(cents)) <= tolerance_cents and rise["rises"]), **settings}


def track_check(wav_path, intended_t, intended_hz, *, tolerance_cents=TOLERANCE_CENTS):
    """:func:`pitch_check` with the project's chirp tracker instead of pyin.

    For fast glides (an audification), where pyin's frames, which must hold several
    periods of the lowest pitch, smear the glide (~45 cents on a pure tone gliding
    30 -> 108 Hz in 1 s). :func:`pipeline.analysis.spectral.track_adaptive` follows the intended
    track (window 8 cycles of it, search within +-30 %, i.e. +-450 cents, so a 20-cent
    agreement is a measurement, not an echo of the guess), frames every 10 ms or 1/500 of
    the file. The file is first decimated to at least 16 x the highest intended frequency.
    Same keys as :func:`pitch_check`.
    """
    from ..analysis.spectral import track_adaptive

    intended_t = np.asarray(intended_t, dtype=float)
    intended_hz = np.asarray(intended_hz, dtype=float)
    y, sr = read_mono(wav_path)
    q = max(1, int(sr // (16 * np.max(intended_hz))))
    if q > 1:
        y = signal.resample_poly(y, 1, q)
    sr_a = sr / q
    settings = {"method": "pipeline.analysis.spectral.track_adaptive", "analysis_rate_hz": sr_a,
                "tolerance_cents": tolerance_cents}
    try:
        track = track_adaptive(y, sr_a, f_guess=(intended_t, intended_hz), hop_s=max(0.01, y.size / sr_a / 500))
    except ValueError as exc:
        return {"median_abs_cents": None, "frames": 0, "rises": False, "passed": False, "error": str(exc), **settings}
    good = np.isfinite(track.hz)
    duration = y.size / sr_a
    good &= (track.t > 0.02) & (track.t < duration - 0.02)
    if np.count_nonzero(good) < 3:
        return {"median_abs_cents": None, "frames": int(np.count_nonzero(good)), "rises": False, "passed": False,
                **settings}
    ft, f0 = np.asarray(track.t)[good], np.asarray(track.hz)[good]
    want = np.interp(ft, intended_t, intended_hz)
    cents = 1200 * np.log2(f0 / want)
    rise = _rise_agreement(ft, f0, want, step_s=max(ft[-1] - ft[0], 1e-9) / 8)
    return {"median_abs_cents": float(np.median(np.abs(cents))), "median_cents": float(np.median(cents)),
            "p95_abs_cents": float(np.percentile(np.abs(cents), 95)),
            "fraction_within": float(np.mean(np.abs(cents) <= tolerance_cents)),
            "voiced_fraction": float(np.count_nonzero(good) / len(track)), "frames": int(np.count_nonzero(good)),
            **rise, "passed": bool(np.median(np.abs(cents)) <= tolerance_cents and rise["rises"]), **settings}


def _rise_agreement(t, tracked, intended, step_s=RISE_STEP_S):
    """Do ``tracked`` and ``intended`` (Hz on frame times ``t``) move the same way?

    Both are reduced to medians over steps of ``step_s``; in every step where the
    intended track moves by more than ``RISE_MIN_CENTS`` the tracked one must move the
    same way."""
    edges = np.arange(t[0], t[-1] + step_s, step_s)
    idx = np.digitize(t, edges)
    tr, it = [], []
    for k in np.unique(idx):
        sel = idx == k
        if np.count_nonzero(sel) >= 2:
            tr.append(np.median(np.log2(tracked[sel])))
            it.append(np.median(np.log2(intended[sel])))
    tr, it = 1200 * np.array(tr), 1200 * np.array(it)
    d_t, d_i = np.diff(tr), np.diff(it)
    moving = np.abs(d_i) > RISE_MIN_CENTS
    agreement = float(np.mean(np.sign(d_t[moving]) == np.sign(d_i[moving]))) if np.any(moving) else None
    q = max(1, tracked.size // 4)
    intended_rises = bool(np.median(intended[-q:]) > np.median(intended[:q]) * 2 ** (RISE_MIN_CENTS / 1200))
    tracked_rises = bool(np.median(tracked[-q:]) > np.median(tracked[:q]) * 2 ** (RISE_MIN_CENTS / 1200))
    rises = (agreement is None or agreement >= 0.9) and (tracked_rises or not intended_rises)
    return {"rise_agreement": agreement, "intended_rises": intended_rises, "tracked_rises": tracked_rises,
            "rises": bool(rises)}


def spectral_centroid(wav_path, *, n_fft=8192, hop_length=2048):
    """Median spectral centroid of ``wav_path``, Hz, over frames within 40 dB of the loudest."""
    y, sr = read_mono(wav_path)
    return centroid_of(y, sr, n_fft=n_fft, hop_length=hop_length)


def centroid_of(y, sr, *, n_fft=8192, hop_length=2048):
    """:func:`spectral_centroid` of a signal in memory."""
    _, c = centroid_track(y, sr, n_fft=n_fft, hop_length=hop_length)
    return float(np.nanmedian(c))


def onset_envelope(y, sr, *, hop_s=0.01, n_fft=4096):
    """Spectral flux of ``y`` (``librosa.onset.onset_strength``: positive change of the
    log-mel spectrum from frame to frame), one value per ``hop_s``: how much *new*
    excitation each moment brings, which long-ringing modes do not mask. ``(env, fs_env)``.
    """
    lr = load_librosa()
    hop = max(1, int(round(hop_s * sr)))
    env = lr.onset.onset_strength(y=np.asarray(y, float), sr=sr, hop_length=hop, n_fft=n_fft)
    return np.asarray(env, float), sr / hop


def centroid_track(y, sr, *, n_fft=8192, hop_length=2048):
    """``(t, hz)``: per-frame spectral centroid (librosa) of ``y``, NaN in frames 40 dB below the loudest."""
    lr = load_librosa()
    y = np.asarray(y, float)
    n_fft = min(n_fft, int(2 ** np.floor(np.log2(max(y.size, 16)))))
    hop_length = min(hop_length, n_fft // 4)
    c = lr.feature.spectral_centroid(y=y, sr=sr, n_fft=n_fft, hop_length=hop_length)[0]
    rms = lr.feature.rms(y=y, frame_length=n_fft, hop_length=hop_length)[0]
    n = min(c.size, rms.size)
    c = np.where(rms[:n] >= 0.01 * rms[:n].max(), c[:n], np.nan)
    return lr.frames_to_time(np.arange(n), sr=sr, hop_length=hop_length), c


def modulation_peak(env, fs_env, *, fmin=0.5, fmax=30.0, start_s=0.0, end_s=None):
    """Dominant modulation frequency of an envelope (Hz): the highest peak of its
    Hann-windowed, 8x zero-padded spectrum in ``[fmin, fmax]``, over ``[start_s, end_s]``."""
    a = int(round(start_s * fs_env))
    b = env.size if end_s is None else min(env.size, int(round(end_s * fs_env)))
    e = env[a:b] - np.mean(env[a:b])
    n = e.size
    spec = np.abs(np.fft.rfft(e * np.hanning(n), 8 * n))
    f = np.fft.rfftfreq(8 * n, 1 / fs_env)
    band = (f >= fmin) & (f <= fmax)
    k = np.flatnonzero(band)[np.argmax(spec[band])]
    if 0 < k < spec.size - 1:                       # parabola through the log-magnitude
        l0, l1, l2 = np.log(spec[k - 1:k + 2] + 1e-300)
        den = l0 - 2 * l1 + l2
        shift = 0.5 * (l0 - l2) / den if den < 0 else 0.0
        return float(f[k] + shift * (f[1] - f[0]))
    return float(f[k])


def modulation_track(env, fs_env, *, window_s=3.0, hop_s=1.0, fmin=0.5, fmax=30.0, start_s=0.0):
    """Dominant modulation frequency of ``env`` in sliding windows: ``(t, hz)`` (window centres, s).

    Blind (no guess of the rate): each window's :func:`modulation_peak` in ``[fmin, fmax]``.
    """
    duration = env.size / fs_env
    centres = np.arange(start_s + window_s / 2, duration - window_s / 2 + 1e-9, hop_s)
    hz = [modulation_peak(env, fs_env, fmin=fmin, fmax=fmax, start_s=c - window_s / 2, end_s=c + window_s / 2)
          for c in centres]
    return centres, np.asarray(hz, float)
