"""The listen stage: a recording of a spinning disk -> its rising pitch as numbers.

``AUDIO`` -> ``DIR/listen.json`` (the fit, the end of the tone, a track summary, the settings,
what was skipped and why), ``DIR/listen.npz`` and ``DIR/tracks.csv`` (the track: ``t``, ``f``,
``f_err``), ``DIR/spectrogram.png``, ``DIR/rise.png`` and ``DIR/listen.html`` (the page, with
the recording's player). listen.json is written last: it vouches for the others.

The analysis is imported when it runs, so that the command line reads this module's defaults
without loading it.
"""
import dataclasses
import math
import os
from pathlib import Path

import numpy as np

from ..io import atomic_path, folder_lock, write_csv, write_json, write_npz, write_png
from ..schema.errors import SceneError
from .common import package_version, prepare_output_dir, vouch

SUMMARY, TRACKS, PLOT, PAGE = "listen.json", "listen.npz", "tracks.csv", "listen.html"
FIGURES = (("spectrogram.png", "Spectrogram of the recording with the tracked fundamental"),
           ("rise.png", "The fundamental against t0 - t on log axes, its fit, and the local exponent"))
DPI = 90
#: Defaults of the search band, Hz, and of the refined frames' spacing, s.
FMIN_HZ, FMAX_HZ, HOP_S = 20.0, 2000.0, 0.01
#: Periods of fmin in a coarse frame (within 0.05-0.4 s), and the fewest a file must last.
COARSE_PERIODS, MIN_PERIODS = 6.0, 16.0
#: The whirr's last frame at full level lies within this of its median over the frames before, dB.
END_DROP_DB, END_FRAMES = 3.0, 20
#: A whirr rises: its last frames lie at least this factor above its first.
MIN_RISE = 1.05
#: A fit tells its exponent where n_err is at most this share of n; where the frames' whirr does
#: not, the chirp search (:mod:`pipeline.analysis.chirp`) is tried, and the better-told fit kept.
DETERMINED = 0.5
#: Along the chirp search's path the refined frames search this relative band about it and take
#: peaks of this local SNR (power ratio, 3 dB): the path, fitted to the whole whirr, holds the
#: pitch to a few per cent, so the narrow band keeps the noise's peaks out.
CHIRP_BAND, CHIRP_MIN_SNR = 0.05, 2.0
#: The chirp search's frames are at least this long, s: what it needs is SNR, which a frame's
#: length buys, not time resolution, which the path gives.
CHIRP_FRAME_S = 0.3
#: ...and the whirr along it may have gaps this long, s (at -20 dB its frames come and go; the
#: path that holds them together was fitted to the whole of it).
CHIRP_MAX_GAP_S = 1.0
#: The envelope's lowest band edge, in multiples of --fmin (:class:`pipeline.audio.recording.Envelope`),
#: and the ratio of the signal's pitch to the envelope's from which the signal's frames are taken to
#: lie on a harmonic of the envelope's rate (:func:`_on_harmonics`).
ENVELOPE_FROM, HARMONIC_RATIO = 4.0, 1.5


def _settings(fmin_hz, fmax_hz, hop_s):
    for flag, value in (("--fmin", fmin_hz), ("--fmax", fmax_hz), ("--hop", hop_s)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise SceneError(flag, f"{value!r} is not a positive number", f"pass {flag} in {'s' if flag == '--hop' else 'Hz'}")
    if not fmax_hz > 1.5 * fmin_hz:
        raise SceneError("--fmax", f"{fmax_hz:g} Hz is not above 1.5 x --fmin ({fmin_hz:g} Hz)",
                         "pass a search band wider than half an octave")
    return {"fmin_hz": float(fmin_hz), "fmax_hz": float(fmax_hz), "hop_s": float(hop_s)}


def _ends(values, frames=5):
    """Medians of the first and the last ``frames`` values."""
    return float(np.median(values[:frames])), float(np.median(values[-frames:]))


def end_of_tone(track, last, *, window_s):
    """The time the tone stops (its last frame, s), its last frame at full level, s, and its 1-sigma, s.

    The frame at full level is the last tone frame within :data:`END_DROP_DB` of the median over
    the :data:`END_FRAMES` tone frames before it. The uncertainty is half the last frame's window
    and, where a room carries the tone on as it decays (or a click of the clatter makes a last
    frame), the time from the last frame at full level to the last frame, in quadrature.
    """
    tone = np.flatnonzero(np.isfinite(track.f[:last + 1]))
    level = 20.0 * np.log10(np.maximum(track.amplitude[tone], 1e-30))
    full = next((tone[i] for i in range(tone.size - 1, END_FRAMES - 1, -1)
                 if level[i] >= np.median(level[i - END_FRAMES:i]) - END_DROP_DB), last)
    return float(track.t[last]), float(track.t[full]), float(np.hypot(0.5 * window_s, track.t[last] - track.t[full]))


def _stretch_ends(track, found):
    """:func:`_ends` of the stretch ``found`` (first, last frame) of ``track``: Hz."""
    f = track.f[found[0]:found[1] + 1]
    return _ends(f[np.isfinite(f)])


def tone_end(recording, track, last, *, path, voicing, hop_s, fit):
    """When the whirr stops, by four methods, and the estimate with the uncertainty their spread gives.

    ``heard_s`` is the whirr's last refined frame (:func:`end_of_tone`); in noise the fast end
    falls below the frames' SNR before the tone stops, so it is a lower bound. ``followed_s``
    follows the tone on along the coarse ``path`` (:func:`pipeline.analysis.pitch.continuation_end`;
    None where the path misses the tone), ``level_s`` finds where its band falls silent
    (:func:`pipeline.analysis.pitch.level_end`; None without the contrast to tell); both start
    from the whirr's last frame at full level. ``voiced_s`` is the coarse path's last tone frame
    on the ``fit``'s law (:func:`pipeline.analysis.pitch.voiced_end`, on ``voicing``: its times,
    pitch and contrast; None without a fit): a stop claimed
    :data:`pipeline.analysis.pitch.VOICED_SLACK_S` or more before it is contradicted (a room's
    fade that the band's level took for silence) and not used.

    The end is ``level_s`` where there is one (it needs no model of the pitch), else
    ``followed_s``; its 1-sigma holds :func:`end_of_tone`'s, the chosen method's resolution and
    half the distance between ``level_s`` and ``followed_s`` (or, where ``level_s`` was
    contradicted, between ``followed_s`` and ``voiced_s``), in quadrature. Where no method sees
    the stop, the tone fades into the noise somewhere between the last moment it is heard
    (``heard_s``, or ``voiced_s`` if later) and ``latest_s``, the end of the file or, where the
    ``fit`` tells t0, t0 + 2 sigma if that is earlier (the pitch f = A (t0 - t)^-n cannot rise
    past t0): the end is the middle of that stretch, its 1-sigma half of it.

    Returns
    -------
    dict
        ``s``, ``err_s`` and ``methods`` (``{heard_s, followed_s, level_s, voiced_s, latest_s}``,
        s, and ``contradicted``: the names of the methods ``voiced_s`` contradicts).
    """
    from ..analysis.pitch import (
        CONTINUATION_FRAMES, LEVEL_SMOOTH_S, VOICED_SLACK_S, continuation_end, level_end, voiced_end,
    )

    f_last = float(track.f[last])
    heard_s, full_s, err_s = end_of_tone(track, last, window_s=track.cycles / f_last)
    followed_s = continuation_end(recording.x, recording.sr, t_last=full_s, path=path, hop_s=hop_s,
                                  cycles=track.cycles)
    level_s = level_end(recording.x, recording.sr, t_last=full_s, f_last=f_last)
    voiced_s = None if fit["n"] is None else voiced_end(*voicing, t_from=full_s, law=(fit["A"], fit["n"], fit["t0"]))
    lower_s = heard_s if voiced_s is None else max(heard_s, voiced_s)
    claimed = {"level_s": level_s, "followed_s": followed_s}
    contradicted = [name for name, value in claimed.items()
                    if value is not None and voiced_s is not None and value < voiced_s - VOICED_SLACK_S]
    level_s, followed_s = (None if name in contradicted else value for name, value in claimed.items())
    latest_s = recording.x.size / recording.sr
    if fit["n"] is not None and lower_s < fit["t0"] + 2.0 * fit["t0_err"] < latest_s:
        latest_s = fit["t0"] + 2.0 * fit["t0_err"]
    terms = [err_s]
    if level_s is not None:
        end_s = level_s
        terms.append(0.5 * LEVEL_SMOOTH_S)
        if followed_s is not None:
            terms.append(0.5 * abs(level_s - followed_s))
    elif followed_s is not None:
        end_s = followed_s
        terms.append(0.5 * CONTINUATION_FRAMES * hop_s)  # its running median's half-span
        if contradicted:  # a room's fade fooled the level: its tail may carry the path on past the stop
            terms.append(0.5 * abs(followed_s - voiced_s))
    else:  # nothing sees the stop: the tone fades into the noise somewhere between lower_s and latest_s
        end_s = 0.5 * (lower_s + latest_s)
        terms.append(0.5 * (latest_s - lower_s))
    return {"s": float(end_s), "err_s": float(np.hypot.reduce(terms)),
            "methods": {"heard_s": heard_s, **claimed, "voiced_s": voiced_s, "latest_s": float(latest_s),
                        "contradicted": contradicted}}


def _fitted(track, found):
    """The rise fit (with its bootstrap) of the stretch ``found`` of ``track``."""
    from ..analysis.rise import fit_rise

    span = slice(found[0], found[1] + 1)
    t, f, f_err = track.t[span], track.f[span], track.f_err[span]
    return with_bootstrap(fit_rise(t, f, hz_err=f_err), t, f, f_err)


def _determined(fit):
    """Whether a fit tells its exponent: ``n`` known to :data:`DETERMINED` of itself."""
    return fit["n"] is not None and fit["n_err"] <= DETERMINED * fit["n"]


def _chirp_whirr(recording, chirp, hop_s):
    """``(track, stretch, fit)`` of the whirr refined along the chirp search's path
    (:data:`CHIRP_BAND` about it, peaks of :data:`CHIRP_MIN_SNR`, the longest windows), or None."""
    from ..analysis.pitch import LOW_SNR_CYCLES, harmonic_track, whirr

    t, f = chirp["path"]
    track = harmonic_track(recording.x, recording.sr, coarse_t=t, coarse_f0=f, hop_s=hop_s, cycles=LOW_SNR_CYCLES[-1],
                           rel_band=CHIRP_BAND, min_snr=CHIRP_MIN_SNR)
    inside = (track.t >= chirp["start_s"]) & (track.t <= chirp["stop_s"])
    track = dataclasses.replace(track, f=np.where(inside, track.f, np.nan), f_err=np.where(inside, track.f_err, np.nan))
    found = whirr(track, max_gap_s=CHIRP_MAX_GAP_S)
    if found is None:
        return None
    fit = _fitted(track, found)
    return (track, found, fit) if fit["n"] is not None else None


def with_bootstrap(fit, t, hz, hz_err):
    """``fit`` (:func:`pipeline.analysis.rise.fit_rise`) with a block bootstrap of its residuals
    (:func:`pipeline.analysis.bootstrap.bootstrap_rise`, as ``bootstrap``) and its ``n_err``,
    ``t0_err`` the larger of the covariance's and the bootstrap's 1-sigma, with the spans' spread in
    quadrature: a track's frames share their windows, and the covariance counts them as independent."""
    from ..analysis.bootstrap import bootstrap_rise

    boot = bootstrap_rise(t, hz, fit, hz_err=hz_err)
    if boot is None:
        return {**fit, "bootstrap": None}
    out = {**fit, "bootstrap": boot}
    for key, fit_key in (("n_err", "n_fit_err"), ("t0_err", "t0_fit_err")):
        spread = np.sqrt(max(fit[key] ** 2 - fit[fit_key] ** 2, 0.0))
        out[key] = float(np.hypot(max(fit[fit_key], boot[key]), spread))
    return out


def with_room_delay(fit, recording, end, *, f_last):
    """``fit`` with ``room`` and, where the tone's tail after its stop can be read
    (:func:`pipeline.analysis.pitch.tail_decay`: a stop the band's level sees), t0 corrected for
    the tail's delay of the track: half the tail's decay time, with half of it in quadrature in
    ``t0_err`` (the delay, the tail's energy centroid, lies between none and the decay time).
    ``room`` is ``{tail_s, delay_s, delay_err_s}`` or None."""
    from ..analysis.pitch import tail_decay

    tail, methods = None, end["methods"]
    if fit["n"] is not None and methods["level_s"] is not None and "level_s" not in methods["contradicted"]:
        tail = tail_decay(recording.x, recording.sr, stop_s=end["s"], f_last=f_last)
    if tail is None:
        return {**fit, "room": None}
    delay = 0.5 * tail
    return {**fit, "t0": fit["t0"] - delay, "t0_err": float(np.hypot(fit["t0_err"], delay)),
            "room": {"tail_s": tail, "delay_s": delay, "delay_err_s": delay}}


def _coarse_hop(hop_s):
    """The coarse frames' spacing, s, for refined frames ``hop_s`` apart."""
    return max(2.0 * hop_s, 0.02)


def _coarse(recording, *, fmin_hz, fmax_hz, hop_s, frame_s):
    """:func:`pipeline.analysis.pitch.coarse_pitch` of ``recording.x``: ``(t, f0, contrast)``."""
    from ..analysis.pitch import coarse_pitch

    return coarse_pitch(recording.x, recording.sr, fmin=fmin_hz, fmax=fmax_hz, frame_s=frame_s,
                        hop_s=_coarse_hop(hop_s))


def _hear(recording, *, fmin_hz, fmax_hz, hop_s, frame_s, coarse=None):
    """What the frames, and where they hear no determined rising whirr the chirp search
    (:mod:`pipeline.analysis.chirp`), hear in ``recording.x`` (along ``coarse``, :func:`_coarse`'s,
    where given).

    Returns
    -------
    dict
        ``rising`` (``(track, stretch, fit)`` of the rising whirr, or None), ``heard`` (``(track,
        stretch)`` of the first whirr heard, rising or not, or None), ``path`` (the coarse path the
        rising whirr was refined along), ``coarse`` (the frames' coarse path), ``voicing`` (its
        times, pitch and contrast) and ``chirp`` (the search's summary, or None where it did not run).
    """
    from ..analysis.pitch import CYCLES, LOW_SNR_CYCLES, VOICED_CONTRAST, harmonic_track, whirr
    from ..analysis.chirp import chirp_search

    options = {"fmin_hz": fmin_hz, "fmax_hz": fmax_hz, "hop_s": hop_s, "frame_s": frame_s}
    coarse_t, coarse_f0, contrast = coarse if coarse is not None else _coarse(recording, **options)
    # The default windows, and where they hear no rising whirr that tells its exponent (a tone in
    # noise, or in a reverberant room, where the comb's contrast flickers about its threshold) the
    # longer ones, with which a frame is also a tone where two harmonics agree; the best told is kept.
    heard = rising = None
    for cycles in (CYCLES, *LOW_SNR_CYCLES):
        track = harmonic_track(recording.x, recording.sr, coarse_t=coarse_t, coarse_f0=coarse_f0, hop_s=hop_s,
                               cycles=cycles)
        tone = np.interp(track.t, coarse_t, contrast) >= VOICED_CONTRAST
        if cycles != CYCLES:
            tone |= track.agree
        track = dataclasses.replace(track, f=np.where(tone, track.f, np.nan), f_err=np.where(tone, track.f_err, np.nan))
        found = whirr(track)
        if found is not None:
            heard = heard or (track, found)
            f_start, f_end = _stretch_ends(track, found)
            if f_end > MIN_RISE * f_start:
                candidate = (track, found, _fitted(track, found))
                rising = candidate if rising is None or _better(candidate[2], rising[2]) else rising
                if _determined(rising[2]):
                    break
    path = coarse = (coarse_t, coarse_f0)
    chirp = None
    if rising is None or not _determined(rising[2]):  # no frame hears it well: the whole whirr may (analysis.chirp)
        chirp = chirp_search(recording.x, recording.sr, fmin=fmin_hz, fmax=fmax_hz, frame_s=max(frame_s, CHIRP_FRAME_S),
                             hop_s=_coarse_hop(hop_s))
        along = _chirp_whirr(recording, chirp, hop_s) if chirp["heard"] else None
        if along is not None and _better(along[2], None if rising is None else rising[2]):
            rising, path = along, chirp["path"]
    return {"rising": rising, "heard": heard, "path": path, "coarse": coarse, "chirp": chirp,
            "voicing": (coarse_t, coarse_f0, contrast)}


def _better(fit, other):
    """Whether ``fit`` tells its exponent better than ``other`` (None: no fit at all)."""
    return fit["n"] is not None and (other is None or other["n"] is None or fit["n_err"] < other["n_err"])


def _on_harmonics(signal_whirr, coarse):
    """Whether the signal's whirr lies on harmonics of the envelope's pitch: at least
    :data:`HARMONIC_RATIO` x the envelope's coarse path (:func:`_coarse`) over the frames where
    that path is a tone. A click train's comb holds every multiple of its rate, and the signal's
    frames may lock on one; its envelope's fundamental is the rate."""
    from ..analysis.pitch import VOICED_CONTRAST

    track, (first, last), _ = signal_whirr
    coarse_t, coarse_f0, contrast = coarse
    f = track.f[first:last + 1]
    rate = np.interp(track.t[first:last + 1], coarse_t, np.where(contrast >= VOICED_CONTRAST, coarse_f0, np.nan))
    both = np.isfinite(f) & np.isfinite(rate)
    return bool(both.sum() >= 5 and np.median(f[both] / rate[both]) >= HARMONIC_RATIO)


def listen(audio, *, fmin_hz=FMIN_HZ, fmax_hz=FMAX_HZ, hop_s=HOP_S):
    """Track the whirr of the recording ``audio`` and fit its finite-time rise (no files written).

    Returns
    -------
    summary : dict
        What listen.json holds (module docstring), without the file digests.
    recording : pipeline.audio.recording.Recording
    track : pipeline.analysis.pitch.PitchTrack
        Every refined frame (NaN where no tone).
    span : slice
        The whirr's frames in ``track``.

    Raises
    ------
    SceneError
        Bad settings, an unusable file (:func:`pipeline.audio.recording.read_recording`), or no
        rising tone in the search band.
    """
    from ..analysis.pitch import (
        AGREE_SIGMAS, CYCLES, GRID_CENTS, HARMONICS, LOW_SNR_CYCLES, MIN_SNR, MIN_WHIRR_S, REFINED_HARMONICS,
        VOICED_CONTRAST,
    )
    from ..analysis.chirp import CHIRP_RATIO
    from ..audio.recording import read_recording

    settings = _settings(fmin_hz, fmax_hz, hop_s)
    recording = read_recording(audio, top_hz=1.3 * REFINED_HARMONICS * fmax_hz, min_duration_s=MIN_PERIODS / fmin_hz,
                               envelope_from_hz=ENVELOPE_FROM * fmin_hz)
    fmax_hz = min(fmax_hz, recording.sr / (2.0 * 1.3))
    frame_s = float(np.clip(COARSE_PERIODS / fmin_hz, 0.05, 0.4))
    searched = (f"searched {fmin_hz:g}-{fmax_hz:g} Hz, in the signal and in its power's envelope, for a harmonic "
                f"comb of {HARMONICS} standing "
                f"{VOICED_CONTRAST:g} robust sigma above the noise, refined on {REFINED_HARMONICS} harmonics at "
                f"SNR >= {10 * math.log10(MIN_SNR):g} dB over {CYCLES:g} periods (then over "
                f"{' and '.join(f'{c:g}' for c in LOW_SNR_CYCLES)}, or two harmonics agreeing within "
                f"{AGREE_SIGMAS:g} sigma), for at least {MIN_WHIRR_S:g} s, and for a chirp f = A (t0 - t)^-n "
                f"standing {CHIRP_RATIO:g} x above its time-reversed control")
    options = {"fmin_hz": fmin_hz, "fmax_hz": fmax_hz, "hop_s": hop_s, "frame_s": frame_s}
    # The signal's own pitch, and its power's envelope's: a rattle's rate, where the signal holds
    # no line at it or its frames lock on a harmonic of it.
    signal_heard = _hear(recording, **options)
    envelope = dataclasses.replace(recording, x=recording.envelope)
    got, coarse, envelope_heard = signal_heard["rising"], None, None
    if got is not None and _determined(got[2]):  # heard well: the envelope only where the frames are on a harmonic
        coarse = _coarse(envelope, **options)
    if coarse is None or _on_harmonics(got, coarse):
        envelope_heard = _hear(envelope, coarse=coarse, **options)
    alternative = None if envelope_heard is None else envelope_heard["rising"]
    in_envelope = alternative is not None and (got is None or coarse is not None and _determined(alternative[2])
                                               or coarse is None and _better(alternative[2], got[2]))
    heard_in, chosen = ("envelope", envelope_heard) if in_envelope else ("signal", signal_heard)
    recording = envelope if in_envelope else recording
    rising, path, coarse_path, chirp, voicing = (chosen[key] for key in ("rising", "path", "coarse", "chirp", "voicing"))
    heard = signal_heard["heard"] or (envelope_heard or {}).get("heard")
    if rising is None:
        if heard is None:
            raise SceneError("AUDIO", f"{audio}: no rising tone found ({searched})",
                             "check that the disk is heard, or set --fmin/--fmax around its pitch")
        (track, (first, last)), (f_start, f_end) = heard, _stretch_ends(*heard)
        raise SceneError("AUDIO", f"{audio}: no rising tone found: the tone from {track.t[first]:.3g} s to "
                         f"{track.t[last]:.3g} s goes from {f_start:.4g} Hz to {f_end:.4g} Hz ({searched})",
                         "pass a recording of the disk's rising whirr")
    track, found, fit = rising
    f_start, f_end = _stretch_ends(track, found)
    span = slice(found[0], found[1] + 1)
    t, f, f_err = track.t[span], track.f[span], track.f_err[span]
    finite = np.isfinite(f)
    end = tone_end(recording, track, found[1], path=path, voicing=voicing, hop_s=settings["hop_s"], fit=fit)
    fit = with_room_delay(fit, recording, end, f_last=float(track.f[found[1]]))
    summary = {
        "audio": {"path": str(audio), "sample_rate": recording.file_sr, "channels": recording.channels,
                  "frames": recording.frames, "duration_s": recording.duration_s, "subtype": recording.subtype,
                  "analysis_rate_hz": recording.sr, "peak": recording.peak, "clipped_share": recording.clipped_share},
        "fit": fit,
        "end_s": end["s"], "end_err_s": end["err_s"], "end_methods": end["methods"],
        "track": {"start_s": float(t[0]), "frames": int(finite.sum()), "f_start_hz": f_start, "f_end_hz": f_end,
                  "f_min_hz": float(np.nanmin(f)), "f_max_hz": float(np.nanmax(f)),
                  "f_err_median_hz": float(np.nanmedian(f_err)),
                  "rel_err_median": float(np.nanmedian(f_err / f))},
        "settings": {**settings, "coarse_frame_s": frame_s, "grid_cents": GRID_CENTS, "harmonics": HARMONICS,
                     "refined_harmonics": REFINED_HARMONICS, "cycles": track.cycles,
                     "heard_in": heard_in,
                     "voicing": ("along the chirp search's path" if path is not coarse_path else
                                 "comb contrast" if track.cycles == CYCLES else
                                 f"comb contrast, or two harmonics agreeing within {AGREE_SIGMAS:g} sigma"),
                     "chirp_search": None if chirp is None else {k: v for k, v in chirp.items() if k != "path"},
                     "min_snr_db": 10 * math.log10(MIN_SNR), "voiced_contrast": VOICED_CONTRAST},
        "skipped": ({"fit": "the whirr's track does not fit f = A (t0 - t)^-n"} if fit["n"] is None else
                    {"room": "no tail after a stop the band's level sees: t0 is not corrected for a room"}
                    if fit["room"] is None else {}),
        "version": package_version(),
    }
    return summary, recording, track, span


def run_listen(audio, out_dir, *, fmin_hz=FMIN_HZ, fmax_hz=FMAX_HZ, hop_s=HOP_S):
    """Analyse the recording ``audio`` (:func:`listen`) and write the files of the module docstring.

    Parameters
    ----------
    audio : path-like
        A file soundfile reads.
    out_dir : path-like
        Output folder (made if needed).
    fmin_hz, fmax_hz : float, keyword-only
        Search band of the fundamental, Hz.
    hop_s : float, keyword-only
        Spacing of the track's frames, s.

    Returns
    -------
    dict
        The summary written to listen.json.
    """
    from ..analysis.pitch import REFINED_HARMONICS
    from ..report import figures
    from ..report.html import listen_page

    summary, recording, track, span = listen(audio, fmin_hz=fmin_hz, fmax_hz=fmax_hz, hop_s=hop_s)
    out_dir = prepare_output_dir(out_dir)
    with folder_lock(out_dir):
        t, f, f_err = track.t[span], track.f[span], track.f_err[span]
        write_npz(out_dir / TRACKS, {"t": t, "f": f, "f_err": f_err, "f_harmonics": track.harmonics[:, span],
                                     "snr": track.snr[span]})
        write_csv(out_dir / PLOT, {"t": t, "f": f, "f_err": f_err})
        heard_in = summary["settings"]["heard_in"]
        spectrogram = figures.spectrogram(recording.x, recording.sr, title=Path(audio).name + (
                                              "" if heard_in == "signal" else ": its power's envelope, where the whirr is heard"),
                                          fmax=min(1.5 * summary["track"]["f_max_hz"] * REFINED_HARMONICS,
                                                   recording.sr / 2), overlays=[(t, f, "fundamental", "w-")],
                                          window_s=max(0.05, 8.0 / summary["track"]["f_min_hz"]))
        write_png(spectrogram, out_dir / FIGURES[0][0], dpi=DPI)
        if summary["fit"]["n"] is not None:
            delay = summary["fit"]["room"]["delay_s"] if summary["fit"]["room"] else 0.0  # on t0's clock
            write_png(figures.rise_on_log_axes(t - delay, f, f_err, summary["fit"], title=Path(audio).name),
                      out_dir / FIGURES[1][0], dpi=DPI)
        shown = FIGURES if summary["fit"]["n"] is not None else FIGURES[:1]
        href = os.path.relpath(Path(audio).resolve(), out_dir.resolve())
        with atomic_path(out_dir / PAGE) as tmp:
            tmp.write_text(listen_page(summary, audio_href=href, figures=shown))
        summary = vouch(summary, out_dir, TRACKS, PLOT)
        write_json(out_dir / SUMMARY, summary)
    return summary
