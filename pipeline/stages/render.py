"""The render stage: an analyzed run folder -> WAV files + ``audio.json``.

``run_render(DIR)`` reads ``DIR/run.json``, ``DIR/trajectory.npz``, ``DIR/analysis.json``
and ``DIR/analysis.npz`` and writes, as the scene's ``audio:`` settings ask:

``audio/physical.wav`` (kind ``physical``)
    The disk's own free-plate bending modes (:mod:`pipeline.audio.plate`) driven at the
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

Every file: ``sample_rate`` 48000 (or 44100), 24-bit PCM (or 32-bit float), mean removed,
10 ms raised-cosine fades, peak-normalised to -1 dBFS. ``audio.json`` lists the files
(``path`` relative to DIR, ``kind``, ``sample_rate``, ``duration_s`` = samples / rate,
``factor``, ``intended_t``/``intended_hz`` at the file's own time base, at 100 Hz) and
what was measured on each written file: ``check`` (pyin pitch against the intended
track, :func:`pipeline.audio.check.pitch_check`) for pitch (and audification) files,
``spectral_centroid_hz`` and ``rhythm`` (envelope modulation) for physical files.
``audio.json`` is deleted first and written last, the completion mark.

Settings (scene ``audio:`` mapping, all optional): ``kinds``, ``sample_rate``,
``format`` (``pcm24`` | ``float``), ``transpose``, ``speed``, ``loss_factor``, ``modes``
(number of plate modes, default 12), ``loudness`` (``amplitude`` | ``constant``),
``settle_s``.
"""
import math
import time
from pathlib import Path

import numpy as np
from scipy import interpolate, signal

from ..audio import check as audio_check
from ..audio.plate import W1_MODE, free_plate_modes, plate_frequency_scale
from ..audio.settings import KINDS, audio_settings
from ..audio.synthesis import harmonic_tone, modal_synthesis, to_audio_rate
from ..audio.wav import FADE_S, PEAK_DBFS, finish, write_wav
from ..io import write_json
from ..scene import SceneError
from .analyze import current_scene, load_run
from .common import (
    AUDIO, AUDIO_DIR, SUMMARY, TRACKS, analysis_digest, package_version, prepare_output_dir, read_outputs,
    render_digest,
)

FILENAMES = {kind: f"{AUDIO_DIR}/{kind}.wav" for kind in KINDS}
#: Default transposition rule: smallest power of two putting the median forced frequency here.
PITCH_TARGET_HZ = 200.0
HARMONICS = 4
LOUDNESS_FLOOR = 0.1
INTENDED_RATE_HZ = 100.0
HEARING_LOW_HZ = 20.0
MIN_DURATION_S = 0.1

def default_transpose(median_hz):
    """Smallest power of two ``2^k`` (k >= 0) with ``2^k median_hz >= PITCH_TARGET_HZ``."""
    k = max(0, math.ceil(math.log2(PITCH_TARGET_HZ / median_hz)))
    return float(2 ** k)


# ------------------------------------------------------------------------ inputs


def _load_analysis(run_dir, record, scene):
    summary, tracks = read_outputs(run_dir, SUMMARY, TRACKS, command=f"euler-disk analyze {run_dir}")
    if summary.get("input_digest") != analysis_digest(scene, record):
        raise SceneError(str(run_dir), "analysis.json is stale (made from another trajectory or other "
                         "analysis settings)", f"run 'euler-disk analyze {run_dir}' again")
    return summary, tracks


def _forced_track(tracks):
    """``(t, hz)`` of the finite frames of the forced track, or None if fewer than 2."""
    t, hz = tracks.get("t"), tracks.get("f_forced")
    if t is None or hz is None:
        return None
    good = np.isfinite(t) & np.isfinite(hz) & (hz > 0)
    if np.count_nonzero(good) < 2:
        return None
    return np.asarray(t[good], float), np.asarray(hz[good], float)


def _held(t_frames, values):
    """Monotone cubic through ``(t_frames, values)``, held constant outside them."""
    f = interpolate.PchipInterpolator(t_frames, values, extrapolate=False)
    lo, hi = t_frames[0], t_frames[-1]
    return lambda t: f(np.clip(t, lo, hi))


def _settle_ramp(t, settle_s):
    if settle_s <= 0:
        return np.ones_like(t)
    return np.where(t < settle_s, 0.5 - 0.5 * np.cos(np.pi * np.clip(t / settle_s, 0, 1)), 1.0)


def _intended_grid(duration, frames=None, time_scale=1.0):
    """Times of the intended track in a file of ``duration`` s: every 10 ms, plus the
    analysis frame times ``frames`` (simulated s) divided by ``time_scale`` (the file's speed),
    so that the track holds the analysis' values exactly."""
    grid = np.arange(int(math.floor(duration * INTENDED_RATE_HZ)) + 1) / INTENDED_RATE_HZ
    if frames is not None:
        f = np.asarray(frames, float) / time_scale
        grid = np.union1d(grid, f[(f >= 0) & (f <= duration)])
    return grid


# ------------------------------------------------------------------------ renders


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
    x = (fz - fz.mean()) * _settle_ramp(t, settings.settle_s)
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
    f_of = _held(*forced)
    f_inst = factor * f_of(t)
    gain = None
    amp = tracks.get("amplitude_forced")
    if settings.loudness == "amplitude" and amp is not None:
        good = np.isfinite(amp) & np.isfinite(tracks["t"]) & (amp > 0)
        if np.count_nonzero(good) >= 2:
            a = _held(np.asarray(tracks["t"][good], float), np.asarray(amp[good], float))(t)
            gain = np.maximum(a / np.max(a), LOUDNESS_FLOOR)
    y = harmonic_tone(f_inst, sr, harmonics=HARMONICS, gain=gain)
    grid = _intended_grid(n / sr, forced[0])
    return y, grid, factor * f_of(grid)


def render_audification(signals, fs, forced, settings):
    """``w1`` minus its sag, sped up ``speed`` times; ``(y, highpass_hz)``."""
    t = np.asarray(signals["t"], float)
    w1 = np.asarray(signals["w1"], float)
    cut = 0.5 * float(np.min(forced[1])) if forced is not None else 0.5
    sos = signal.butter(4, cut, "highpass", fs=fs, output="sos")
    x = signal.sosfiltfilt(sos, w1) * _settle_ramp(t, settings.settle_s)
    rate = fs * settings.speed
    n_out = int(round(t.size * settings.sample_rate / rate))
    return to_audio_rate(x, rate, settings.sample_rate, n_out), cut


# ------------------------------------------------------------------------ the stage


class _Steps:
    def __init__(self, total, progress):
        self.done, self.total, self.progress = 0, total, progress

    def step(self, k=1):
        self.done += k
        if self.progress is not None:
            self.progress(min(self.done, self.total), self.total)


def run_render(run_dir, *, scene=None, progress=None):
    """Render the analyzed run in ``run_dir`` to WAV files and ``audio.json``.

    Parameters
    ----------
    run_dir : path-like
        Folder with the simulate and analyze outputs; the files are written there.
    scene : pipeline.scene.Scene, optional
        The scene whose ``audio`` settings to use (default: the one in run.json); its
        simulation and analysis settings must match the run's and the analysis'.
    progress : callable, optional
        ``progress(done, total)`` after each step (a mode synthesized, a file written,
        a file measured).

    Returns
    -------
    dict
        The content of ``audio.json``.
    """
    started = time.perf_counter()
    run_dir = Path(run_dir)
    signals, record = load_run(run_dir)
    scene_obj = current_scene(record, scene, run_dir=run_dir)
    scene = scene_obj.to_dict()
    settings = audio_settings(scene.get("audio"))
    summary, tracks = _load_analysis(run_dir, record, scene_obj)
    out_dir = prepare_output_dir(run_dir)
    fs = float(record["fs_hz"])
    n_sim = int(np.asarray(signals["t"]).size)
    sim_duration = n_sim / fs
    sr = settings.sample_rate
    forced = _forced_track(tracks)
    natural = summary.get("natural") or {}
    natural_hz = natural.get("slip_hz") or natural.get("hz")  # where the rolling disk's w1 rings

    skipped, plans = {}, []
    for kind in settings.kinds:
        if kind == "pitch" and forced is None:
            skipped[kind] = "the analysis has no forced-frequency track (analysis 'forced' not run or no frames)"
        else:
            plans.append(kind)
    modes, plate_info = plate_modes(scene["disk"], natural_hz, settings.modes)

    factor = None
    if "pitch" in plans:
        factor = settings.transpose or default_transpose(float(np.median(forced[1])))
        lo, hi = factor * float(np.min(forced[1])), factor * float(np.max(forced[1]))
        if hi >= 0.45 * sr:
            raise SceneError("audio.transpose", f"factor {factor:g} puts the fundamental at {hi:.0f} Hz, "
                             f"above 0.45 x the sample rate", f"give a factor below {0.45 * sr / hi * factor:.3g}")
        if lo < HEARING_LOW_HZ:
            raise SceneError("audio.transpose", f"factor {factor:g} puts the fundamental at {lo:.3g} Hz, "
                             f"below hearing ({HEARING_LOW_HZ:g} Hz)",
                             f"give a factor of at least {HEARING_LOW_HZ / lo * factor:.3g}")
    if "audification" in plans and sim_duration / settings.speed < MIN_DURATION_S:
        raise SceneError("audio.speed", f"speed {settings.speed:g} makes a {sim_duration / settings.speed:.3g} s "
                         f"file (under {MIN_DURATION_S:g} s)",
                         f"give a speed of at most {sim_duration / MIN_DURATION_S:.3g}")

    # audio.json is the completion mark: remove it before anything else changes.
    (out_dir / AUDIO).unlink(missing_ok=True)
    prepare_output_dir(out_dir / AUDIO_DIR)
    for kind in KINDS:
        if kind not in plans:
            (out_dir / FILENAMES[kind]).unlink(missing_ok=True)

    kept = sum(m["hz"] < 0.45 * sr for m in modes)
    total = sum({"physical": kept + 2, "pitch": 2, "audification": 2}[k] for k in plans)
    steps = _Steps(total, progress)
    entries = []
    for kind in plans:
        path = out_dir / FILENAMES[kind]
        entry = {"path": FILENAMES[kind], "kind": kind}
        if kind == "physical":
            y, extra = render_physical(signals, fs, settings, modes,
                                       progress=lambda k, n: steps.step())
            entry.update(factor=1.0, time_base="simulated time (real time)",
                         mapping="none (factor 1): free-plate modes driven by Fz - mean(Fz), real time; the "
                                 "forced frequency sets the rhythm, the modes the pitch and timbre",
                         modes_hz=[m["hz"] for m in modes if m["hz"] < 0.45 * sr], **extra)
            if forced is not None:
                grid = _intended_grid(y.size / sr, forced[0])
                entry.update(intended_t=grid, intended_hz=_held(*forced)(grid),
                             intended_meaning="rhythm: the forced frequency (no pitch mapping); "
                                              "the pitch is the plate's modes")
        elif kind == "pitch":
            y, grid, hz = render_pitch(forced, tracks, sim_duration, settings, factor)
            entry.update(factor=factor, time_base="simulated time (no time stretch)",
                         mapping=f"transposition x{factor:g}: fundamental = {factor:g} x f_forced(t), "
                                 f"{np.log2(factor):.3g} octaves up, real time",
                         factor_rule=("audio.transpose" if settings.transpose else
                                      f"default: smallest power of two putting the median forced frequency "
                                      f"at or above {PITCH_TARGET_HZ:g} Hz"),
                         harmonics=HARMONICS, loudness=settings.loudness,
                         intended_t=grid, intended_hz=hz, intended_meaning="fundamental = factor x f_forced")
        else:
            y, cut = render_audification(signals, fs, forced, settings)
            entry.update(factor=settings.speed, time_base=f"simulated time / {settings.speed:g}",
                         mapping=f"speed x{settings.speed:g}: w1 minus its sag played {settings.speed:g} times "
                                 f"faster (every frequency x{settings.speed:g}, duration / {settings.speed:g})",
                         sag_highpass_hz=cut)
            if forced is not None:
                grid = _intended_grid(y.size / sr, forced[0], settings.speed)
                entry.update(intended_t=grid, intended_hz=settings.speed * _held(*forced)(grid * settings.speed),
                             intended_meaning="forced component of w1 = speed x f_forced(speed x t)")
        y = finish(y, sr)
        entry.update(write_wav(path, y, sr, settings.format), peak_dbfs=PEAK_DBFS, fade_s=FADE_S)
        steps.step()
        if kind == "physical":
            entry.update(_physical_measures(y, sr, forced, settings.settle_s))
        elif kind == "pitch":
            entry["check"] = audio_check.pitch_check(path, entry["intended_t"], entry["intended_hz"])
            entry["check_tracker"] = audio_check.track_check(path, entry["intended_t"], entry["intended_hz"])
        elif "intended_hz" in entry:
            entry["check"] = audio_check.track_check(path, entry["intended_t"], entry["intended_hz"])
        steps.step()
        entries.append(entry)

    result = {
        "scene": scene_obj.name, "input_digest": render_digest(scene_obj, summary), "version": package_version(),
        "settings": settings.to_dict(),
        "files": entries, "skipped": skipped,
        "plate": {**plate_info, "loss_factor": settings.loss_factor,
                  "decay_rate_rule": "sigma = loss_factor x omega / 2",
                  "drive": "point force at the rim (r = R), velocity observed there", "modes": modes},
        "render_s": time.perf_counter() - started,
        "units": {"sample_rate": "Hz", "duration_s": "s", "intended_t": "s", "intended_hz": "Hz",
                  "spectral_centroid_hz": "Hz", "hz": "Hz", "plate_hz": "Hz", "weight_per_kg": "1/kg",
                  "peak_velocity_m_s": "m/s (peak drive-point velocity, before normalisation to -1 dBFS)"},
    }
    write_json(out_dir / AUDIO, result)
    return result


def _physical_measures(y, sr, forced, settle_s):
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
        f_of = _held(*forced)
        ref = np.array([np.median(f_of(np.linspace(c - 1.5, c + 1.5, 31))) for c in t])
        ratio = hz / ref
        out.update(forced_hz=ref, ratio_to_forced=ratio, ratio_to_forced_median=float(np.median(ratio)))
    return {**centroid, "rhythm": out}
