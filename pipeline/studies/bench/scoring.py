"""Scoring: a run's error against the reference, Pareto fronts, cost at a matched error, speed-
ups.
"""
import math

import numpy as np

from .plan import OURS, SCIPY_METHODS


ERROR_SIGNALS = ("theta", "phidot", "w1", "Fz")

TARGETS = (1e-4, 1e-6, 1e-8)


#: A run must hold this fraction of the reference's samples to be scored as valid.
MIN_SPAN = 0.99


def signal_errors(signals, ref):
    """Per-signal error of ``signals`` against ``ref`` over the samples both hold.

    Returns ``(errors, n)``: ``errors[name] = max |x - x_ref| / max |x_ref|`` (the
    denominator over the reference's whole span) for :data:`ERROR_SIGNALS`, and ``n``, the
    number of samples compared.
    """
    n = min(len(signals["t"]), len(ref["t"]))
    errors = {}
    for name in ERROR_SIGNALS:
        x, x_ref = np.asarray(signals[name][:n]), np.asarray(ref[name])
        peak = float(np.max(np.abs(x_ref))) if x_ref.size else 0.0
        diff = float(np.max(np.abs(x - x_ref[:n]))) if n else math.inf
        errors[name] = diff / peak if peak > 0.0 else diff
        if not math.isfinite(errors[name]):
            errors[name] = math.inf
    return errors, n


def score(row, signals, ref):
    errors, n = signal_errors(signals, ref)
    row["errors"] = errors
    row["error"] = max(errors.values())
    row["n_compared"] = n
    row["valid"] = bool(n >= MIN_SPAN * len(ref["t"]) and math.isfinite(row["error"]))
    return row


def pareto_front(rows, key="seconds"):
    """Valid ``(cost, error)`` points, cheapest first, each more accurate than all cheaper ones."""
    pts = sorted((r[key], r["error"]) for r in rows
                 if r.get("valid") and r.get(key) and r.get("error") is not None and 0.0 < r["error"] < math.inf)
    front = []
    for cost, err in pts:
        if not front or err < front[-1][1]:
            front.append((cost, err))
    return front


def cost_at_error(rows, target, key="seconds"):
    """Cost of reaching ``target`` error, interpolated log-log along the Pareto front.

    Returns ``(cost, how)``: ``how`` is ``"interpolated"``, ``"bound"`` (even the cheapest
    run is within ``target``: its cost is an upper bound) or ``"not_reached"`` (cost None).
    """
    front = pareto_front(rows, key)
    if not front or target < front[-1][1]:
        return None, "not_reached"
    if target >= front[0][1]:
        return front[0][0], "bound"
    for (c0, e0), (c1, e1) in zip(front, front[1:]):
        if e0 >= target >= e1:
            w = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(c0) + w * (math.log(c1) - math.log(c0))), "interpolated"
    return None, "not_reached"  # unreachable: the front is monotone


def target_key(target):
    return f"1e{round(math.log10(target))}"


def speedups(methods, key="seconds", *, peers=SCIPY_METHODS, label="scipy"):
    """``(speedup, detail)`` of one scene's method rows at :data:`TARGETS` against the fastest of ``peers``.

    ``key`` is the cost: ``"seconds"`` (median times) or ``"seconds_min"`` (best times).
    ``label`` names the peers in the detail's keys (``fastest_<label>``, ``<label>``, ...).
    """
    out, detail = {}, {}
    for target in TARGETS:
        tkey = target_key(target)
        ours, ours_how = cost_at_error(methods[OURS]["rows"], target, key)
        per_method = {}
        for m in peers:
            if m in methods:
                cost, how = cost_at_error(methods[m]["rows"], target, key)
                evals = cost_at_error(methods[m]["rows"], target, "rhs_evals")[0]
                per_method[m] = {"seconds": cost, "how": how, "rhs_evals": evals}
        reached = {m: v for m, v in per_method.items() if v["seconds"] is not None}
        best = min(reached, key=lambda m: reached[m]["seconds"]) if reached else None
        ratio = None
        if ours is not None and best is not None:
            ratio = reached[best]["seconds"] / ours
        bound = None
        if ratio is not None:
            if ours_how == "bound" and reached[best]["how"] == "bound":
                bound = "unknown (both at their loosest tolerance)"
            elif ours_how == "bound":
                bound = "lower bound (our loosest run is already within the target)"
            elif reached[best]["how"] == "bound":
                bound = f"upper bound (the {label} method's loosest run is already within the target)"
        ours_evals = cost_at_error(methods[OURS]["rows"], target, "rhs_evals")[0]
        out[tkey] = ratio
        detail[tkey] = {"cost": key, "ours_s": ours, "ours_how": ours_how, f"fastest_{label}": best,
                        f"fastest_{label}_s": reached[best]["seconds"] if best else None,
                        label: per_method, "bound": bound, "ours_rhs_evals": ours_evals,
                        f"fastest_{label}_rhs_evals": reached[best]["rhs_evals"] if best else None}
    return out, detail
