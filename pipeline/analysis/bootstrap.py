"""A moving-block bootstrap of the finite-time rise fit: its spread when the frames are correlated.

A recording's track has a frame every few milliseconds from windows of several periods, so
neighbouring frames share most of their samples and their errors: the fit's covariance, which
counts every frame as independent, is too small by about the square root of the frames per
correlation time. The bootstrap refits the model with its residuals resampled in blocks longer
than that correlation (Kuensch, Ann. Stat. 17, 1217, 1989), and the spread of the refits is the
fit's uncertainty with the correlation kept.
"""
import numpy as np

from .rise import _log_power_law

#: Refits of the bootstrap; the t0 grid of all refits (multiples of the fit's t0 - last frame),
#: and the golden-section steps that refine each refit's t0 between its grid neighbours.
RESAMPLES, T0_GRID, GOLDEN_STEPS = 200, np.geomspace(0.05, 20.0, 49), 40
#: The block is this many correlation times of the residuals long (at least; n^(1/3) frames at least).
BLOCK_CORRELATIONS = 4.0


def correlation_frames(residuals):
    """Frames over which the residuals' autocorrelation falls below 1/e (1 for white residuals)."""
    r = np.asarray(residuals, dtype=float) - np.mean(residuals)
    if r.size < 4 or not np.any(r):
        return 1
    spectrum = np.fft.rfft(r, 2 * r.size)
    auto = np.fft.irfft(spectrum * np.conj(spectrum))[:r.size]
    below = np.flatnonzero(auto / auto[0] < np.exp(-1.0))
    return int(below[0]) if below.size else r.size


def bootstrap_rise(t, hz, fit, *, hz_err=None, resamples=RESAMPLES, seed=0):
    """The spread of a rise fit's ``n`` and ``t0`` over a moving-block bootstrap of its residuals.

    Parameters
    ----------
    t, hz : ndarray, shape (k,)
        The track the fit was made on, s and Hz (NaN frames are skipped).
    fit : dict
        :func:`pipeline.analysis.rise.fit_rise`'s result (its ``window_s``, ``A``, ``n``, ``t0``).
    hz_err : ndarray, shape (k,), keyword-only
        The frames' 1-sigma, Hz, as the fit was weighted: the residuals are resampled in units of
        their frame's sigma and scaled by the sigma of the frame they land on, and each refit is
        weighted the same way.
    resamples : int, keyword-only
        Refits.
    seed : int, keyword-only
        Of the block draws: the result is reproducible.

    Returns
    -------
    dict
        ``n_err``, ``t0_err`` (s): the refits' standard deviations; ``correlation_frames``,
        ``block_frames``, ``frames`` and ``resamples`` (the refits with finite values). None when
        the fit has no ``n`` or under 10 refits have them.
    """
    if fit.get("n") is None:
        return None
    t, hz = np.asarray(t, dtype=float), np.asarray(hz, dtype=float)
    start, end = fit["window_s"]
    use = np.isfinite(hz) & (hz > 0) & (t >= start) & (t <= end)
    if hz_err is not None:
        hz_err = np.asarray(hz_err, dtype=float)
        use &= np.isfinite(hz_err) & (hz_err > 0)
    tu, log_f = t[use], np.log(hz[use])
    sigma = hz_err[use] / hz[use] if hz_err is not None else np.ones(tu.size)
    model = _log_power_law(tu, np.log(fit["A"]), fit["n"], fit["t0"])
    residuals = (log_f - model) / sigma
    correlation = correlation_frames(residuals)
    block = int(min(tu.size, max(np.ceil(BLOCK_CORRELATIONS * correlation), np.ceil(tu.size ** (1 / 3)))))
    rng = np.random.default_rng(seed)
    blocks = int(np.ceil(tu.size / block))
    drawn = np.array([np.concatenate([residuals[s:s + block] for s in rng.integers(0, tu.size - block + 1, blocks)])
                      [:tu.size] for _ in range(resamples)])
    n, t0 = refit_power_law(tu, model + drawn * sigma, 1.0 / sigma ** 2, ahead_s=fit["t0"] - tu[-1])
    good = np.isfinite(n) & np.isfinite(t0)
    values = np.c_[n[good], t0[good]]
    if len(values) < 10:
        return None
    return {"n_err": float(np.std(values[:, 0], ddof=1)), "t0_err": float(np.std(values[:, 1], ddof=1)),
            "correlation_frames": correlation, "block_frames": block, "frames": int(tu.size),
            "resamples": int(len(values))}


def _profile(t, y, w, t0):
    """The weighted least squares of ``y = log A - n log(t0 - t)`` at each refit's own ``t0``
    (linear in log A and n): ``(chi2, n)``, each of shape (refits,). ``y`` is (refits, frames),
    ``t0`` (refits,) or a scalar."""
    x = np.log(np.maximum(np.atleast_1d(t0)[:, None] - t[None, :], 1e-300))
    sw, swx, swxx = w.sum(), (w * x).sum(axis=1), (w * x * x).sum(axis=1)
    swy, swxy = (w * y).sum(axis=1), (w * x * y).sum(axis=1)
    det = sw * swxx - swx ** 2
    slope = (sw * swxy - swx * swy) / det  # d y / d x = -n
    log_a = (swy - slope * swx) / sw
    chi2 = (w * (y - log_a[:, None] - slope[:, None] * x) ** 2).sum(axis=1)
    return chi2, -slope


def refit_power_law(t, y, w, *, ahead_s):
    """The least-squares ``n`` and ``t0`` of ``y = log A - n log(t0 - t)`` on every row of ``y``.

    Variable projection: for a given t0 the law is linear in log A and n, so each refit is a
    search over t0 alone, on the grid :data:`T0_GRID` x ``ahead_s`` past the last frame, then by
    golden section between the best grid point's neighbours, all rows at once.

    Parameters
    ----------
    t : ndarray, shape (frames,)
        Frame times, s (increasing).
    y : ndarray, shape (refits, frames)
        Log frequencies.
    w : ndarray, shape (frames,)
        Weights, 1 / sigma^2 of each log frequency.
    ahead_s : float, keyword-only
        The fit's t0 less the last frame's time, s: the grid's scale.

    Returns
    -------
    n, t0 : ndarray, shape (refits,)
        Where the least squares lie beyond the grid, at its end (the spread of such refits is
        then a lower bound, as where ``curve_fit`` stopped at its bounds).
    """
    t0_grid = t[-1] + max(ahead_s, 1e-6) * T0_GRID
    chi2 = np.array([_profile(t, y, w, t0)[0] for t0 in t0_grid]).T  # (refits, grid)
    best = np.argmin(chi2, axis=1)
    lo, hi = t0_grid[np.maximum(best - 1, 0)], t0_grid[np.minimum(best + 1, t0_grid.size - 1)]
    ratio = 0.5 * (np.sqrt(5.0) - 1.0)
    a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    fa, fb = _profile(t, y, w, a)[0], _profile(t, y, w, b)[0]
    for _ in range(GOLDEN_STEPS):
        left = fa < fb  # the minimum lies in [lo, b]: b's left neighbour a stays, as the new b
        hi, lo = np.where(left, b, hi), np.where(left, lo, a)
        kept, f_kept = np.where(left, a, b), np.where(left, fa, fb)
        new = np.where(left, hi - ratio * (hi - lo), lo + ratio * (hi - lo))
        f_new = _profile(t, y, w, new)[0]
        a, fa = np.where(left, new, kept), np.where(left, f_new, f_kept)
        b, fb = np.where(left, kept, new), np.where(left, f_kept, f_new)
    t0 = 0.5 * (lo + hi)
    return _profile(t, y, w, t0)[1], t0
