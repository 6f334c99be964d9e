"""Fit a scene to a recording: the scene values that make the model's frequency track the
measured one (``euler-disk fit``).

The measured track is ``euler-disk listen``'s (``DIR/listen.npz``: ``t``, ``f``, ``f_err``). The
model's track is an observable of the simulated motion (:data:`OBSERVABLES`), times the
recording's transposition ``factor`` (1 for a real disk; a render's ``factor`` for the project's
own pitch render), on the recording's clock ``t_recording = t_model + offset``: the scene starts
where the track does (the offset is its first frame's time) unless ``offset_s`` is among the free
values. The free values are scene keys (``dissipation.d[1]``, ``initial.theta_deg``, ...), fitted by
``scipy.optimize.least_squares`` (trust-region reflective, finite-difference Jacobian, each
value scaled by its start) on the residuals ``(f_model - f) / f_err``, where ``f_model`` is the
model's track averaged over each frame's window (the 8 periods of f that listen's tracker reads:
the nutation modulates phi' by tens of per cent late in the motion, and a frame sees its mean).
Past the model's stop it is held at its mean over the last 0.2 s, so a run that stops early pays
for every frame it misses.

Uncertainties (``err``): the covariance ``(J^T J)^-1`` at the optimum, scaled by the reduced
chi-square where it exceeds 1 and by the residuals' correlation length in frames (the frames
overlap, and the model misses in runs: the covariance alone counts them as independent)
(``fit_err``), and half the range of the values refitted without the
track's first and without its last fifth and, where the scene starts at the first frame, with
that start moved by half the frame's window (``span_spread``), in quadrature: the frames overlap
and the model is not the recording, so the covariance alone is far too small. The correlation of
the fitted values is the covariance normalised.

Which frequency the sound follows. A disk rolling on its rim at a small angle theta touches the
floor at a point that circles the table at the precession rate phi' (Moffatt 2000's Omega;
phi'^2 ~ 4 g / (R theta) in the pseudosteady motion), and the rim's rattle on the floor, the
whirr people hear, repeats at that rate; it is the default (``precession``). ``contact`` is the
contact point's rate through the disk's material, |psi'| / 2 pi (what drives a rim mode with
nodal diameters); ``wobble`` the wobble of the steady motion at the run's theta and phi'
(:func:`steady_wobble`; sqrt((3 + sin^2 theta) / 5) |phi'| / 2pi with the centre at rest), the
frequency of the forced vibration of the paper's model and of the project's pitch render.
"""
import copy
import itertools
import time

import numpy as np
from scipy.optimize import least_squares

from .. import physics
from ..analysis.frequencies import rigid_nutation_ratio, window_mean
from ..io import atomic_path, folder_lock, read_json, read_npz, write_json, write_npz, write_png
from ..physics import linearize
from ..schema.errors import SceneError
from ..schema.models import Scene
from ..schema.paths import get_path, set_path
from ..scene import scene_from_dict
from ..simulation import simulate
from ..stages.common import prepare_output_dir

#: Points along a run at which :func:`steady_wobble` linearizes the motion.
WOBBLE_POINTS = 24


def steady_wobble(s, scene):
    """The wobble along a run, Hz: the undamped wobble of the steady motion at the run's theta and
    phi' (b = steady_b), the line the analysis's forced frequency follows (to 1e-5 in the median on
    the toy, where the centre drifts off rest and the b = 0 ratio sqrt((3 + sin^2 theta) / 5) is 5 %
    low). It is linearized at :data:`WOBBLE_POINTS` samples spread evenly in log theta, theta and phi'
    there averaged over MOTION_PERIODS precession periods; its ratio to |phi'| in between is
    interpolated (where no steady motion is found: the b = 0 ratio)."""
    t, theta = s["t"], s["theta"]
    precession = np.abs(s["phidot"]) / (2 * np.pi)
    floor = np.minimum.accumulate(theta)  # the run's theta, made to fall
    levels = np.geomspace(floor[0], max(floor[-1], 1e-6), WOBBLE_POINTS)
    k = np.unique(np.clip(np.searchsorted(-floor, -levels), 0, t.size - 1))
    half = 0.5 * MOTION_PERIODS / np.maximum(precession[k], 1e-9)
    theta_k = window_mean(t, theta, t[k], half)
    phidot_k = window_mean(t, s["phidot"], t[k], half)
    wobble, _ = linearize.wobble_frequency_track(theta_k, phidot_k, physics.linearized_parameters(scene))
    ratio = wobble / (np.abs(phidot_k) / (2 * np.pi))
    good = np.isfinite(ratio)
    if not good.any():
        return rigid_nutation_ratio(theta) * precession
    return np.interp(np.arange(t.size), k[good], ratio[good]) * precession


#: The model's frequencies a sound can follow, Hz, from the sampled signals and the scene.
OBSERVABLES = {
    "precession": lambda s, scene: np.abs(s["phidot"]) / (2 * np.pi),
    "contact": lambda s, scene: np.abs(s["psidot"]) / (2 * np.pi),
    "wobble": steady_wobble,
}
#: Sample rate of the fitted runs, Hz: the observables are smooth rates, not the bending mode.
FIT_FS = 200.0
#: Largest count of simulations one fit may take.
MAX_SIMULATIONS = 2000
#: Multiples of each start value tried before the descent, and the offsets tried, s.
START_GRID = (0.5, 0.6, 0.7, 0.85, 1.0, 1.2, 1.4, 1.7, 2.0)
OFFSET_GRID_S = tuple(np.linspace(-1.0, 1.0, 201))  # 10 ms apart: finer than a nutation period
#: Multiples of one value at a time scanned about the grid's best: 1 % steps over +-10 %.
FINE_GRID = tuple(1.0 + 0.01 * k for k in range(-10, 11))
#: Periods of the motion's own frequency that a compared frame averages (the nutation modulates
#: the rates at about the precession rate).
MOTION_PERIODS = 4.0
#: Share of the track left out at either end by the span refits.
SPAN_CUT = 0.2
#: Past the model's stop its track is held at its mean over this last stretch, s.
HELD_S = 0.2
#: Relative step of the Jacobian's differences: well above the runs' own noise (their stop moves
#: by whole samples of FIT_FS, their rates by the tolerance), well below the values' uncertainty.
DIFF_STEP = 1e-3
#: The offset's name among the fitted values.
OFFSET = "offset_s"
#: Kass & Raftery's (1995) scale of the evidence a difference of the information criterion gives.
EVIDENCE = ((10.0, "very strong"), (6.0, "strong"), (2.0, "positive"))
DPI = 90


def model_track(scene, observable, factor):
    """``(t, f)`` of ``observable`` (Hz, times ``factor``) on the run of ``scene``, s from its start."""
    signals = simulate(scene, fs=FIT_FS).signals
    return signals["t"], factor * OBSERVABLES[observable](signals, scene)


def _scene_with(base, keys, values, name):
    data = copy.deepcopy(base)
    for key, value in zip(keys, values):
        set_path(data, key, float(value), schema=Scene)
    return scene_from_dict(data, name=name)


def _measured(listen_dir):
    tracks, summary = read_npz(listen_dir / "listen.npz"), read_json(listen_dir / "listen.json")
    if tracks is None or summary is None:
        raise SceneError(str(listen_dir), "holds no listen.npz and listen.json",
                         f"run 'euler-disk listen AUDIO -o {listen_dir}' first")
    good = np.isfinite(tracks["f"]) & np.isfinite(tracks["f_err"]) & (tracks["f_err"] > 0)
    return tracks["t"][good], tracks["f"][good], tracks["f_err"][good], summary


def correlation_frames(residuals):
    """The residuals' integrated autocorrelation time, in frames: 1 + 2 x the sum of their
    autocorrelation over the lags before its first negative one (1 for independent frames)."""
    r = np.asarray(residuals, dtype=float) - np.mean(residuals)
    spectrum = np.fft.rfft(r, 2 * r.size)
    acf = np.fft.irfft(np.abs(spectrum) ** 2)[:r.size]
    if not acf[0] > 0:
        return 1.0
    acf = acf / acf[0]
    negative = np.flatnonzero(acf < 0)
    stop = int(negative[0]) if negative.size else r.size
    return float(max(1.0, 1.0 + 2.0 * np.sum(acf[1:stop])))


def aligned_offset(tm, fm, t_first, f_first):
    """The clock offset (s) at which the model's track ``(tm, fm)`` first reaches ``f_first`` at the
    recording's ``t_first``: a disk is often heard only well after it was set spinning (the toy's
    own render is found some 40 s in), so the start the offset's grid is centred on. ``t_first``
    itself where the model never reaches it."""
    reached = np.flatnonzero(fm >= f_first)
    return float(t_first - tm[reached[0]]) if reached.size else float(t_first)


def best_start(candidates, z0, *, offset):
    """The start of the least-squares fit: the best of a grid around ``z0`` (scaled values, the
    offset last where it is fitted). The rates wiggle with the nutation's phase, so the cost has
    local minima a fraction of a per cent apart; the grid puts the descent in the right valley.
    ``candidates(point)`` yields ``(z, cost)`` for one point of the grid of the values without the
    offset: with a free offset, the offsets about where that point's own run reaches the first
    heard frequency (the values move the model's clock, so one offset grid for all would put most
    points in the wrong valley), from one simulation."""
    levels = START_GRID if z0.size <= 2 else START_GRID[::2]
    values = z0[:-1] if offset else z0
    best, best_cost = z0, np.inf

    def scan(points):
        nonlocal best, best_cost
        for point in points:
            for z, cost in candidates(np.array(point)):
                if cost < best_cost:
                    best, best_cost = z, cost

    scan(itertools.product(*[np.asarray(levels) * value for value in values]))
    # The valleys lie a few per cent apart (a nutation period's slip of the model's clock): one
    # value at a time, a scan finer than that about the grid's best.
    for i in range(values.size):
        centre = best[:values.size].copy()
        scan([np.concatenate([centre[:i], [centre[i] * level], centre[i + 1:]]) for level in FINE_GRID])
    return best


def fit_scene(listen_dir, scene, free, *, observable="precession", factor=1.0, progress=None):
    """Fit the values ``free`` of ``scene`` and the clock offset to the track in ``listen_dir``.

    Parameters
    ----------
    listen_dir : pathlib.Path
        An output folder of ``euler-disk listen``.
    scene : pipeline.scene.Scene
        The scene whose values start the fit (and stay as they are where not free).
    free : sequence of str
        Dotted scene keys holding numbers, e.g. ``dissipation.d[1]``.
    observable : str, keyword-only
        A key of :data:`OBSERVABLES`.
    factor : float, keyword-only
        The recording's transposition (its frequencies over the motion's).
    progress : callable, optional
        Called with a line after every tenth simulation.

    Returns
    -------
    summary : dict
        What fit.json holds (``parameters: {key: {value, err, start}}``, ``residual_rms_hz``,
        ``chi2_reduced``, ``correlation``, ...).
    tracks : dict of ndarray
        ``t``, ``f``, ``f_err`` (measured), ``f_model`` and ``residual_hz`` at the fitted values.

    Raises
    ------
    SceneError
        An unknown observable, a free key that is not a number of the scene, no measured track.
    """
    if observable not in OBSERVABLES:
        raise SceneError("--observable", f"{observable!r} is not one of {sorted(OBSERVABLES)}",
                         "pass precession (the default), contact or wobble")
    if not (np.isfinite(factor) and factor > 0):
        raise SceneError("--factor", f"{factor!r} is not a positive number", "pass the recording's transposition")
    t, f, f_err, listened = _measured(listen_dir)
    if t.size < 5:
        raise SceneError(str(listen_dir), f"its track has {t.size} usable frames", "listen to a longer whirr")
    base = scene.to_dict()
    keys = [key for key in dict.fromkeys(free) if key != OFFSET]
    # Both tracks as seen through the same windows: listen's periods of f (8, or more in noise), or
    # MOTION_PERIODS of the motion's own frequency where the recording is transposed, whichever is longer.
    window = np.maximum(listened["settings"]["cycles"], MOTION_PERIODS * factor) / f
    f = np.array([f[np.abs(t - ti) <= 0.5 * wi].mean() for ti, wi in zip(t, window)])
    fit_offset = OFFSET in free
    start = []
    for key in keys:
        value = get_path(base, key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError("--free", f"{key!r} is not a number of scene '{scene.name}' (it holds {value!r})",
                             "name dotted keys that hold numbers, e.g. dissipation.d[1],initial.theta_deg")
        start.append(float(value))
    if fit_offset:  # start where the scene, as given, first reaches the track's first frequency
        start.append(aligned_offset(*model_track(scene, observable, factor), t[0], f[0]))
    else:
        start.append(float(t[0]))  # the scene starts where the track does
    scale = np.array([abs(v) if v != 0 else 1.0 for v in start[:-1]] + [1.0])
    count = [0]
    began = time.perf_counter()

    def seen(tm, fm, offset):
        """The model's track as the frames see it: its mean over each frame's window."""
        area = np.concatenate([[0.0], np.cumsum(0.5 * (fm[1:] + fm[:-1]) * np.diff(tm))])
        lo, hi = t - offset - 0.5 * window, t - offset + 0.5 * window
        inside = np.interp(hi, tm, area) - np.interp(lo, tm, area)
        last = tm >= tm[-1] - HELD_S  # past the stop: the mean of its last HELD_S (its last sample jumps with
        held = float(np.mean(fm[last]))  # the nutation's phase as the stop moves by one)
        beyond = (np.maximum(hi - tm[-1], 0.0) - np.maximum(lo - tm[-1], 0.0)) * held
        before = (np.minimum(hi, tm[0]) - np.minimum(lo, tm[0])) * fm[0]
        return (inside + beyond + before) / window

    fitted_scale = scale if fit_offset else scale[:-1]

    def full(z, offset=start[-1]):
        """All the values, the offset last (``offset`` where it is not fitted), from the fitted ones ``z`` (scaled)."""
        return (z if fit_offset else np.append(z, offset / scale[-1])) * scale

    def run(values):
        count[0] += 1
        if progress is not None and count[0] % 10 == 0:
            progress(f"fit: {count[0]} simulations, {time.perf_counter() - began:.1f} s")
        return model_track(_scene_with(base, keys, values[:-1], scene.name), observable, factor)

    def model(values):
        return seen(*run(values), values[-1])

    def candidates(point):
        """``(z, cost)`` at one grid point of the values, over the offsets about its own alignment."""
        values = full(np.append(point, z0[-1]) if fit_offset else point)
        try:
            tm, fm = run(values)
        except SceneError:
            return
        offsets = aligned_offset(tm, fm, t[0], f[0]) + np.array(OFFSET_GRID_S) if fit_offset else [values[-1]]
        for offset in offsets:
            cost = float(np.sum(((seen(tm, fm, offset) - f) / f_err) ** 2))
            yield (np.append(point, offset / scale[-1]) if fit_offset else point), cost

    def residuals_on(use, offset=start[-1]):
        def residuals(z):
            try:
                return (model(full(z, offset))[use] - f[use]) / f_err[use]
            except SceneError:
                return np.full(int(use.sum()), 1e6)  # outside the scene's valid values: far from any fit
        return residuals

    def fit_on(use, z0, offset=start[-1]):
        return least_squares(residuals_on(use, offset), z0, method="trf", x_scale="jac", diff_step=DIFF_STEP,
                             max_nfev=MAX_SIMULATIONS)

    every = np.ones(t.size, dtype=bool)
    z0 = np.array(start)[:fitted_scale.size] / fitted_scale
    result = fit_on(every, best_start(candidates, z0, offset=fit_offset))
    values = full(result.x)
    J = result.jac / fitted_scale[None, :]  # d residual / d value
    dof = max(t.size - fitted_scale.size, 1)
    chi2 = float(np.sum(result.fun ** 2) / dof)
    correlated = correlation_frames(result.fun)
    try:
        cov = np.linalg.inv(J.T @ J) * max(chi2, 1.0) * correlated
    except np.linalg.LinAlgError:
        cov = np.full((fitted_scale.size, fitted_scale.size), np.nan)
    # The span's part: the fit again without the track's first and without its last SPAN_CUT, and,
    # where the scene starts at the first frame, with that start moved by half its window.
    duration = t[-1] - t[0]
    refits = [(t <= t[-1] - SPAN_CUT * duration, start[-1]), (t >= t[0] + SPAN_CUT * duration, start[-1])]
    if not fit_offset:
        refits += [(every, start[-1] + shift) for shift in (-0.5 * window[0], 0.5 * window[0])]
    span_values = np.array([full(fit_on(use, result.x, offset).x, offset) for use, offset in refits])
    spread = 0.5 * (np.max(np.vstack([span_values, values]), axis=0) - np.min(np.vstack([span_values, values]), axis=0))
    fit_err = np.sqrt(np.clip(np.diag(cov), 0.0, np.inf))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = cov / np.outer(fit_err, fit_err)
    fit_err = np.append(fit_err, 0.0) if not fit_offset else fit_err
    err = np.hypot(fit_err, spread)
    names = keys + [OFFSET] * fit_offset
    f_model = model(values)
    summary = {
        "scene": scene.name, "listen": str(listen_dir), "observable": observable, "factor": float(factor),
        "parameters": {name: {"value": float(v), "err": float(e), "fit_err": float(c), "span_spread": float(w),
                              "start": float(s)}
                       for name, v, e, c, w, s in zip(names, values, err, fit_err, spread, start)},
        "offset_s": {"value": float(values[-1]), "err": float(err[-1]), "fitted": fit_offset},
        "residual_rms_hz": float(np.sqrt(np.mean((f_model - f) ** 2))), "chi2": float(np.sum(result.fun ** 2)),
        "chi2_reduced": chi2,
        "residual_correlation_frames": correlated,
        "correlation": {"names": names, "matrix": correlation.tolist()},
        "frames": int(t.size), "simulations": count[0], "wall_s": time.perf_counter() - began,
        "recording_end_s": listened.get("end_s"),
        "converged": bool(result.success), "message": result.message,
    }
    return summary, {"t": t, "f": f, "f_err": f_err, "f_model": f_model, "residual_hz": f_model - f}


def parse_hypothesis(spec):
    """``(free, pinned)`` of one hypothesis, ``KEY[,KEY=VALUE...]``: a ``KEY`` is fitted, a
    ``KEY=VALUE`` held at VALUE for this hypothesis only (``dissipation.d[1]=0``: this
    dissipation off while another explains the track).

    Raises
    ------
    SceneError
        A pinned value that is not a number, or a hypothesis that frees nothing.
    """
    free, pinned = [], {}
    for item in (part.strip() for part in spec.split(",")):
        if not item:
            continue
        key, is_pin, value = (part.strip() for part in item.partition("="))
        if not is_pin:
            free.append(key)
            continue
        try:
            pinned[key] = float(value)
        except ValueError:
            raise SceneError("--free", f"{item!r} holds {value!r}, not a number",
                             "write KEY=VALUE with a number, e.g. dissipation.d[1]=0") from None
    if not free:
        raise SceneError("--free", f"{spec!r} frees no value", "name at least one KEY.PATH to fit")
    return free, pinned


def information_criterion(chi2, *, values, noise):
    """The Bayesian information criterion ``chi2 / (s l) + k ln(N / l)`` of a fit of k ``values``
    with ``chi2`` over its frames' 1-sigma, in the ``noise`` ``{frames: N, scale: s,
    correlation_frames: l}`` of the closest fit (:func:`compare_fits`): the residuals' scale s is
    its reduced chi-square where that exceeds 1 and their correlation length l, as the fit's
    covariance counts them, so a value the criterion asks for is one the fit's 1-sigma tells apart
    from its pinned value."""
    independent = noise["frames"] / noise["correlation_frames"]
    return float(chi2 / (noise["scale"] * noise["correlation_frames"]) + values * np.log(independent))


def evidence(delta):
    """Kass & Raftery's (1995) words for a difference of the information criterion."""
    return next((words for floor, words in EVIDENCE if delta > floor), "not worth more than a bare mention")


def compare_fits(listen_dir, scene, hypotheses, *, observable="precession", factor=1.0, progress=None):
    """Fit each of ``hypotheses`` (:func:`parse_hypothesis` specs) and rank them by
    :func:`information_criterion`, on the independent frames of the closest fit (the least chi-square
    per degree of freedom: its residuals are the nearest to the frames' own noise; a worse one's are
    correlated by its misfit, not by the frames).

    Returns
    -------
    summary : dict
        The preferred hypothesis's :func:`fit_scene` summary, with ``hypotheses`` (each: ``spec``,
        ``free``, ``pinned``, ``parameters: {key: {value, err}}``, ``residual_rms_hz``, ``chi2``,
        ``bic``, ``delta_bic``), ``noise`` (:func:`information_criterion`'s), ``preferred`` (its
        index) and ``verdict`` (a sentence; None for one hypothesis).
    tracks : dict of ndarray
        The preferred fit's, as :func:`fit_scene`'s.
    """
    fits = []
    for spec in hypotheses:
        free, pinned = parse_hypothesis(spec)
        start = _scene_with(scene.to_dict(), list(pinned), list(pinned.values()), scene.name) if pinned else scene
        fits.append((spec, free, pinned, *fit_scene(listen_dir, start, free, observable=observable, factor=factor,
                                                    progress=progress)))
    closest = min((summary for *_, summary, _ in fits), key=lambda summary: summary["chi2_reduced"])
    noise = {"frames": closest["frames"], "scale": max(closest["chi2_reduced"], 1.0),
             "correlation_frames": closest["residual_correlation_frames"]}
    rows = [{"spec": spec, "free": free, "pinned": pinned,
             "parameters": {key: {"value": p["value"], "err": p["err"]} for key, p in summary["parameters"].items()},
             "residual_rms_hz": summary["residual_rms_hz"], "chi2": summary["chi2"],
             "chi2_reduced": summary["chi2_reduced"],
             "bic": information_criterion(summary["chi2"], values=len(summary["parameters"]), noise=noise)}
            for spec, free, pinned, summary, _ in fits]
    order = sorted(range(len(rows)), key=lambda i: rows[i]["bic"])
    for row in rows:
        row["delta_bic"] = row["bic"] - rows[order[0]]["bic"]
    best = rows[order[0]]
    if len(rows) == 1:
        verdict = None
    else:
        runner_up = rows[order[1]]
        verdict = (f"the track prefers {best['spec']} over {runner_up['spec']}: the information criterion "
                   f"{runner_up['delta_bic']:.3g} lower on {noise['frames'] / noise['correlation_frames']:.3g} independent frames "
                   f"({evidence(runner_up['delta_bic'])})")
    summary, tracks = fits[order[0]][3:]
    return {**summary, "hypotheses": rows, "noise": noise, "preferred": order[0], "verdict": verdict}, tracks


def run_fit(listen_dir, scene, hypotheses, *, observable="precession", factor=1.0, out_dir=None, progress=None):
    """:func:`compare_fits` of the ``hypotheses`` (one or more ``KEY[,KEY=VALUE...]`` specs), written
    to ``out_dir`` (default ``listen_dir``): fit.json (last), fit.npz, fit.png and fit.html.

    Returns
    -------
    dict
        The summary written to fit.json.
    """
    from ..report import figures
    from ..report.html import fit_page

    summary, tracks = compare_fits(listen_dir, scene, hypotheses, observable=observable, factor=factor,
                                   progress=progress)
    out_dir = prepare_output_dir(out_dir or listen_dir)
    with folder_lock(out_dir):
        write_npz(out_dir / "fit.npz", tracks)
        write_png(figures.fitted_track(tracks["t"], tracks["f"], tracks["f_err"], tracks["f_model"],
                                       title=f"scene '{scene.name}' fitted: {summary['observable']} x "
                                             f"{summary['factor']:g}"), out_dir / "fit.png", dpi=DPI)
        with atomic_path(out_dir / "fit.html") as tmp:
            tmp.write_text(fit_page(summary, figure="fit.png"))
        write_json(out_dir / "fit.json", summary)
    return summary
