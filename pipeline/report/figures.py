"""Figures of one scene: the paper's plots, spectrograms with the tracks drawn over them,
the frequency-ratio track, the contact diagnostics and the energy budget.

Every function takes arrays and returns a :class:`matplotlib.figure.Figure`; nothing here
reads or writes files (see :mod:`pipeline.stages.report`). The figures are made without pyplot,
so that no backend is chosen for the process and none is left holding them: ``Figure.savefig``
draws with Agg for a PNG.
"""
import numpy as np
from matplotlib.figure import Figure
from scipy import signal

WIDE = (9.0, 3.2)
TALL = (9.0, 4.2)
#: Columns of data a figure draws at most across its axes, about twice their pixels: a
#: spectrogram's segments, and the bins of a long line (:func:`pixel_envelope`).
MAX_COLUMNS = 1200
#: Fixed margins, inches: room for the tick labels and the axis label (left, bottom), a title
#: line (top, per line), and a colorbar with its label (right, with one). Fixed rather than a
#: layout engine's: constrained layout took ~40 % of the time of drawing a scene's figures.
LEFT_IN, RIGHT_IN, BOTTOM_IN, TITLE_LINE_IN, COLORBAR_IN = 0.85, 0.25, 0.55, 0.25, 1.15
#: Between stacked panels, inches: sharing the x axis (no labels between), or each with its own.
SHARED_GAP_IN, LABELLED_GAP_IN = 0.3, 0.95


def _figure(size, rows=1, *, title_lines=1, shared=True, colorbar=False, height_ratios=None):
    """A figure of ``rows`` stacked axes within fixed margins (inches, see :data:`LEFT_IN`).

    ``shared``: the panels share the x axis (labels on the lowest only); else each has its own
    title and labels. Returns the figure and its array of axes, shape (rows,).
    """
    width, height = size
    fig = Figure(figsize=size)
    top_in = 0.1 + TITLE_LINE_IN * title_lines
    gap_in = SHARED_GAP_IN if shared else LABELLED_GAP_IN
    panel_in = (height - top_in - BOTTOM_IN - gap_in * (rows - 1)) / rows
    fig.subplots_adjust(left=LEFT_IN / width, right=1 - (COLORBAR_IN if colorbar else RIGHT_IN) / width,
                        bottom=BOTTOM_IN / height, top=1 - top_in / height, hspace=gap_in / panel_in)
    axes = fig.subplots(rows, 1, squeeze=False, sharex=shared and rows > 1, height_ratios=height_ratios)
    return fig, axes[:, 0]


def _axes(title, xlabel, ylabel, size=WIDE):
    fig, (ax,) = _figure(size, title_lines=title.count("\n") + 1)
    ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
    ax.grid(alpha=0.3)
    return fig, ax


def pixel_envelope(t, *ys, columns=MAX_COLUMNS):
    """The samples of a long line that its picture shows: per column of ``columns`` equal bins,
    the first, last, lowest and highest sample of each of ``ys``, in time order (M4 aggregation,
    Jugel et al. 2014: the line drawn through them covers the same pixels as through all).

    Parameters
    ----------
    t : ndarray, shape (n,)
        The abscissa, increasing.
    *ys : ndarray, shape (n,)
        Finite ordinates sharing ``t``.

    Returns
    -------
    t, *ys : ndarray, shape (m,)
        ``m <= 4 * len(ys) * columns``; the arrays unchanged when that is not fewer than n.
    """
    n = t.size
    if n <= 4 * len(ys) * columns:
        return (t, *ys)
    per = -(-n // columns)
    bins = -(-n // per)
    starts = np.arange(bins) * per
    keep = [starts, np.minimum(starts + per, n) - 1]
    padded = bins * per
    for y in ys:
        blocks = np.pad(y, (0, padded - n), mode="edge").reshape(bins, per)
        keep += [starts + np.argmin(blocks, axis=1), starts + np.argmax(blocks, axis=1)]
    index = np.unique(np.minimum(np.concatenate(keep), n - 1))
    return (t[index], *(y[index] for y in ys))


def time_series(t, y, *, title, ylabel, label=None):
    """One signal against time (the paper's Figs. 3-6, 8, 10, 11 on their own axes)."""
    fig, ax = _axes(title, "t (s)", ylabel)
    ax.plot(*pixel_envelope(t, y), lw=0.6, label=label)
    if label:
        ax.legend(loc="best")
    return fig


def contact_path(x, y, *, title):
    """x-y path of the contact point P (Fig. 7)."""
    fig, ax = _axes(title, "x (m)", "y (m)", size=(5.0, 5.0))
    ax.plot(x, y, lw=0.5)
    ax.plot(x[:1], y[:1], "go", label="start")
    ax.plot(x[-1:], y[-1:], "rs", label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best")
    return fig


def spectrogram(x, fs, *, title, fmax, overlays=(), window_s=None, zoom_hz=None):
    """Log-power spectrogram of ``x`` (Hz vs s) with frequency tracks drawn over it.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Signal sampled at ``fs`` (Hz); a linear trend is removed per segment.
    fmax : float
        Top of the frequency axis, Hz.
    overlays : sequence of (t, hz, label, style)
        Tracks to draw, s and Hz.
    window_s : float, optional
        Segment length, s (default 4 s, at most an eighth of the signal).
    zoom_hz : float, optional
        When given, a second panel shows 0 to ``zoom_hz`` (the forced band) in detail.
    """
    factor = int(fs // (2.5 * fmax))  # the picture shows nothing above fmax: decimate to a rate that holds it
    if factor >= 2 and x.size >= 64 * factor:
        x, fs = signal.resample_poly(x, 1, factor), fs / factor
    n = x.size
    window = min(int(min(max(window_s or 4.0, 8.0 / fs) * fs, max(n // 8, 16))), n)
    # Segments overlap by 7/8, or less where that would give more columns than a figure shows.
    hop = max(window // 8, -(-(n - window) // MAX_COLUMNS), 1)
    f, t, power = signal.spectrogram(x, fs=fs, nperseg=window, noverlap=window - hop,
                                     nfft=max(4 * window, 1024), detrend="linear", scaling="spectrum")
    db = 10 * np.log10(power + 1e-300)
    panels = [(fmax, "full band")] + ([(zoom_hz, "forced band")] if zoom_hz else [])
    fig, axes = _figure((9.0, 3.6 * len(panels)), len(panels), shared=False, colorbar=True)
    dt, df = (t[1] - t[0] if t.size > 1 else window / fs), f[1] - f[0]
    for ax, (top_hz, label) in zip(axes, panels):
        keep = f <= top_hz + df
        top = float(np.max(db[keep])) if keep.any() else 0.0
        # An image of the uniform grid (cells centred on t and f), resampled to the figure's pixels.
        image = ax.imshow(db[keep], origin="lower", aspect="auto", interpolation="antialiased",
                          extent=(t[0] - dt / 2, t[-1] + dt / 2, f[0] - df / 2, f[keep][-1] + df / 2),
                          vmin=top - 80, vmax=top, cmap="viridis")
        fig.colorbar(image, ax=ax, label="power (dB)", fraction=0.05, pad=0.015)
        for tt, hz, name, style in overlays:
            ax.plot(tt, hz, style, lw=1.0, ms=3, label=name)
        ax.set(title=f"{title} ({label})", xlabel="t (s)", ylabel="frequency (Hz)", ylim=(0, top_hz))
        if overlays:
            ax.legend(loc="upper left", fontsize="small")
    return fig


def rise_on_log_axes(t, hz, hz_err, fit, *, title):
    """A rising track against t0 - t on log axes with its power-law fit, and the local exponent.

    Parameters
    ----------
    t, hz, hz_err : ndarray, shape (n,)
        The track: s, Hz, 1-sigma Hz.
    fit : dict
        :func:`pipeline.analysis.rise.fit_rise` of the track (``n``, ``t0``, ``A``, ``window_s``,
        ``local_exponent``).
    """
    fig, (top, bottom) = _figure(TALL, 2, height_ratios=(2, 1))
    tau = fit["t0"] - t
    ok = np.isfinite(hz) & (tau > 0)
    top.errorbar(tau[ok], hz[ok], yerr=hz_err[ok], fmt=".", ms=2, lw=0.5, alpha=0.6, label="measured")
    span = np.geomspace(max(fit["t0"] - fit["window_s"][1], 1e-6), fit["t0"] - fit["window_s"][0], 50)
    top.plot(span, fit["A"] * span ** -fit["n"], "r-", lw=1.2,
             label=f"fit: n = {fit['n']:.3f} \u00b1 {fit['n_err']:.2g}, t0 = {fit['t0']:.3f} \u00b1 {fit['t0_err']:.2g} s")
    top.set(xscale="log", yscale="log", ylabel="frequency (Hz)", title=title)
    top.legend(loc="best", fontsize="small")
    local = fit["local_exponent"]
    bottom.errorbar(local["t0_minus_t_s"], local["n"], yerr=local["n_err"], fmt="o-", ms=3, lw=0.8)
    bottom.axhline(fit["n"], color="r", lw=0.8)
    bottom.set(xscale="log", xlabel="t0 - t (s)", ylabel="local exponent n")
    return fig


#: The late-time exponents of theta ~ tau^n and phi' ~ tau^-n, law by law (``docs/model.md``).
LAW_EXPONENTS = {"theta": ((2.0, "constant moments, rolling resistance: 2"), (1.0 / 3.0, "air layer: 1/3")),
                 "phidot": ((1.0, "constant moments, rolling resistance: 1"), (1.0 / 6.0, "air layer: 1/6"))}


def motion_exponents(theta_fit, phidot_fit, *, title):
    """The local exponents of theta and phi' against t0 - t (log axis), each law's asymptote drawn.

    Parameters
    ----------
    theta_fit, phidot_fit : dict
        ``rise_fit_theta`` and ``rise_fit_phidot`` of an analysis (:func:`pipeline.analysis.rise.fit_rise`).
    """
    fig, axes = _figure(TALL, 2)
    for ax, fit, key, label in ((axes[0], theta_fit, "theta", "n: theta ~ tau^n"),
                                (axes[1], phidot_fit, "phidot", "n: phi' ~ tau^-n")):
        local = (fit or {}).get("local_exponent") or {"t0_minus_t_s": [], "n": [], "n_err": []}
        ax.errorbar(local["t0_minus_t_s"], local["n"], yerr=local["n_err"], fmt="o-", ms=3, lw=0.8,
                    label="simulated, per quarter decade of tau = t0 - t")
        for value, name in LAW_EXPONENTS[key]:
            ax.axhline(value, ls="--", lw=0.8, color="0.4")
            ax.annotate(name, (0.99, value), xycoords=("axes fraction", "data"), fontsize="x-small",
                        ha="right", va="bottom", color="0.3")
        # the asymptotes in view; a bin past the end of the rolling may fall outside
        ax.set(xscale="log", ylabel=label, ylim=(-0.1, 1.25 * max(v for v, _ in LAW_EXPONENTS[key])))
        ax.legend(loc="upper center", fontsize="small")
    axes[0].set_title(title)
    axes[1].set_xlabel("t0 - t (s)")
    return fig


def fitted_track(t, hz, hz_err, hz_model, *, title):
    """A measured frequency track with the fitted model's over it, and the residuals (Hz, s)."""
    fig, (top, bottom) = _figure(TALL, 2, height_ratios=(2, 1))
    top.errorbar(t, hz, yerr=hz_err, fmt=".", ms=2, lw=0.5, alpha=0.6, label="measured")
    top.plot(t, hz_model, "r-", lw=1.2, label="fitted model")
    top.set(ylabel="frequency (Hz)", title=title)
    top.legend(loc="best", fontsize="small")
    bottom.errorbar(t, hz - hz_model, yerr=hz_err, fmt=".", ms=2, lw=0.5, alpha=0.6)
    bottom.axhline(0.0, color="r", lw=0.8)
    bottom.set(xlabel="t (s, recording)", ylabel="measured - model (Hz)")
    return fig


def ratio_track(t, tracks, *, title):
    """Ratios of the measured forced frequency to its references, frame by frame."""
    fig, ax = _axes(title, "t (s)", "ratio")
    for label, ratio in tracks:
        ax.plot(t, ratio, ".-", lw=0.8, ms=3, label=label)
    ax.axhline(1.0, color="k", lw=0.5)
    ax.legend(loc="best")
    return fig


def contact_diagnostics(t, ratio, fz_t, fz, *, mu, slip_onset, liftoff_s, min_normal, sliding=None):
    """|F_t|/Fz against each mu with the slip onsets, and Fz with its minimum / lift-off; under
    Coulomb contact (``sliding``: :func:`pipeline.analysis.contact.sliding_phases`) the sliding
    segments shaded, where |F_t|/Fz is the contact's own mu."""
    fig, (top, bottom) = _figure((9.0, 5.5), 2)
    for k, (start, end) in enumerate((sliding or {}).get("segments", [])):
        for ax in (top, bottom):
            ax.axvspan(start, end, color="tab:orange", alpha=0.2, lw=0,
                       label=f"sliding: {sliding['sliding_s']:.3g} s in {sliding['n_segments']} segment(s)"
                       if k == 0 and ax is top else None)
    top.plot(*pixel_envelope(t, ratio), lw=0.6, label="|F_t| / Fz (friction rolling needs)" if sliding is None else "|F_t| / Fz")
    for m in mu:
        line = top.axhline(m, ls="--", lw=0.8)
        onset = slip_onset.get(f"{m:g}")
        if onset is not None:
            top.axvline(onset, color=line.get_color(), lw=0.8, label=f"slip onset at mu = {m:g}: {onset:.3g} s")
    top.set(ylabel="|F_t| / Fz", title="Contact: friction needed for rolling, slip onset, normal force")
    top.set_ylim(0, max(1.2 * max(mu), 1e-3))
    top.legend(loc="upper left", fontsize="small")
    top.grid(alpha=0.3)
    bottom.plot(*pixel_envelope(fz_t, fz), lw=0.5, label="Fz")
    bottom.axhline(0.0, color="k", lw=0.6)
    t_min, f_min = min_normal
    bottom.plot([t_min], [f_min], "rv", label=f"min Fz = {f_min:.4g} N at {t_min:.3g} s")
    if liftoff_s is not None:
        bottom.axvline(liftoff_s, color="r", label=f"lift-off at {liftoff_s:.4g} s")
    bottom.set(xlabel="t (s)", ylabel="Fz (N)")
    bottom.legend(loc="best", fontsize="small")
    bottom.grid(alpha=0.3)
    return fig


def energy_budget(t, energy, dissipated):
    """E(t), the dissipated work W(t), and the closure error E + W - E(0)."""
    fig, (top, bottom) = _figure((9.0, 5.0), 2)
    closure = (energy + dissipated - energy[0] - dissipated[0]) / abs(energy[0])
    t, energy, dissipated, closure = pixel_envelope(t, energy, dissipated, closure)
    top.plot(t, energy, label="E = T + V_g + V_e")
    top.plot(t, dissipated, label="W dissipated")
    top.plot(t, energy + dissipated, "k--", lw=0.8, label="E + W")
    top.set(ylabel="J", title="Energy budget")
    top.legend(loc="best")
    top.grid(alpha=0.3)
    bottom.plot(t, closure, lw=0.6)
    bottom.set(xlabel="t (s)", ylabel="(E + W - E(0)) / E(0)")
    bottom.grid(alpha=0.3)
    return fig


def ratio_against_theta(theta_deg, ratios, *, nutation, title):
    """Forced-frequency ratios against the inclination, with the rigid-disk nutation drawn over them.

    Parameters
    ----------
    theta_deg : ndarray, shape (k,)
        Inclination at each frame, degrees.
    ratios : sequence of (label, ratio, ratio_err)
        Per-frame ratios (dimensionless) and their 1-sigma errors (or None).
    nutation : sequence of (label, theta_deg, ratio)
        Reference curves, e.g. the rigid disk's sqrt((3 + sin^2 theta) / 5) over phi'.
    """
    fig, ax = _axes(title, "theta (deg)", "ratio", size=TALL)
    for label, ratio, err in ratios:
        ax.errorbar(theta_deg, ratio, yerr=err, fmt=".", ms=3, lw=0.6, capsize=0, label=label)
    for label, x, y in nutation:
        ax.plot(x, y, "-", lw=1.2, label=label)
    ax.invert_xaxis()  # time runs to the right: theta falls
    ax.legend(loc="best", fontsize="small")
    return fig


def natural_phases(t, traces, stick, *, references, title):
    """Instantaneous frequency of the bending mode, stick phases shaded, references drawn.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time, s.
    traces : sequence of (label, hz)
        Instantaneous frequencies, Hz, shape (n,), NaN where not drawn.
    stick : ndarray of bool, shape (n,)
        Samples at which theta' sticks.
    references : sequence of (label, hz)
        Horizontal lines, Hz (None: not drawn).
    """
    fig, ax = _axes(title, "t (s)", "frequency (Hz)", size=TALL)
    for (label, hz), colour in zip(traces, ("0.3", "tab:orange")):
        ax.plot(t, hz, lw=0.5, color=colour, label=label)
    ax.fill_between(t, 0, 1, where=stick, transform=ax.get_xaxis_transform(), color="tab:orange", alpha=0.25,
                    lw=0, label="theta' sticks")
    for (label, value), colour in zip(references, ("tab:blue", "tab:green", "tab:red", "tab:purple", "tab:brown")):
        if value is not None:
            ax.axhline(value, ls="--", lw=0.9, color=colour, label=f"{label}: {value:.4g} Hz")
    values = [v for _, v in references if v is not None]
    ax.set_ylim(0.8 * min(values), 1.1 * max(values))
    ax.legend(loc="upper left", fontsize="x-small", ncols=2)
    return fig
