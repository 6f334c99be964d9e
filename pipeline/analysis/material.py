"""Two scenes that differ only in the material: does the pitch change, or only the loudness?

The paper (Sec. III A, Fig. 8) says halving E raises the vibration's amplitude but
leaves the forced frequency unchanged. :func:`compare_material` measures both on the
time span the two runs share.
"""
import numpy as np

from .spectral import ratio_statistics


def material_difference(a, b):
    """Dotted paths at which two resolved scene dicts differ (``t_end`` and ``name`` ignored)."""
    out = []

    def walk(x, y, path):
        if isinstance(x, dict) and isinstance(y, dict):
            for key in sorted(set(x) | set(y)):
                if path == "" and key in ("t_end", "name"):
                    continue
                walk(x.get(key), y.get(key), f"{path}.{key}" if path else key)
        elif x != y:
            out.append(path)

    walk(a, b, "")
    return out


def material_pairs(scenes, *, material=("disk.E", "disk.rho", "disk.nu")):
    """Pairs of scene names whose resolved dicts differ only in ``material`` (and t_end).

    Parameters
    ----------
    scenes : sequence of (str, dict)
        Scene names and their resolved dicts, in order.

    Returns
    -------
    list of (str, str)
    """
    pairs = []
    for i, (name_a, a) in enumerate(scenes):
        for name_b, b in scenes[i + 1:]:
            differ = material_difference(a, b)
            if differ and all(path in material for path in differ):
                pairs.append((name_a, name_b))
    return pairs


def compare_material(a, b):
    """Forced and natural frequencies and amplitudes of run ``b`` against run ``a``.

    Parameters
    ----------
    a, b : dict
        Each ``{"name": str, "E": float (Pa), "tracks": mapping}``, the tracks as written to
        ``analysis.npz`` (``t``, ``f_forced``, ``amplitude_forced``, ``f_natural``,
        ``amplitude_natural``).

    Returns
    -------
    dict
        ``E_ratio`` (E_b / E_a); ``forced_hz_ratio`` and ``natural_hz_ratio``: statistics
        (median, p5, p95, correlation) of f_b / f_a on a's frames within the shared span;
        ``forced_amplitude_ratio`` and ``natural_amplitude_ratio``: medians of A_b / A_a;
        ``span_s``: the shared span, s.
    """
    ta, tb = np.asarray(a["tracks"]["t"]), np.asarray(b["tracks"]["t"])
    lo, hi = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    use = (ta >= lo) & (ta <= hi)
    out = {"a": a["name"], "b": b["name"], "E_ratio": b["E"] / a["E"], "span_s": [float(lo), float(hi)]}
    for kind in ("forced", "natural"):
        fa, fb = (np.asarray(run["tracks"].get(f"f_{kind}", np.full(t.shape, np.nan))) for run, t in
                  ((a, ta), (b, tb)))
        aa, ab = (np.asarray(run["tracks"].get(f"amplitude_{kind}", np.full(t.shape, np.nan))) for run, t in
                  ((a, ta), (b, tb)))
        fb_on_a = _on(ta[use], tb, fb)
        ab_on_a = _on(ta[use], tb, ab)
        out[f"{kind}_hz_ratio"] = ratio_statistics(fb_on_a, fa[use])
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = ab_on_a / aa[use]
        good = np.isfinite(ratio)
        out[f"{kind}_amplitude_ratio"] = float(np.median(ratio[good])) if good.any() else None
    return out


def _on(t, tx, x):
    good = np.isfinite(x)
    if np.count_nonzero(good) < 2:
        return np.full(t.shape, np.nan)
    return np.interp(t, tx[good], x[good], left=np.nan, right=np.nan)
