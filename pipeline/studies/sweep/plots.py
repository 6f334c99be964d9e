"""The sweep's figure: an output over the first axis."""
from __future__ import annotations

import json
import numbers

import numpy as np

from ...io import write_png


def plot_sweep(table, plan, path):
    """One output over the first swept key (one line per setting of the other grid keys); the output name."""
    from matplotlib.figure import Figure

    numeric = [o[0] for o in plan.outputs if table.numeric(o[0]) and np.isfinite(table[o[0]]).any()]
    complete = [n for n in numeric if np.isfinite(table[n]).all()]
    name = plan.plot if plan.plot is not None else (complete or numeric or [None])[0]
    fig = Figure(figsize=(7, 4.6))
    ax = fig.subplots()
    first = plan.axes[0]
    xs = [v[first] for v in plan.values]
    scalar_x = all(isinstance(x, numbers.Real) and not isinstance(x, bool) for x in xs)
    if scalar_x:
        xnum = np.array(xs, dtype=float)
        labels = None
    else:
        uniq = []
        for x in xs:
            if x not in uniq:
                uniq.append(x)
        xnum = np.array([uniq.index(x) for x in xs], dtype=float)
        labels = [json.dumps(u) if not isinstance(u, str) else u for u in uniq]
    if name is None or not table.numeric(name):
        ax.text(0.5, 0.5, "no numeric output to plot", ha="center", transform=ax.transAxes)
    else:
        y = table[name]
        if plan.kind == "grid" and len(plan.axes) > 1:
            groups = {}
            for i, v in enumerate(plan.values):
                label = ", ".join(f"{k}={_short(v[k])}" for k in plan.axes[1:])
                groups.setdefault(label, []).append(i)
            for label, idx in list(groups.items())[:12]:
                idx = sorted(idx, key=lambda i: xnum[i])
                ax.plot(xnum[idx], y[idx], "o-", label=label)
            ax.legend(fontsize=7)
        else:
            order = np.argsort(xnum, kind="stable")
            ax.plot(xnum[order], y[order], "o" if plan.kind == "random" else "o-")
        ax.set_ylabel(name)
    if scalar_x and np.all(xnum > 0) and xnum.max() / xnum.min() > 100:
        ax.set_xscale("log")
    if labels is not None:
        ax.set_xticks(range(len(labels)), labels, fontsize=8)
    ax.set_xlabel(first)
    ax.set_title(f"sweep '{plan.name}': {name} over {first} ({len(table)} scenes)", fontsize=10)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    write_png(fig, path, dpi=100)
    return name


def _short(v):
    if isinstance(v, float):
        return f"{v:g}"
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v)
