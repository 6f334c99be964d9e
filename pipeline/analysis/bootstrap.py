"""A moving-block bootstrap of the finite-time rise fit: its spread when the frames are correlated.

A recording's track has a frame every few milliseconds from windows of several periods, so
neighbouring frames share most of their samples and their errors: the fit's covariance, which
counts every frame as independent, is too small by about the square root of the frames per
correlation time. The bootstrap refits the model with its residuals resampled in blocks longer
than that correlation (Kuensch, Ann. Stat. 17, 1217, 1989), and the spread of the refits is the
fit's uncertainty with the correlation kept.
"""
import numpy as np
from scipy.optimize import curve_fit

from .rise import _log_power_law

#: Refits of the bootstrap, and the model evaluations each may take (from the fit's own values).
RESAMPLES, REFIT_EVALUATIONS = 200, 200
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
        ``block_frames``, ``frames`` and ``resamples`` (the refits that converged). None when the
        fit has no ``n`` or under 10 refits converge.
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
    start = (np.log(fit["A"]), fit["n"], fit["t0"])   # each refit starts from the fit: a few iterations
    duration = max(tu[-1] - tu[0], 1e-3)
    bounds = ((-np.inf, 0.0, tu[-1] + 1e-9 * max(duration, 1.0)), (np.inf, 10.0, tu[-1] + 100.0 * duration))
    values = []
    for _ in range(resamples):
        starts = rng.integers(0, tu.size - block + 1, blocks)
        drawn = np.concatenate([residuals[s:s + block] for s in starts])[:tu.size] * sigma
        try:
            popt, _ = curve_fit(_log_power_law, tu, model + drawn, p0=start, sigma=sigma, bounds=bounds,
                                max_nfev=REFIT_EVALUATIONS)
        except (RuntimeError, ValueError):
            continue
        values.append(popt[1:])
    if len(values) < 10:
        return None
    values = np.array(values)
    return {"n_err": float(np.std(values[:, 0], ddof=1)), "t0_err": float(np.std(values[:, 1], ddof=1)),
            "correlation_frames": correlation, "block_frames": block, "frames": int(tu.size),
            "resamples": int(len(values))}
