"""One figure per section of the stress study."""
import math

import numpy as np

from ...io import write_png
from .friction_law import CONVERGENCE_LEVELS
from .fuzz import ENERGY_CLOSURE_TOL
from .stiffness import HANDOVER_ERROR, MODELS
from .tolerance import REF_RTOL


def new_figure(*args, figsize, **kwargs):
    """A figure and its axes, apart from pyplot's global state (no backend chosen, nothing to close)."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def save_figure(fig, path):
    fig.tight_layout()
    write_png(fig, path, dpi=100)


def plot_friction(section, path):
    fig, ax = new_figure(figsize=(6.4, 4.4))
    rows = [r for r in section["rows"] if r["per_signal"]]
    for i, name in enumerate(section["signals"]):
        color = f"C{i}"
        ax.loglog([r["width"] for r in rows], [max(r["per_signal"][name], 1e-17) for r in rows], "o-",
                  color=color, label=f"{name}: change from the previous width")
        ax.loglog([r["width"] for r in section["rows"]], [max(r["to_exact"][name], 1e-17) for r in section["rows"]],
                  "s--", color=color, ms=3, lw=0.9, label=f"{name}: distance to the exact law")
    for level in CONVERGENCE_LEVELS:
        ax.axhline(level, color="0.6", ls=":", lw=0.8)
    ax.invert_xaxis()
    ax.set_xlabel("sgn() width (rad/s)")
    ax.set_ylabel("max |a - b| / max |b|")
    ax.set_title(f"Friction law convergence (pseudosteady, {section['t_end']:g} s)")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7)
    save_figure(fig, path)


def plot_tolerance(section, path):
    fig, ax = new_figure(figsize=(6.4, 4.4))
    rows = section["rows"]
    ax.loglog([r["rtol"] for r in rows], [r["error"] for r in rows], "ko-", lw=2, label="max over signals")
    for name in section["signals"]:
        ax.loglog([r["rtol"] for r in rows], [max(r["per_signal"][name], 1e-17) for r in rows], ".--", lw=0.8,
                  label=name)
    order = section["order"]
    ax.set_xlabel("solver.rtol")
    ax.set_ylabel(f"error vs rtol {REF_RTOL:g} reference")
    ax.set_title(f"Tolerance convergence (width 0.1, {section['t_end']:g} s): order "
                 f"{'n/a' if order is None else format(order, '.2f')}")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, path)


def plot_long_run(section, path):
    fig, ax = new_figure(2, 1, figsize=(7, 6), sharex=True)
    ser = section["series"]
    ax[0].semilogy(ser["t"], np.maximum(ser["energy_drift"], 1e-18), "k-")
    ax[0].set_ylabel("|E - E0| / E0 (window max)")
    ax[0].set_title(f"Conservative scene, {section['t_end']:g} s: drift {section['energy_drift']:.2e}")
    ax[1].semilogy(ser["t"], np.maximum(ser["holonomic_residual"], 1e-18), label="holonomic (Eq. 8)")
    ax[1].semilogy(ser["t"], np.maximum(ser["rolling_residual"], 1e-18), label="rolling (Eqs. 9-10)")
    ax[1].set_ylabel("constraint residual (window max)")
    ax[1].set_xlabel("t (s)")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    save_figure(fig, path)


def plot_end_of_motion(section, path):
    fig, ax = new_figure(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [1.3, 1]})
    longest = {}
    for r in section["rows"]:          # the runs of a scene agree until each stops: draw the longest
        if r["scene"] not in longest or r["t_stop"] > longest[r["scene"]]["t_stop"]:
            longest[r["scene"]] = r
    colors = dict(zip(longest, ("tab:blue", "tab:orange", "tab:green", "tab:red")))
    for name, r in longest.items():
        t, th = r["_curve"]
        ax[0].semilogy(t, np.maximum(th, 1e-6), lw=1, color=colors[name], label=name)
    markers = {}
    for r in section["rows"]:
        m = markers.setdefault(r["stop_reason"], "oxs^v"[len(markers) % 5])
        ax[0].semilogy([r["t_stop"]], [max(r["theta_deg_last"], 1e-6)], m, color=colors[r["scene"]], ms=7,
                       mfc="none", label=f"stop: {r['stop_reason']}"
                       if f"stop: {r['stop_reason']}" not in ax[0].get_legend_handles_labels()[1] else None)
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("theta (deg)")
    ax[0].set_title("Approach to the end of motion")
    ax[0].grid(True, alpha=0.3)
    ax[0].legend(fontsize=7)
    ax[1].axis("off")
    cells = [[r["scene"], f"{r['theta_min_deg']:g}", r["stop_reason"], f"{r['t_stop']:.3f}",
              f"{r['theta_deg_last']:.2g}", f"{r['phidot_last']:.4g}", str(r["steps"]), "yes" if r["finite"] else "NO"]
             for r in section["rows"]]
    table = ax[1].table(cellText=cells, colLabels=["scene", "theta_min", "stop", "t_stop (s)", "theta (deg)",
                                                   "phi' (rad/s)", "steps", "finite"], loc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(7)
    table.scale(1, 1.3)
    save_figure(fig, path)


def plot_stiffness(section, path):
    fig, ax = new_figure(1, 3, figsize=(15, 4.6))
    paper_width = section["widths"][0]
    for model in MODELS:
        rows = [r for r in section["rows"] if r["model"] == model and r["width"] == paper_width]
        E = [r["E"] for r in rows]
        ax[0].loglog(E, [r["rhs_evaluations"] for r in rows], "o-", label=model)
        ax[1].loglog(E, [max(r["run_s"], 1e-5) for r in rows], "o-", label=model)
    styles = {"theta": "o-", "phidot": "s-", "Fz_late": "^-"}
    for width, ls in zip(section["widths"], ("-", "--")):
        rows = [r for r in section["rows"] if r["model"] == "rigid" and r["width"] == width]
        for name, style in styles.items():
            ax[2].loglog([r["E"] for r in rows], [max(r["distance"][name], 1e-17) for r in rows], style[:1] + ls,
                         ms=4, label=f"rigid {name}, width {width:g}")
    ax[2].axhline(HANDOVER_ERROR, color="0.6", ls=":")
    ax[0].set_ylabel(f"RHS evaluations (width {paper_width:g})")
    ax[1].set_ylabel(f"run time (s, median; width {paper_width:g})")
    ax[2].set_ylabel("rigid (= quasistatic) vs flexible")
    for a in ax:
        a.set_xlabel("E (Pa)")
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    ho, hm = section["handover"], section["handover_motion"]
    show = lambda E: "none in the grid" if E is None else f"{E:.3g} Pa"
    fig.suptitle(f"Stiffness ({section['t_end']:g} s, fs {section['fs']:g}), friction width {paper_width:g}: "
                 f"hand-over to rigid at E = {show(ho['rigid']['E'])} (theta, phi', Fz), {show(hm['rigid']['E'])} "
                 f"(theta, phi' only)", fontsize=10)
    save_figure(fig, path)


def plot_fuzz(summary, records, path):
    fig, ax = new_figure(1, 2, figsize=(12, 4.4))
    labels = ["finished"] + [f"stopped: {k}" for k in sorted(summary["stopped"])] + ["rejected", "crashes", "nonfinite"]
    counts = ([summary["finished"]] + [summary["stopped"][k] for k in sorted(summary["stopped"])]
              + [summary["rejected"], summary["crashes"], summary["nonfinite"]])
    colors = ["tab:green"] + ["tab:blue"] * len(summary["stopped"]) + ["0.6", "tab:red", "tab:red"]
    ax[0].bar(range(len(labels)), counts, color=colors)
    ax[0].set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=8)
    for i, c in enumerate(counts):
        ax[0].text(i, c, str(c), ha="center", va="bottom", fontsize=8)
    ax[0].set_title(f"Fuzz outcomes ({summary['scenes']} scenes)")
    closures = [r["energy_closure"] for r in records if r.get("energy_closure") is not None]
    closures = np.log10(np.maximum(np.array(closures, dtype=float), 1e-17)) if closures else np.array([])
    if closures.size:
        ax[1].hist(closures, bins=30, color="tab:blue")
    ax[1].axvline(math.log10(ENERGY_CLOSURE_TOL), color="tab:red", ls=":")
    ax[1].set_xlabel("log10 energy-budget closure max |E + W - E0| / E0")
    ax[1].set_ylabel("scenes")
    worst = summary["worst_energy_closure"]
    ax[1].set_title(f"energy budget: worst {'n/a' if worst is None else format(worst, '.2e')} "
                    f"(dotted: {ENERGY_CLOSURE_TOL:g})")
    save_figure(fig, path)
