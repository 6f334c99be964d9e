"""The long conservative run: energy drift and constraint residuals over time."""
import numpy as np

from ... import physics
from ...simulation import budget_checks, simulate
from .scenes import finite_run, variant_scene, say_to


def long_run_section(*, quick=False, progress=None, windows=200):
    """Conservative scene: energy drift and constraint residuals, overall and over time."""
    say = say_to(progress)
    t_end = 5.0 if quick else 100.0
    scene = variant_scene("conservative", t_end=t_end)
    traj = simulate(scene)
    s = traj.signals
    energy = s["energy"]
    drift = np.abs(energy - energy[0]) / abs(energy[0])
    p = physics.parameter_vector(scene)
    edges = np.linspace(0, len(energy), min(windows, len(energy)) + 1).astype(int)
    t_mid, holo, roll, drift_w = [], [], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        if b <= a:
            continue
        chunk = {k: v[a:b] for k, v in s.items()}
        c = budget_checks(chunk, p)
        t_mid.append(float(s["t"][(a + b - 1) // 2]))
        holo.append(c["holonomic_residual"])
        roll.append(c["rolling_residual"])
        drift_w.append(float(np.max(drift[a:b])))
    residual = max(traj.checks["holonomic_residual"], traj.checks["rolling_residual"])
    out = {"t_end": t_end, "t_stop": traj.t_stop, "stop_reason": traj.stop_reason,
           "energy_drift": float(np.max(drift)), "energy_drift_end": float(drift[-1]),
           "max_constraint_residual": residual, "checks": dict(traj.checks),
           "steps": traj.stats["steps"], "run_s": traj.stats["run_s"], "finite": finite_run(traj),
           "series": {"t": t_mid, "energy_drift": drift_w, "holonomic_residual": holo, "rolling_residual": roll}}
    say(f"long run: {t_end:g} s conservative: drift {out['energy_drift']:.2e}, residual {residual:.2e}, "
        f"{traj.stats['steps']} steps, {traj.stats['run_s']:.2f} s")
    return out
