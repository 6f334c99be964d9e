"""Stiffness: cost and accuracy of each fidelity level as Young's modulus is swept, and where each
hands over.
"""
import numpy as np

from ... import physics
from ...physics.friction import DEFAULT_WIDTH as DEFAULT_SIGN_WIDTH
from ...simulation import simulate
from .scenes import finite_run, variant_scene, rel_distance, say_to


FULL_E = (1e8, 3e8, 1e9, 3e9, 1e10, 3e10, 1e11, 193e9, 3e11, 1e12)

QUICK_E = (1e9, 1e11)


MODELS = ("flexible", "quasistatic", "rigid")

STIFFNESS_WIDTHS = (DEFAULT_SIGN_WIDTH, 0.1)   # the default sharp law, and a smooth one


HANDOVER_ERROR = 1e-3


def stiffness_section(*, quick=False, progress=None, repeats=None, widths=STIFFNESS_WIDTHS):
    """Cost and accuracy of each fidelity level as the disk stiffens, for each friction width."""
    say = say_to(progress)
    values = QUICK_E if quick else FULL_E
    t_end, fs = (1.0, 500.0) if quick else (4.0, 500.0)
    repeats = repeats or (1 if quick else 3)
    rows = []
    for width in widths:
        for E in values:
            flexible = None
            for model in MODELS:
                scene = variant_scene(t_end=t_end, model=model, disk={"E": E}, friction={"width": width},
                                    solver={"fs": fs, "max_steps": 5_000_000})
                times = []
                for _ in range(repeats):
                    traj = simulate(scene)
                    times.append(traj.stats["run_s"])
                if model == "flexible":
                    flexible = traj
                dist = rel_distance(traj.signals, flexible.signals, ("theta", "phidot", "Fz"))
                late = rel_distance(traj.signals, flexible.signals, ("Fz", "w1"), start=0.5 * t_end)
                dist["Fz_late"], dist["w1_late"] = late["Fz"], late["w1"]
                row = {"E": E, "width": width, "natural_hz": physics.rolling_bending_hz(scene.disk),
                       "model": model, "steps": traj.stats["steps"],
                       "rhs_evaluations": traj.stats["rhs_evaluations"], "run_s": float(np.median(times)),
                       "stop_reason": traj.stop_reason, "t_stop": traj.t_stop, "distance": dist,
                       "error": max(dist["theta"], dist["phidot"], dist["Fz_late"]),
                       "error_motion": max(dist["theta"], dist["phidot"]), "finite": finite_run(traj)}
                rows.append(row)
                say(f"stiffness: width {width:g}, E {E:.3g} Pa, {model}: {row['steps']} steps, "
                    f"{row['run_s']:.3f} s, error vs flexible {row['error']:.2e}")
    paper = [r for r in rows if r["width"] == widths[0]]
    out = {"t_end": t_end, "fs": fs, "repeats": repeats, "widths": list(widths), "rows": rows,
           "handover": handover(paper), "handover_motion": handover(paper, key="error_motion"),
           "error_definition": "error: max of theta, phi' (whole run) and Fz over t >= t_end/2, relative to the "
                               "flexible run's peak; error_motion: theta and phi' only",
           "handover_rule": f"smallest E from which on the model's error < {HANDOVER_ERROR:g} and its RHS "
                            f"evaluations < the flexible model's (at that E and every larger E of the grid); "
                            f"handover and handover_motion at the paper's friction width {widths[0]:g}"}
    for width in widths[1:]:
        out[f"handover_width_{width:g}"] = handover([r for r in rows if r["width"] == width])
    return out


def handover(rows, level=HANDOVER_ERROR, key="error"):
    """{model: {"E": E or None, ...}}: from which E on each cheaper model can take over."""
    out = {}
    by_E = {}
    for r in rows:
        by_E.setdefault(r["E"], {})[r["model"]] = r
    values = sorted(by_E)
    for model in MODELS[1:]:
        good = []
        for E in values:
            r, f = by_E[E].get(model), by_E[E].get("flexible")
            good.append(bool(r and f and r[key] < level and r["rhs_evaluations"] < f["rhs_evaluations"]))
        chosen = None
        for i, E in enumerate(values):
            if all(good[i:]):
                chosen = E
                break
        entry = {"E": chosen}
        if chosen is not None:
            r, f = by_E[chosen][model], by_E[chosen]["flexible"]
            entry.update(error=r[key], rhs_ratio=r["rhs_evaluations"] / f["rhs_evaluations"],
                         time_ratio=r["run_s"] / f["run_s"] if f["run_s"] > 0 else None,
                         natural_hz=f["natural_hz"])
        else:
            worst = max((by_E[E][model][key] for E in values if model in by_E[E]), default=None)
            best = min((by_E[E][model][key] for E in values if model in by_E[E]), default=None)
            entry.update(smallest_error=best, largest_error=worst)
        out[model] = entry
    return out
