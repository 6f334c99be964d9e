"""Friction-law convergence: the answer as the width of the sgn() regularisation shrinks."""
from ...simulation import simulate
from .scenes import variant_scene, rel_distance, say_to
from .tolerance import REF_RTOL


FRICTION_SIGNALS = ("theta", "phidot", "Fz")

CONVERGENCE_LEVELS = (1e-3, 1e-6)


FULL_WIDTHS = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)

QUICK_WIDTHS = (1e-1, 1e-2, 1e-3)


def friction_law_section(*, quick=False, progress=None):
    """Convergence of theta, phi', Fz as the sgn() width shrinks (see the module docstring)."""
    say = say_to(progress)
    widths = QUICK_WIDTHS if quick else FULL_WIDTHS
    t_end = 4.0 if quick else 16.0
    limit = simulate(variant_scene(t_end=t_end, friction={"sign": "exact"}, solver={"rtol": REF_RTOL}))
    rows, previous = [], None
    for width in widths:
        scene = variant_scene(t_end=t_end, friction={"width": width})
        traj = simulate(scene)
        row = {"width": width, "max_rel_change": None, "per_signal": None, "steps": traj.stats["steps"],
               "rhs_evaluations": traj.stats["rhs_evaluations"], "implicit_steps": traj.stats["implicit_steps"],
               "run_s": traj.stats["run_s"], "stop_reason": traj.stop_reason, "t_stop": traj.t_stop,
               "to_exact": rel_distance(traj.signals, limit.signals, FRICTION_SIGNALS)}
        if previous is not None:
            per = rel_distance(previous.signals, traj.signals, FRICTION_SIGNALS)
            row["per_signal"] = per
            row["max_rel_change"] = max(per.values())
        rows.append(row)
        previous = traj
        say(f"friction law: width {width:g} rad/s: {row['steps']} steps, {row['run_s']:.2f} s, change "
            f"{'-' if row['max_rel_change'] is None else format(row['max_rel_change'], '.2e')}, theta from the "
            f"exact law {row['to_exact']['theta']:.1e}")
    exact = {"rtol": REF_RTOL, "steps": limit.stats["steps"], "run_s": limit.stats["run_s"],
             "friction_segments": limit.stats["friction_segments"], "stop_reason": limit.stop_reason,
             "t_stop": limit.t_stop}
    return {"t_end": t_end, "signals": list(FRICTION_SIGNALS), "rows": rows,
            "converged_width": converged_widths(rows), "exact": exact}


def converged_widths(rows, levels=CONVERGENCE_LEVELS):
    """{"1e-3": w, ...}: the largest width from which every further refinement changes < level."""
    out = {}
    changes = [r["max_rel_change"] for r in rows]
    for level in levels:
        found = None
        for i in range(len(rows) - 1):
            later = changes[i + 1:]
            if later and all(c is not None and c < level for c in later):
                found = rows[i]["width"]
                break
        out[f"{level:.0e}".replace("e-0", "e-")] = found
    return out
