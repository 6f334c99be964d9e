"""The renders of a run (:func:`render_physical`, :func:`render_pitch`,
:func:`render_audification`, :func:`render_modal`) and the measures of a physical render.

``audio/physical.wav`` (kind ``physical``)
    The disk's own free-plate bending modes (:mod:`pipeline.physics.free_plate`) driven at the
    rim by the simulated normal-force fluctuation ``Fz - mean(Fz)``, in real time (file
    time = simulated time, factor 1). Mode placement: the axisymmetric (0,1) mode, the
    free-plate mode the model's ``w1`` stands for (w1's paraboloid vanishes on the rim, so it
    is not itself a free-plate mode: ``docs/model.md``), sits at the measured bending
    frequency of the rolling disk, ``analysis.json natural.slip_hz`` (``natural.hz`` without it);
    every other mode at that frequency times its
    eigenvalue ratio ``lam^2 / lam_01^2``. (The Kirchhoff plate formula for all of them is
    recorded too, as ``plate_hz``: 85.9 Hz for (0,1) on the paper's disk, against the measured
    ~84 Hz of the rolling w1. Without a measured value the plate formula is used.) The
    force is brought to the audio rate band-limited (``resample_poly``), so it carries
    nothing above the simulation's ``fs / 2``; it is faded in over ``settle_s`` of
    simulated time (default 1 s) so the start-up transient of ``w1`` (a pseudosteady
    start releases ``w1`` from 0, not from its sag; it decays with the model's
    ``4 m / (15 beta)``, 0.16 s for the paper's disk) does not set the level of the whole
    file. Each mode decays at ``eta omega / 2`` (``loss_factor`` eta, default 0.002) and
    is a two-pole recursive filter; the output is the drive-point velocity
    ``sum_k W_k(R)^2 / M_k * v_k``. The friction force is not used: it lies in the
    plate's plane and drives in-plane, not bending, motion. The contact point travels
    round the rim (at psi' in the disk's frame); that is not modelled: the drive point is
    fixed, so of each pair of n-diameter modes one member is excited.
``audio/pitch.wav`` (kind ``pitch``)
    A phase-continuous tone (fundamental and 3 harmonics, amplitudes 1/k) whose
    fundamental is ``factor x f_forced(t)``, file time = simulated time (no stretch).
    ``f_forced`` is the analysis' forced-frequency track, interpolated across NaN frames
    (monotone cubic, PCHIP) and held at its first/last value outside the track. Default
    ``factor``: the smallest power of two (>= 1) that puts the median forced frequency at
    or above 200 Hz (128 for the paper's disks: 2.87 Hz -> 367 Hz). Loudness follows
    ``amplitude_forced`` (linear, relative to its maximum, floor 0.1) unless
    ``loudness: constant``.
``audio/audification.wav`` (kind ``audification``, only when listed)
    ``w1`` minus its slow sag (zero-phase 4th-order Butterworth high-pass at half the
    lowest forced frequency, or 0.5 Hz), faded in over ``settle_s``, played ``speed``
    times faster (default 16): every frequency in it times ``speed``, duration over
    ``speed``.
``audio/modal.wav`` (kind ``modal``, the plate model only)
    The simulated modal motion itself, in real time: each member's rate with the weight of
    :func:`render_modal`; nothing is synthesized after the run.
"""
import math

import numpy as np
from scipy import interpolate, signal

from . import check as audio_check
from ..physics.free_plate import W1_MODE, free_plate_modes, plate_frequency_scale
from .synthesis import harmonic_tone, modal_synthesis, to_audio_rate

#: Default transposition rule: smallest power of two putting the median forced frequency here...
PITCH_TARGET_HZ = 200.0
#: ...unless the whirr itself rises into hearing, from this frequency up: then it plays at its
#: true pitch (factor 1). A transposed fundamental must reach it too.
AUDIBLE_HZ = 20.0
#: Frames of the forced track that must reach AUDIBLE_HZ for the true-pitch rule.
TOP_FRAMES = 5

HARMONICS = 4


LOUDNESS_FLOOR = 0.1

INTENDED_RATE_HZ = 100.0


def default_transpose(hz):
    """The default pitch factor for a forced track ``hz`` (Hz) and why: ``(factor, rule)``.

    1 (true pitch) when at least :data:`TOP_FRAMES` frames of the track (NaN frames left out) reach
    :data:`AUDIBLE_HZ`: a real disk's whirr, whose part below hearing stays inaudible, as it does in
    the room (one stray frame does not decide it). Else the smallest power of two ``2^k`` with
    ``2^k median(hz) >= PITCH_TARGET_HZ`` (the paper's disks, whose whirr stays at a few hertz).
    """
    hz = np.sort(np.asarray(hz, dtype=float)[np.isfinite(hz)])
    top, median = float(hz[-min(TOP_FRAMES, hz.size)]), float(np.median(hz))
    if top >= AUDIBLE_HZ:
        return 1.0, (f"default: true pitch, since the forced frequency rises into hearing (to {top:.4g} Hz, "
                     f"above {AUDIBLE_HZ:g} Hz)")
    k = max(0, math.ceil(math.log2(PITCH_TARGET_HZ / median)))
    return float(2 ** k), (f"default: the forced frequency stays below {AUDIBLE_HZ:g} Hz (it reaches {top:.3g} "
                           f"Hz), so the smallest power of two putting its median at or above "
                           f"{PITCH_TARGET_HZ:g} Hz")


def forced_track(tracks):
    """``(t, hz)`` of the finite frames of the forced track, or None if fewer than 2."""
    t, hz = tracks.get("t"), tracks.get("f_forced")
    if t is None or hz is None:
        return None
    good = np.isfinite(t) & np.isfinite(hz) & (hz > 0)
    if np.count_nonzero(good) < 2:
        return None
    return np.asarray(t[good], float), np.asarray(hz[good], float)


def held(t_frames, values):
    """Monotone cubic through ``(t_frames, values)``, held constant outside them."""
    f = interpolate.PchipInterpolator(t_frames, values, extrapolate=False)
    lo, hi = t_frames[0], t_frames[-1]
    return lambda t: f(np.clip(t, lo, hi))


def settle_ramp(t, settle_s):
    if settle_s <= 0:
        return np.ones_like(t)
    return np.where(t < settle_s, 0.5 - 0.5 * np.cos(np.pi * np.clip(t / settle_s, 0, 1)), 1.0)


def intended_grid(duration, frames=None, time_scale=1.0):
    """Times of the intended track in a file of ``duration`` s: every 10 ms, plus the
    analysis frame times ``frames`` (simulated s) divided by ``time_scale`` (the file's speed),
    so that the track holds the analysis' values exactly."""
    grid = np.arange(int(math.floor(duration * INTENDED_RATE_HZ)) + 1) / INTENDED_RATE_HZ
    if frames is not None:
        f = np.asarray(frames, float) / time_scale
        grid = np.union1d(grid, f[(f >= 0) & (f <= duration)])
    return grid


def plate_modes(disk, natural_hz, count):
    """The ``count`` lowest free-plate modes of ``disk`` with their placed frequencies.

    Returns ``(modes, info)``: ``modes`` a list of dicts (n, s, lambda2, plate_hz, hz,
    weight = W(R)^2 / M in 1/kg), ``info`` the placement rule and its scale.
    """
    E, rho, nu, R, h = (float(disk[k]) for k in ("E", "rho", "nu", "R", "c"))
    found = free_plate_modes(nu, count)
    scale = plate_frequency_scale(E, rho, nu, R, h)
    w1 = next(m for m in found if (m.n, m.s) == W1_MODE)
    plate_w1 = w1.lam2 * scale
    if natural_hz is not None and math.isfinite(natural_hz) and natural_hz > 0:
        factor, rule = natural_hz / plate_w1, ("measured: (0,1) at the measured bending frequency of the rolling "
                                               "disk, the others at it x lambda^2 / lambda_01^2")
    else:
        factor, rule = 1.0, "plate formula lambda^2 / (2 pi R^2) sqrt(D / (rho c)) (no measured bending frequency)"
    mass_unit = rho * h * R * R
    modes = [{"n": m.n, "s": m.s, "lambda2": m.lam2, "plate_hz": m.lam2 * scale, "hz": m.lam2 * scale * factor,
              "rim_shape": m.rim, "weight_per_kg": m.rim ** 2 / (m.mass_factor * mass_unit)} for m in found]
    info = {"placement": rule, "scale_to_plate": factor, "plate_w1_hz": plate_w1, "natural_hz": natural_hz,
            "plate_hz_per_lambda2": scale}
    return modes, info


def render_physical(signals, fs, settings, modes, progress=None):
    """Drive-point velocity of the plate modes under ``Fz - mean(Fz)``; ``(y, extra)``."""
    sr = settings.sample_rate
    t = np.asarray(signals["t"], float)
    fz = np.asarray(signals["Fz"], float)
    x = (fz - fz.mean()) * settle_ramp(t, settings.settle_s)
    n_out = int(round(t.size * sr / fs))
    xa = to_audio_rate(x, fs, sr, n_out)
    kept = [m for m in modes if m["hz"] < 0.45 * sr]
    y = modal_synthesis(xa, sr, [m["hz"] for m in kept], [m["weight_per_kg"] for m in kept],
                        settings.loss_factor, progress=progress)
    extra = {"modes_used": len(kept), "modes_dropped_above_hz": 0.45 * sr if len(kept) < len(modes) else None,
             "excitation": "Fz - mean(Fz) (N), faded in over settle_s, resampled with resample_poly",
             "excitation_band_hz": fs / 2, "modes_above_excitation_band": sum(m["hz"] > fs / 2 for m in kept),
             "peak_velocity_m_s": float(np.max(np.abs(y - y.mean()))) if y.size else None}
    return y, extra


def render_pitch(forced, tracks, duration, settings, factor):
    """Harmonic tone at ``factor x f_forced(t)``; ``(y, intended_t, intended_hz)``."""
    sr = settings.sample_rate
    n = int(round(duration * sr))
    t = np.arange(n) / sr
    f_of = held(*forced)
    f_inst = factor * f_of(t)
    gain = None
    amp = tracks.get("amplitude_forced")
    if settings.loudness == "amplitude" and amp is not None:
        good = np.isfinite(amp) & np.isfinite(tracks["t"]) & (amp > 0)
        if np.count_nonzero(good) >= 2:
            a = held(np.asarray(tracks["t"][good], float), np.asarray(amp[good], float))(t)
            gain = np.maximum(a / np.max(a), LOUDNESS_FLOOR)
    y = harmonic_tone(f_inst, sr, harmonics=HARMONICS, gain=gain)
    grid = intended_grid(n / sr, forced[0])
    return y, grid, factor * f_of(grid)


def render_audification(signals, fs, forced, settings):
    """``w1`` minus its sag, sped up ``speed`` times; ``(y, highpass_hz)``."""
    t = np.asarray(signals["t"], float)
    w1 = np.asarray(signals["w1"], float)
    cut = 0.5 * float(np.min(forced[1])) if forced is not None else 0.5
    sos = signal.butter(4, cut, "highpass", fs=fs, output="sos")
    x = signal.sosfiltfilt(sos, w1) * settle_ramp(t, settings.settle_s)
    rate = fs * settings.speed
    n_out = int(round(t.size * settings.sample_rate / rate))
    return to_audio_rate(x, rate, settings.sample_rate, n_out), cut


def render_modal(signals, fs, settings, members, mass):
    """The plate model's own modal motion: ``sum_k sqrt(c_k / m) q_k'(t)``, real time; ``(y, extra)``.

    Each member's rate (``w1dot`` for the first) weighted by its rms shape over the plate,
    ``sqrt(c_k / m)`` (the squared weights sum the surface's mean-square normal velocity), faded
    in over ``settle_s`` and brought to the audio rate band-limited. No radiation efficiency is
    applied: every member is weighted as if it radiated alike, which overstates the n >= 1
    members at low ka, where an n-pole's efficiency falls as (ka)^(2n + 2).
    """
    t = np.asarray(signals["t"], float)
    x = np.zeros_like(t)
    weights = {}
    for k, member in enumerate(members):
        name = "w1dot" if k == 0 else member.name + "dot"
        weights[name] = math.sqrt(member.mass / mass)
        rate = np.asarray(signals[name], float)
        x += weights[name] * (rate - rate.mean())
    x *= settle_ramp(t, settings.settle_s)
    n_out = int(round(t.size * settings.sample_rate / fs))
    extra = {"weights": weights, "weight_rule": "sqrt(c_k / m): each member's rms shape over the plate",
             "excitation_band_hz": fs / 2,
             "peak_velocity_m_s": float(np.max(np.abs(x))) if x.size else None}
    return to_audio_rate(x, fs, settings.sample_rate, n_out), extra


def physical_measures(y, sr, forced, settle_s):
    """Spectral centroid (whole file, and per second) and rhythm of a physical render.

    Rhythm: the spectral flux (:func:`pipeline.audio.check.onset_envelope`) after
    ``settle_s``; its dominant modulation frequency in [max(0.2, 0.5 x the lowest forced
    frequency) Hz, 30 Hz] over the whole file and in 3 s windows every 1 s, each window's
    value also over the median forced frequency in it (1: one excitation per wobble).
    """
    t_c, c = audio_check.centroid_track(y, sr)
    seconds = np.floor(t_c).astype(int)
    per_s = [(k + 0.5, float(np.nanmedian(c[seconds == k])) if np.any(np.isfinite(c[seconds == k])) else None)
             for k in np.unique(seconds)]
    centroid = {"spectral_centroid_hz": float(np.nanmedian(c)),
                "spectral_centroid_track": {"t": [p[0] for p in per_s], "hz": [p[1] for p in per_s],
                                            "rule": "median of librosa spectral_centroid frames (n_fft 8192) "
                                                    "in each second"}}
    env, fs_env = audio_check.onset_envelope(y, sr)
    start = min(settle_s, 0.25 * y.size / sr)
    fmin = max(0.2, 0.5 * float(np.min(forced[1])) if forced is not None else 0.5)
    out = {"envelope": "spectral flux (librosa.onset.onset_strength, n_fft 4096, hop 10 ms)", "from_s": start,
           "band_hz": [fmin, 30.0],
           "dominant_hz": audio_check.modulation_peak(env, fs_env, fmin=fmin, fmax=30.0, start_s=start)}
    t, hz = audio_check.modulation_track(env, fs_env, fmin=fmin, start_s=start)
    out.update(t=t, hz=hz, window_s=3.0)
    if forced is not None and t.size:
        f_of = held(*forced)
        ref = np.array([np.median(f_of(np.linspace(c - 1.5, c + 1.5, 31))) for c in t])
        ratio = hz / ref
        out.update(forced_hz=ref, ratio_to_forced=ratio, ratio_to_forced_median=float(np.median(ratio)))
    return {**centroid, "rhythm": out}
