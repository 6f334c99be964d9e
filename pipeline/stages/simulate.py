"""The simulate stage: scene -> ``trajectory.npz`` + ``run.json``."""
import numpy as np

from ..io import folder_lock, write_json, write_npz
from ..simulation import check_working_memory, simulate, stored_signals
from .common import RUN, TRAJECTORY, package_version, prepare_output_dir, simulation_digest, vouch


def run_simulate(scene, out_dir, *, fs=None, progress=None):
    """Simulate ``scene`` and write its trajectory and run record into ``out_dir``.

    Parameters
    ----------
    scene : pipeline.scene.Scene
        A validated scene.
    out_dir : path-like
        Output folder; created if missing. Existing outputs are replaced only once the
        new ones are complete.
    fs : float, optional
        Output sample rate, Hz (default: chosen from the scene).
    progress : callable, optional
        ``progress(t, t_end)``, called between chunks of compiled steps.

    Returns
    -------
    dict
        The run record written to ``run.json``.
    """
    check_working_memory(scene, fs)  # before the folder is made: a refused run leaves nothing
    out_dir = prepare_output_dir(out_dir)
    with folder_lock(out_dir):  # no other run writes the folder until this one's pair is whole
        traj = simulate(scene, fs=fs, progress=progress)
        record = {
            "scene": scene.to_dict(),
            "input_digest": simulation_digest(scene, fs),
            "fs_hz": traj.fs,
            "n_samples": int(traj.signals["t"].size),
            "model": traj.model,
            "stop_reason": traj.stop_reason,
            "t_stop_s": traj.t_stop,
            "solver": traj.stats,
            "checks": traj.checks,
            "contact": traj.contact,
            "units": {"t": "s", "x1": "m", "y1": "m", "z1": "m", "phi": "rad", "theta": "rad", "psi": "rad",
                      "w1": "m", "phidot": "rad/s", "thetadot": "rad/s", "psidot": "rad/s", "w1dot": "m/s",
                      "Fx": "N", "Fy": "N", "Fz": "N", "energy": "J", "dissipated": "J", "slip_x": "m/s",
                      "slip_y": "m/s"},
            "version": package_version(),
        }
        # run.json, the completion mark, is written last and vouches for the trajectory by its digest:
        # a run that fails or is killed in between leaves the previous pair, or a trajectory the
        # previous mark does not vouch for (which the next stage refuses), never a new mark.
        arrays = {name: stored(traj.signals[name], scene.solver.precision if name != "t" else "float64")
                  for name in stored_signals(scene)}
        record["stored"] = {name: str(values.dtype) for name, values in arrays.items()}
        write_npz(out_dir / TRAJECTORY, arrays)
        record = vouch(record, out_dir, TRAJECTORY)
        write_json(out_dir / RUN, record)
    return record


def stored(values, precision):
    """``values`` as ``precision`` stores them, or as float64 where float32 would overflow a finite value."""
    with np.errstate(over="ignore"):
        narrow = values.astype(precision, copy=False)
    if narrow.dtype != values.dtype and np.any(np.isfinite(values) & ~np.isfinite(narrow)):
        return values
    return narrow
