"""Tolerance convergence: the error against a tight reference as ``solver.rtol`` is swept."""
import numpy as np

from ...simulation import simulate
from .scenes import variant_scene, rel_distance, say_to


TOLERANCE_SIGNALS = ("theta", "phidot", "w1", "Fz")

FULL_RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)


QUICK_RTOLS = (1e-5, 1e-8)

REF_RTOL = 1e-13


def tolerance_section(*, quick=False, progress=None):
    """Error against a rtol 1e-13 reference as rtol is swept, and the observed order."""
    say = say_to(progress)
    rtols = QUICK_RTOLS if quick else FULL_RTOLS
    t_end = 2.0 if quick else 8.0
    make = lambda rtol: variant_scene(t_end=t_end, friction={"width": 0.1}, solver={"rtol": rtol})
    ref = simulate(make(REF_RTOL))
    rows = []
    for rtol in rtols:
        traj = simulate(make(rtol))
        per = rel_distance(traj.signals, ref.signals, TOLERANCE_SIGNALS)
        rows.append({"rtol": rtol, "error": max(per.values()), "per_signal": per, "steps": traj.stats["steps"],
                     "rhs_evaluations": traj.stats["rhs_evaluations"], "run_s": traj.stats["run_s"]})
        say(f"tolerance: rtol {rtol:g}: error {rows[-1]['error']:.2e}, {traj.stats['steps']} steps")
    used = [r for r in rows if r["rtol"] >= 100 * REF_RTOL and r["error"] > 0]
    order = None
    if len(used) >= 2:
        order = float(np.polyfit(np.log10([r["rtol"] for r in used]), np.log10([r["error"] for r in used]), 1)[0])
    return {"t_end": t_end, "friction_width": 0.1, "reference": {"rtol": REF_RTOL, "steps": ref.stats["steps"]},
            "signals": list(TOLERANCE_SIGNALS), "rows": rows, "order": order,
            "order_fit_rtols": [r["rtol"] for r in used]}
