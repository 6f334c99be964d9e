"""The stress study's HTML page: its key numbers and figures."""
import html

from ..io import atomic_path


FIGURES = {
    "friction_law.png": "Friction-law convergence",
    "tolerance.png": "Tolerance convergence",
    "long_run.png": "Long run: energy drift and constraint residuals",
    "end_of_motion.png": "End of motion",
    "stiffness.png": "Stiffness: cost and accuracy per model",
    "fuzz.png": "Fuzz outcomes",
}


def write_index(summary, path):
    """A small HTML page: the key numbers and the figures."""
    fz = summary["fuzz"]
    lines = [
        ("fuzz", f"{fz['scenes']} scenes: {fz['finished']} finished, stopped {fz['stopped']}, {fz['rejected']} "
                 f"rejected, {fz['crashes']} crashes, {fz['nonfinite']} non-finite; worst energy closure "
                 f"{fz['worst_energy_closure']}"),
        ("friction law converged width", str(summary["friction_law_converged_width"])),
        ("tolerance order", str(summary["tolerance_order"])),
        ("long run", f"{summary['long_run']['t_end']:g} s: energy drift {summary['long_run']['energy_drift']:.3g}, "
                     f"max constraint residual {summary['long_run']['max_constraint_residual']:.3g}"),
        ("end of motion", "; ".join(f"{r['scene']} (theta_min {r['theta_min_deg']:g}): {r['stop_reason']} at "
                                    f"{r['t_stop']:.3f} s" for r in summary["end_of_motion"]["rows"])),
        ("stiffness hand-over (theta, phi', Fz)", str(summary["stiffness"]["handover"])),
        ("stiffness hand-over (theta, phi')", str(summary["stiffness"]["handover_motion"])),
        ("fuzz: analysis stage", f"{fz['analysis_crashes']} crashes of measure(); {fz['empty_trajectories']} "
                                 f"trajectories with no sample"),
        ("hostile input", f"{summary['hostile']['cases']} cases thrown at the command line: "
                          + ", ".join(f"{n} {k}" for k, n in sorted(summary["hostile"]["outcomes"].items()))
                          + f"; {summary['hostile']['as_expected']} as expected"
                          + (f" (not: {', '.join(summary['hostile']['unexpected'])})" if summary["hostile"]["unexpected"]
                             else "")),
        ("run time", f"{summary['run_s']:.1f} s"),
    ]
    rows = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in lines)
    figs = "\n".join(f'<h2>{html.escape(title)}</h2>\n<img src="{name}" alt="{html.escape(title)}">'
                     for name, title in FIGURES.items())
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>euler-disk stress</title>
<style>body{{font-family:sans-serif;max-width:1200px;margin:1em auto}} th{{text-align:left;padding-right:1em;
vertical-align:top}} img{{max-width:100%}}</style></head>
<body><h1>euler-disk stress report{' (quick)' if summary['quick'] else ''}</h1>
<table>{rows}</table>
<p>All numbers: <a href="summary.json">summary.json</a>.</p>
{figs}
</body></html>
"""
    with atomic_path(path) as tmp:
        tmp.write_text(page)
