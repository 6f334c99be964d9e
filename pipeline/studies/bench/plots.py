"""The work-precision figure."""
from ...io import write_png
from .plan import OURS, OURS_EXPLICIT
from .scoring import TARGETS


def plot(result, path):
    """Work-precision diagram: error vs time (top) and vs RHS evaluations (bottom), per scene."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    names = list(result["scenes"])
    fig = Figure(figsize=(5.2 * len(names), 8.5))
    axes = fig.subplots(2, len(names), squeeze=False)
    styles = {OURS: ("k", "o", "ours (numba DOP853 + Rodas5P, auto)"),
              OURS_EXPLICIT: ("0.55", "o", "ours, DOP853 only"), "RK45": ("tab:blue", "s", "scipy RK45"),
              "DOP853": ("tab:orange", "^", "scipy DOP853"), "Radau": ("tab:green", "v", "scipy Radau"),
              "LSODA": ("tab:red", "D", "scipy LSODA"),
              "numbalsoda_LSODA": ("tab:purple", "D", "numbalsoda LSODA (compiled)"),
              "numbalsoda_DOP853": ("tab:brown", "^", "numbalsoda DOP853 (compiled)")}
    for col, name in enumerate(names):
        rec = result["scenes"][name]
        for row, (key, label) in enumerate((("seconds", "wall time (s, median)"), ("rhs_evals", "RHS evaluations"))):
            ax = axes[row][col]
            for m, data in rec["methods"].items():
                pts = [(r[key], r["error"]) for r in data["rows"] if r["valid"] and r["error"] and r[key]]
                if not pts:
                    continue
                color, marker, text = styles.get(m, ("gray", "x", m))
                ax.loglog([p[0] for p in pts], [p[1] for p in pts], color=color, marker=marker, ms=4,
                          lw=2.0 if m == OURS else 1.2, label=text)
            for target in TARGETS:
                ax.axhline(target, color="0.8", lw=0.8, ls=":")
            est = rec["reference"].get("error_estimate")
            if est and est > 0:
                ax.axhspan(ax.get_ylim()[0], est, color="0.92", zorder=0)
                ax.axhline(est, color="0.6", lw=0.8, ls="--")
            ax.set_xlabel(label)
            ax.set_ylabel("max rel. error (theta, phi', w1, Fz)")
            ax.grid(True, which="major", alpha=0.3)
            ax.xaxis.set_minor_formatter(NullFormatter())
            if row == 0:
                text = {peer: ", ".join(f"{k}: {'-' if v is None else f'{v:.1f}x'}"
                                        for k, v in rec.get(f"speedup_vs_{peer}", {}).items())
                        for peer in ("scipy", "compiled")}
                ax.set_title(f"{name} (t_stop {rec['t_stop_s']:.2f} s)\nspeedup vs fastest scipy: {text['scipy']}"
                             f"\nvs fastest compiled peer: {text['compiled'] or 'not run'}", fontsize=9)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9, frameon=False)
    fig.suptitle("Work-precision: error vs cost (shaded: below the reference's error estimate)", fontsize=10)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    write_png(fig, path, dpi=110)
