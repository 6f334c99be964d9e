"""The end of motion: the paper's scenes run on past their stop angle."""
import math
import time

import numpy as np

from ...simulation import simulate
from .scenes import finite_run, variant_scene, say_to


def _why(reason, traj, theta_min_deg):
    s = traj.signals
    last = f"theta {math.degrees(s['theta'][-1]):.3g} deg, phi' {s['phidot'][-1]:.4g} rad/s at the last sample"
    if reason == "theta_min":
        return f"theta fell to theta_min_deg = {theta_min_deg:g} at t = {traj.t_stop:.4f} s ({last})"
    if reason == "t_end":
        return f"reached t_end ({last})"
    if reason == "liftoff":
        return f"the normal force Fz fell to 0 at t = {traj.t_stop:.4f} s ({last})"
    if reason == "max_steps":
        return (f"the step cap ({traj.stats['steps']} steps) ended the run at t = {traj.t_stop:.4f} s: the "
                f"finite-time singularity (phi' grows without bound as theta -> 0) needs ever smaller steps ({last})")
    return f"{reason} at t = {traj.t_stop:.4f} s ({last})"


def end_of_motion_section(*, quick=False, progress=None):
    """Where and why the paper's scenes stop when run on past 16 s."""
    say = say_to(progress)
    t_end = 20.0 if quick else 60.0
    cases = ((1.0, 200_000),) if quick else ((1.0, 2_000_000), (0.1, 2_000_000), (0.0, 1_000_000))
    rows = []
    for variant in ("pseudosteady", "soft", "nonsteady"):
        for theta_min, max_steps in cases:
            scene = variant_scene(variant, t_end=t_end, solver={"theta_min_deg": theta_min, "max_steps": max_steps})
            tick = time.perf_counter()
            traj = simulate(scene)
            wall = time.perf_counter() - tick
            s = traj.signals
            row = {"scene": variant, "theta_min_deg": theta_min, "t_end": t_end, "max_steps": max_steps,
                   "stop_reason": traj.stop_reason, "t_stop": traj.t_stop, "n_samples": int(len(s["t"])),
                   "theta_deg_last": math.degrees(float(s["theta"][-1])), "phidot_last": float(s["phidot"][-1]),
                   "Fz_min": float(np.min(s["Fz"])), "steps": traj.stats["steps"], "run_s": traj.stats["run_s"],
                   "wall_s": wall, "finite": finite_run(traj),
                   "energy_budget_error": traj.checks["energy_budget_error"],
                   "why": _why(traj.stop_reason, traj, theta_min)}
            step = max(1, len(s["t"]) // 2000)
            row["_curve"] = (s["t"][::step].tolist(), np.degrees(s["theta"][::step]).tolist())
            rows.append(row)
            say(f"end of motion: {variant}, theta_min {theta_min:g} deg: {row['stop_reason']} at "
                f"{row['t_stop']:.3f} s ({row['steps']} steps, {wall:.1f} s)")
    return {"t_end": t_end, "rows": rows}
