"""The render stage: an analyzed run folder -> WAV files + ``audio.json``.

``run_render(DIR)`` reads ``DIR/run.json``, ``DIR/trajectory.npz``, ``DIR/analysis.json``
and ``DIR/analysis.npz`` and writes, as the scene's ``audio:`` settings ask,
``audio/physical.wav``, ``audio/pitch.wav`` and, when listed, ``audio/audification.wav`` and
(the plate model) ``audio/modal.wav`` (what each holds: :mod:`pipeline.audio.renders`).

Every file: ``sample_rate`` 48000 (or 44100), 24-bit PCM (or 32-bit float), mean removed,
10 ms raised-cosine fades, peak-normalised to -1 dBFS. ``audio.json`` lists the files
(``path`` relative to DIR, ``kind``, ``sample_rate``, ``duration_s`` = samples / rate,
``factor``, ``intended_t``/``intended_hz`` at the file's own time base, at 100 Hz),
its ``sha256`` and what was measured on it: ``check`` (pyin pitch against the intended
track, :func:`pipeline.audio.check.pitch_check`) for pitch (and audification) files,
``spectral_centroid_hz`` and ``rhythm`` (envelope modulation) for physical files.
The files are made and measured under ``.tmp-`` names and swapped in only when all are;
``audio.json``, the completion mark that vouches for them by digest, is written last, so a
render that fails keeps the last good one.

Settings (scene ``audio:`` mapping, all optional): ``kinds``, ``sample_rate``,
``format`` (``pcm24`` | ``float``), ``transpose``, ``speed``, ``loss_factor``, ``modes``
(number of plate modes, default 12), ``loudness`` (``amplitude`` | ``constant``),
``settle_s`` (default: 1 s, at most a quarter of the run).
"""
import os
import time
from pathlib import Path

import numpy as np

from ..audio import check as audio_check
from ..audio.renders import (AUDIBLE_HZ, HARMONICS, default_transpose, forced_track, held, intended_grid,
                             physical_measures, plate_modes, render_audification, render_modal, render_physical,
                             render_pitch)
from ..audio.settings import KINDS, audio_settings, settled
from ..physics.modes import plate_members
from ..audio.wav import FADE_S, PEAK_DBFS, finish, write_wav
from ..io import folder_lock, write_json
from ..scene import SceneError
from .analyze import current_scene
from .common import (
    AUDIO, AUDIO_DIR, analysis_digest, file_digest, load_run, package_version, prepare_output_dir, read_analysis,
    render_digest,
)

FILENAMES = {kind: f"{AUDIO_DIR}/{kind}.wav" for kind in KINDS}

MIN_DURATION_S = 0.1


def _load_analysis(run_dir, record, scene):
    summary, tracks = read_analysis(run_dir, record)
    if summary.get("input_digest") != analysis_digest(scene, record):
        raise SceneError(str(run_dir), "analysis.json is stale (made from another trajectory or other "
                         "analysis settings)", f"run 'euler-disk analyze {run_dir}' again")
    return summary, tracks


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
    with folder_lock(run_dir):  # no other stage writes the folder while this one reads and writes it
        return _render(Path(run_dir), scene, progress)


def _render(run_dir, scene, progress):
    started = time.perf_counter()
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
    forced = forced_track(tracks)
    natural = summary.get("natural") or {}
    natural_hz = natural.get("slip_hz") or natural.get("hz")  # where the rolling disk's w1 rings

    skipped, plans = {}, []
    for kind in settings.kinds:
        if sim_duration < MIN_DURATION_S:
            skipped[kind] = (f"the run is {sim_duration:.3g} s long ({n_sim} samples), under {MIN_DURATION_S:g} s: "
                             "nothing to hear")
        elif kind == "pitch" and forced is None:
            skipped[kind] = "the analysis has no forced-frequency track (analysis 'forced' not run or no frames)"
        elif kind == "modal" and scene_obj.model != "plate":
            skipped[kind] = f"model {scene_obj.model} has no plate members to hear (model plate only)"
        else:
            plans.append(kind)
    modes, plate_info = plate_modes(scene["disk"], natural_hz, settings.modes)

    factor = factor_rule = None
    if "pitch" in plans:
        factor, factor_rule = ((settings.transpose, "audio.transpose") if settings.transpose
                               else default_transpose(forced[1]))
        hi = factor * float(np.max(forced[1]))
        if hi >= 0.45 * sr:
            raise SceneError("audio.transpose", f"factor {factor:g} puts the fundamental at {hi:.0f} Hz, "
                             f"above 0.45 x the sample rate", f"give a factor below {0.45 * sr / hi * factor:.3g}")
        if hi < AUDIBLE_HZ:
            raise SceneError("audio.transpose", f"factor {factor:g} keeps the fundamental below hearing "
                             f"({AUDIBLE_HZ:g} Hz; it reaches {hi:.3g} Hz)",
                             f"give a factor of at least {AUDIBLE_HZ / hi * factor:.3g}")
    if "audification" in plans and sim_duration / settings.speed < MIN_DURATION_S:
        raise SceneError("audio.speed", f"speed {settings.speed:g} makes a {sim_duration / settings.speed:.3g} s "
                         f"file (under {MIN_DURATION_S:g} s)",
                         f"give a speed of at most {sim_duration / MIN_DURATION_S:.3g}")

    if plans:
        settings = settled(settings, sim_duration)

    prepare_output_dir(out_dir / AUDIO_DIR)
    kept = sum(m["hz"] < 0.45 * sr for m in modes)
    total = sum({"physical": kept + 2, "pitch": 2, "audification": 2, "modal": 2}[k] for k in plans)
    steps = _Steps(total, progress)
    staged = {kind: out_dir / AUDIO_DIR / f".tmp-render-{kind}.wav" for kind in plans}
    try:
        members = (plate_members(scene_obj.disk, scene_obj.plate.modes, scene_obj.plate.shape)
                   if scene_obj.model == "plate" else ())
        entries = [_render_file(kind, staged[kind], signals, fs, tracks, forced, modes, settings,
                                (factor, factor_rule), sim_duration, steps,
                                members=members, mass=scene_obj.disk.mass) for kind in plans]
        result = {
            "scene": scene_obj.name, "input_digest": render_digest(scene_obj, summary),
            "trajectory_digest": summary.get("trajectory_digest"),
            "version": package_version(), "settings": settings.to_dict(), "files": entries, "skipped": skipped,
            "plate": {**plate_info, "loss_factor": settings.loss_factor,
                      "decay_rate_rule": "sigma = loss_factor x omega / 2",
                      "drive": "point force at the rim (r = R), velocity observed there", "modes": modes},
            "render_s": time.perf_counter() - started,
            "units": {"sample_rate": "Hz", "duration_s": "s", "intended_t": "s", "intended_hz": "Hz",
                      "spectral_centroid_hz": "Hz", "hz": "Hz", "plate_hz": "Hz", "weight_per_kg": "1/kg",
                      "peak_velocity_m_s": "m/s (peak drive-point velocity, before normalisation to -1 dBFS)"},
        }
        # Every file is made and measured: swap them in, then the mark that vouches for them. A
        # failure before leaves the last good render whole; one in between, WAVs its mark refuses.
        for kind, path in staged.items():
            os.replace(path, out_dir / FILENAMES[kind])
        for kind in KINDS:
            if kind not in plans:
                (out_dir / FILENAMES[kind]).unlink(missing_ok=True)
        write_json(out_dir / AUDIO, result)
    finally:
        for path in staged.values():
            path.unlink(missing_ok=True)
    return result


def _render_file(kind, path, signals, fs, tracks, forced, modes, settings, pitch_factor, sim_duration, steps, *,
                 members, mass):
    """Write the ``kind`` file of the render to ``path`` and measure it; its ``audio.json`` entry.

    ``pitch_factor``: the pitch render's ``(factor, the rule that chose it)``; ``members`` and
    ``mass`` (kg): the plate model's members and the disk's mass (the modal render's weights)."""
    sr = settings.sample_rate
    entry = {"path": FILENAMES[kind], "kind": kind}
    if kind == "physical":
        y, extra = render_physical(signals, fs, settings, modes,
                                   progress=lambda k, n: steps.step())
        entry.update(factor=1.0, time_base="simulated time (real time)",
                     mapping="none (factor 1): free-plate modes driven by Fz - mean(Fz), real time; the "
                             "forced frequency sets the rhythm, the modes the pitch and timbre",
                     modes_hz=[m["hz"] for m in modes if m["hz"] < 0.45 * sr], **extra)
        if forced is not None:
            grid = intended_grid(y.size / sr, forced[0])
            entry.update(intended_t=grid, intended_hz=held(*forced)(grid),
                         intended_meaning="rhythm: the forced frequency (no pitch mapping); "
                                          "the pitch is the plate's modes")
    elif kind == "pitch":
        factor, factor_rule = pitch_factor
        y, grid, hz = render_pitch(forced, tracks, sim_duration, settings, factor)
        entry.update(factor=factor, time_base="simulated time (no time stretch)",
                     mapping=f"transposition x{factor:g}: fundamental = {factor:g} x f_forced(t), "
                             f"{np.log2(factor):.3g} octaves up, real time",
                     factor_rule=factor_rule,
                     harmonics=HARMONICS, loudness=settings.loudness,
                     intended_t=grid, intended_hz=hz, intended_meaning="fundamental = factor x f_forced")
    elif kind == "modal":
        y, extra = render_modal(signals, fs, settings, members, mass)
        entry.update(factor=1.0, time_base="simulated time (real time)",
                     mapping="none (factor 1): the simulated modal rates, weighted, real time", **extra)
    else:
        y, cut = render_audification(signals, fs, forced, settings)
        entry.update(factor=settings.speed, time_base=f"simulated time / {settings.speed:g}",
                     mapping=f"speed x{settings.speed:g}: w1 minus its sag played {settings.speed:g} times "
                             f"faster (every frequency x{settings.speed:g}, duration / {settings.speed:g})",
                     sag_highpass_hz=cut)
        if forced is not None:
            grid = intended_grid(y.size / sr, forced[0], settings.speed)
            entry.update(intended_t=grid, intended_hz=settings.speed * held(*forced)(grid * settings.speed),
                         intended_meaning="forced component of w1 = speed x f_forced(speed x t)")
    y = finish(y, sr)
    entry.update(write_wav(path, y, sr, settings.format), peak_dbfs=PEAK_DBFS, fade_s=FADE_S)
    steps.step()
    if kind == "physical":
        entry.update(physical_measures(y, sr, forced, settings.settle_s))
    elif kind == "pitch":
        entry["check"] = audio_check.pitch_check(path, entry["intended_t"], entry["intended_hz"])
        entry["check_tracker"] = audio_check.track_check(path, entry["intended_t"], entry["intended_hz"])
    elif "intended_hz" in entry:
        entry["check"] = audio_check.track_check(path, entry["intended_t"], entry["intended_hz"])
    steps.step()
    entry["sha256"] = file_digest(path)
    return entry
