"""The analyze stage: ``trajectory.npz`` + ``run.json`` -> ``analysis.json`` + ``analysis.npz``."""
import dataclasses
from pathlib import Path

import numpy as np

from ..analysis.measure import measure
from ..io import folder_lock, write_csv, write_json, write_npz
from ..model_choice import choose_model
from ..scene import SceneError, scene_from_dict
from ..schema.analyses import requested_analyses
from .common import (
    PLOT, SUMMARY, TRACKS, TRAJECTORY, analysis_digest, load_run, model_used, prepare_output_dir, stage_params, vouch,
)

#: Columns of tracks.csv (the DVC plot): frame time and the frequency tracks, s and Hz.
PLOT_COLUMNS = ("t", "f_forced", "f_forced_err", "psidot_hz", "phidot_hz", "f_wobble_pred", "f_natural",
                "f_natural_pred", "f_natural_stick_pred")


def current_scene(record, scene=None, *, run_dir):
    """The scene to analyze: ``scene`` (its analysis settings win) or the one in run.json.

    A given ``scene`` must match the run's simulation settings; otherwise the trajectory is
    stale and the error says to simulate again.
    """
    recorded = record["scene"]
    if scene is None:
        return scene_from_dict(recorded, name=recorded.get("name", Path(run_dir).name))
    if (stage_params(scene.to_dict(), "simulate") != stage_params(recorded, "simulate")
            or choose_model(scene)["used"] != model_used(record)):
        raise SceneError(str(run_dir), f"trajectory was simulated with other settings than scene '{scene.name}'",
                         f"rerun 'euler-disk simulate {scene.name} -o {run_dir}' first")
    return scene


def run_analyze(run_dir, *, scene=None, out_dir=None):
    """Measure the trajectory in ``run_dir`` and write ``analysis.json`` and ``analysis.npz``.

    Parameters
    ----------
    run_dir : path-like
        Folder with ``trajectory.npz`` and ``run.json`` from the simulate stage.
    scene : pipeline.scene.Scene, optional
        The scene whose ``analysis`` and ``mu`` settings to use (default: the one recorded
        in run.json); its simulation settings must match the run's.
    out_dir : path-like, optional
        Where to write (default: ``run_dir``).

    Returns
    -------
    dict
        The summary written to ``analysis.json``.
    """
    if out_dir is not None:
        prepare_output_dir(out_dir)  # made before it is locked
    with folder_lock(out_dir or run_dir):
        signals, record = load_run(run_dir)
        scene = current_scene(record, scene, run_dir=run_dir)
        analyses = requested_analyses(scene)
        out_dir = prepare_output_dir(out_dir or run_dir)
        ran = dataclasses.replace(scene, model=model_used(record))
        result = measure(signals, ran, record["fs_hz"], analyses=analyses, solver=record["solver"],
                         contact=record.get("contact"))
        summary = {"scene": scene.name, "input_digest": analysis_digest(scene, record),
                   "stop_reason": record["stop_reason"], "t_stop_s": record["t_stop_s"],
                   "trajectory_digest": (record.get("files") or {}).get(TRAJECTORY), **result.summary}
        # analysis.json, the completion mark, is written last and vouches for analysis.npz by its digest
        write_npz(out_dir / TRACKS, result.tracks)
        write_csv(out_dir / PLOT, {name: result.tracks[name] for name in PLOT_COLUMNS if name in result.tracks}
                  or {"t": np.zeros(0)})
        summary = vouch(summary, out_dir, TRACKS)
        write_json(out_dir / SUMMARY, summary)
    return summary
