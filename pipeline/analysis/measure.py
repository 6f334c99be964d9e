"""All measurements of one trajectory, as asked by the scene's ``analysis:`` list.

:func:`measure` is pure: signals and scene in, a JSON-ready summary and the tracks out.
"""
from dataclasses import dataclass

import numpy as np

from .. import physics
from ..model_choice import with_model
from ..schema.analyses import ANALYSES
from ..physics import linearize
from .spectral import ratio_statistics
from .contact import contact_diagnostics, friction_ratio
from .frequencies import (
    FORCED_BAND, FORCED_CYCLES, START_CYCLES, forced_tracks, on_grid, ratio_by_theta, summary_of_track, window_mean,
)
from .natural import (BANDPASS_REL, NATURAL_REFINE, SEARCH_BAND, natural_summary, natural_track, stick_mask,
                      w1_resolution)
from .modes import modal_lines
from .rise import fit_rise
from ..physics.modes import plate_members

#: Names of the tracks in ``analysis.npz`` and their units.
TRACK_UNITS = {
    "t": "s", "f_forced": "Hz", "f_forced_err": "Hz", "f_forced_Fz": "Hz", "f_forced_Fz_err": "Hz",
    "f_forced_Ft": "Hz", "f_forced_Ft_err": "Hz", "amplitude_forced": "m", "window_s": "s",
    "psidot_hz": "Hz", "phidot_hz": "Hz", "ratio_psidot": "1", "f_wobble_pred": "Hz", "f_wobble_pred_b0": "Hz",
    "f_natural": "Hz", "f_natural_err": "Hz", "f_natural_pred": "Hz", "f_natural_stick_pred": "Hz",
    "amplitude_natural": "m", "theta_mean": "rad", "phidot_mean": "rad/s", "contact_t": "s", "friction_ratio": "1",
}


@dataclass
class Analysis:
    """``summary`` (JSON-ready dict, analysis.json) and ``tracks`` (arrays, analysis.npz)."""

    summary: dict
    tracks: dict


def _ratios(hz, reference, label):
    stats = ratio_statistics(hz, reference)
    return {f"ratio_{label}_median": stats["median"], f"ratio_{label}_p5": stats["p5"],
            f"ratio_{label}_p95": stats["p95"], f"correlation_{label}": stats["correlation"]}


def measure(s, scene, fs, *, analyses=ANALYSES, solver=None, contact=None):
    """Measure the forced and natural frequencies, contact diagnostics and the rise fit.

    Parameters
    ----------
    s : mapping of str to ndarray
        Trajectory signals as written by the simulate stage.
    scene : pipeline.scene.Scene
        The scene that produced them (``model: auto`` is resolved as the simulation resolved it).
    fs : float
        Sample rate of ``s``, Hz.
    analyses : sequence of str, keyword-only
        Subset of :data:`ANALYSES`.
    solver : mapping, keyword-only
        The run's record of its tolerances (``rtol`` and the per-state ``atol``: ``run.json``'s
        ``solver``, or a trajectory's ``stats``): the natural frequency is measured only where the
        mode rings well above their resolution on w1 (:func:`pipeline.analysis.natural.w1_resolution`;
        without it, wherever it rings).
    contact : mapping, keyword-only
        The run's contact record (``run.json``'s ``contact``, or a trajectory's ``contact``): under
        Coulomb contact its sliding phases join the contact diagnostics as ``sliding``.

    Returns
    -------
    Analysis
    """
    if scene.model == "auto":  # the model auto ran it with
        scene, _ = with_model(scene)
    p = physics.linearized_parameters(scene)  # the predictions linearize the deformable disk
    references = linearize.reference_frequencies(p)
    summary = {"analyses": list(analyses), "skipped": {}}
    tracks, units = {}, dict(TRACK_UNITS)
    if scene.model == "plate" and "natural" in analyses:
        summary["skipped"]["natural"] = "model plate: each member's natural line is in modes (analysis forced)"
        analyses = tuple(a for a in analyses if a != "natural")
    if scene.model != "flexible" and "natural" in analyses:
        summary["skipped"]["natural"] = (f"model '{scene.model}' has no bending mode to measure; use model: "
                                         f"flexible (or, with model: auto, list natural in analysis:)")
        analyses = tuple(a for a in analyses if a != "natural")
    want_forced = "forced" in analyses or "rise_fit" in analyses
    source = "Fz" if scene.model == "rigid" else "w1"

    if want_forced:
        try:
            tracks.update(forced_tracks(s, fs, source=source))
        except ValueError as exc:  # too short for a window of the forced frequency
            summary["skipped"].update({name: str(exc) for name in ("forced", "rise_fit") if name in analyses})
            analyses = tuple(a for a in analyses if a not in ("forced", "rise_fit"))
            want_forced = False
        else:
            tracks["ratio_psidot"] = tracks["f_forced"] / tracks["psidot_hz"]
    natural = "natural" in analyses
    band = (SEARCH_BAND[0] * min(references.values()), SEARCH_BAND[1] * max(references.values()))
    if natural:
        try:
            track = natural_track(s, fs, band)
        except ValueError as exc:  # too short, or the band lies above the sampled range
            summary["skipped"]["natural"] = str(exc)
            natural = False
    if natural:
        if not want_forced:  # the natural track's own frames are the grid
            tracks["t"] = track.t
            tracks["theta_mean"] = window_mean(s["t"], s["theta"], track.t, 0.25 * track.window_s)
            tracks["phidot_mean"] = window_mean(s["t"], s["phidot"], track.t, 0.25 * track.window_s)
        tracks["f_natural"], tracks["f_natural_err"], tracks["amplitude_natural"] = on_grid(track, tracks["t"])
    if want_forced or natural:
        wobble, bending = linearize.wobble_frequency_track(tracks["theta_mean"], tracks["phidot_mean"], p)
        if want_forced:
            tracks["f_wobble_pred"] = wobble
            tracks["f_wobble_pred_b0"], _ = linearize.wobble_frequency_track(tracks["theta_mean"],
                                                                             tracks["phidot_mean"], p, b=0.0)
        if natural:
            tracks["f_natural_pred"] = bending
            if scene.dissipation.d[0] > 0.0:  # without d1 theta' never sticks
                _, tracks["f_natural_stick_pred"] = linearize.wobble_frequency_track(
                    tracks["theta_mean"], tracks["phidot_mean"], p, hold_theta=True)

    if "forced" in analyses:
        f = tracks["f_forced"]
        against = {"ratio_psidot": tracks["psidot_hz"], "ratio_phidot": tracks["phidot_hz"],
                   "ratio_wobble_pred": tracks["f_wobble_pred"]}
        ratios = {name: f / reference for name, reference in against.items()}
        ratio_errors = {name: tracks["f_forced_err"] / reference for name, reference in against.items()}
        forced = {
            **_ratios(f, tracks["psidot_hz"], "psidot"),
            **_ratios(f, tracks["phidot_hz"], "phidot"),
            **_ratios(f, tracks["f_wobble_pred"], "wobble_pred"),
            "ratio_wobble_pred_b0_median": ratio_statistics(f, tracks["f_wobble_pred_b0"])["median"],
            "ratio_vs_theta": ratio_by_theta(tracks["theta_mean"], ratios, errors=ratio_errors),
            "from_Fz": _ratios(tracks["f_forced_Fz"], tracks["psidot_hz"], "psidot"),
            "from_Ft": _ratios(tracks["f_forced_Ft"], tracks["psidot_hz"], "psidot"),
            "frames": int(np.count_nonzero(np.isfinite(f))),
            "first_frame_s": _first_finite(tracks["t"], f),
            "source": source,
            "amplitude_m": _median(tracks["amplitude_forced"]),
            "method": (f"Gaussian-window peak track of {source} (and of Fz, |F_t|) following |psi'|/2pi: "
                       f"{FORCED_CYCLES} cycles per window ({START_CYCLES} before the first such frame), search "
                       f"band {1 - FORCED_BAND:g}-{1 + FORCED_BAND:g} x |psi'|/2pi, log-parabolic peak "
                       f"interpolation; predicted: undamped wobble of the steady motion at each frame's theta, "
                       f"with b = steady_b(theta, phi') at the frame's phi' (b = 0 for ..._b0)"),
        }
        summary["forced"] = forced
        if scene.model == "plate":
            members = plate_members(scene.disk, scene.plate.modes, scene.plate.shape)
            summary["modes"], lines = modal_lines(s, fs, members, grid=tracks["t"], wobble=(tracks["t"], tracks["f_wobble_pred"]))
            tracks.update(lines)
            units.update(dict.fromkeys(lines, "Hz"))
    if natural:
        stick = stick_mask(s["thetadot"], sign_law=scene.friction.sign, width=scene.friction.width,
                           d1=scene.dissipation.d[0])
        predicted = {"slip": _median(tracks["f_natural_pred"]),
                     "stick": _median(tracks["f_natural_stick_pred"]) if "f_natural_stick_pred" in tracks else None}
        tracker = summary_of_track(tracks["f_natural"], tracks["f_natural_err"])
        resolution_m = w1_resolution(s["w1"], solver) if solver is not None else 0.0
        summary["natural"] = {
            **natural_summary(s, fs, track, stick=stick, references=references, predicted=predicted,
                              resolution_m=resolution_m),
            "resolution_m": resolution_m,
            "predicted_hz": predicted["slip"],
            "spread_hz": tracker["spread_hz"],
            "frames": tracker["frames"],
            "amplitude_m": _median(tracks["amplitude_natural"]),
            "method": (f"median of four estimators on w1 (Gaussian-window peak track in {band[0]:.4g}-{band[1]:.4g} "
                       f"Hz, {SEARCH_BAND[0]:g} x the lowest and {SEARCH_BAND[1]:g} x the highest reference, then "
                       f"+-{100 * NATURAL_REFINE:g} %; Hilbert instantaneous frequency and mean phase advance of w1 "
                       f"band-passed to +-{100 * BANDPASS_REL:g} %; FFT peaks), each phase around its prediction; "
                       f"error: the tracker's per-frame error and half the estimators' range in quadrature; "
                       f"predicted: bending mode of the linearized steady motion with theta' free (slip) and with "
                       f"theta held (stick)"),
        }
    if "contact" in analyses:
        summary["contact"] = contact_diagnostics(s["t"], s["Fx"], s["Fy"], s["Fz"], mu=scene.mu)
        if (contact or {}).get("law") == "coulomb":
            summary["contact"]["sliding"] = {k: v for k, v in contact.items() if k != "law"}
        step = max(1, int(round(fs / 100.0)))  # the ratio at ~100 Hz is plenty for plots
        tracks["contact_t"] = s["t"][::step]
        tracks["friction_ratio"] = friction_ratio(s["Fx"][::step], s["Fy"][::step], s["Fz"][::step])
    if "rise_fit" in analyses:
        summary["rise_fit"] = fit_rise(tracks["t"], tracks["f_forced"], hz_err=tracks["f_forced_err"])
        summary.update(rate_rise_fits(s), end_of_rolling=end_of_rolling(s))
    summary["units"] = {k: v for k, v in units.items() if k in tracks}
    if not summary["skipped"]:
        del summary["skipped"]
    return Analysis(summary=summary, tracks=tracks)


#: Precession periods over which the rate fits average the sampled motion: the nutation modulates
#: the rates (by 19 % late in the motion on the toy under a constant d2, whose moment does not damp
#: it), and a fit of the raw samples bends with it.
NUTATION_PERIODS = 4.0
#: Samples the rate fits take at most (every k-th: the averaged rates are smooth); their local
#: exponents read every sample, down to the last milliseconds before t0.
RATE_FIT_SAMPLES = 4000


def rate_rise_fits(s):
    """The finite-time fits of the sampled motion itself, up to where the rolling ends.

    ``rise_fit_psidot`` and ``rise_fit_phidot`` fit |psi'|/2pi and |phi'|/2pi (Hz) as
    ``A (t0 - t)^-n``; ``rise_fit_theta`` fits 1/theta, so that its ``n`` is the exponent of
    theta ~ (t0 - t)^n (2 under constant moments or rolling resistance, 1/3 under the air
    layer: ``docs/analysis.md``), each averaged over :data:`NUTATION_PERIODS` precession periods
    about every sample. Each carries ``local_exponent`` against t0 - t. The fits leave
    out a tail where the rolling gave way (:func:`rolling_samples`): a disk whose air layer stops
    its rolling falls flat from there, and nothing rises.
    """
    end = rolling_samples(s)
    t = s["t"][:end]
    precession = np.abs(s["phidot"][:end]) / (2 * np.pi)
    # Centred windows: near the ends they narrow, since a one-sided mean of a rising rate lags it.
    half = np.minimum(0.5 * NUTATION_PERIODS / np.maximum(precession, 1e-12), np.minimum(t - t[0], t[-1] - t))

    thin = slice(None, None, max(1, end // RATE_FIT_SAMPLES))

    def fitted(x):
        """The fit of the averaged ``x`` on every ``thin``-th sample, its local exponent on them all."""
        mean = window_mean(t, x, t, half)
        return fit_rise(t[thin], mean[thin], local=(t, mean))

    return {"rise_fit_psidot": fitted(np.abs(s["psidot"][:end]) / (2 * np.pi)), "rise_fit_phidot": fitted(precession),
            "rise_fit_theta": fitted(1.0 / np.abs(s["theta"][:end]))}


def rolling_samples(s):
    """How many samples from the start the disk rolls: all of them, unless the run ends with |phi'|
    below half its largest value over the run's second half (the rolling gave way: an air layer
    stops it within a turn); then up to the last sample at that half or above. (The second half,
    not the whole run: a spun disk's precession can spike at its start and dip for seconds.)"""
    precession = np.abs(s["phidot"])
    if not precession.size:
        return 0
    late = float(np.max(precession[precession.size // 2:]))
    if precession[-1] >= 0.5 * late:
        return precession.size
    return int(np.flatnonzero(precession >= 0.5 * late)[-1]) + 1


#: Precession periods (at the last rolling sample's rate) that ``final_precession_hz`` averages.
FINAL_PERIODS = 4.0


def end_of_rolling(s):
    """Where the rolling ends, as a real disk's numbers: ``spin_time_s`` (s from the start to the
    last rolling sample, :func:`rolling_samples`), ``theta_deg`` there, ``final_precession_hz``
    (|phi'|/2pi, Hz, averaged over the last :data:`FINAL_PERIODS` periods: the nutation modulates
    it), and its peak over the rolling, ``peak_precession_hz`` at ``peak_precession_t_s`` (a spun
    disk's can come at the start)."""
    end = rolling_samples(s)
    t, precession = s["t"][:end], np.abs(s["phidot"][:end]) / (2 * np.pi)
    last = t >= t[-1] - FINAL_PERIODS / max(float(precession[-1]), 1e-12)
    k = int(np.argmax(precession))
    return {"spin_time_s": float(t[-1]), "theta_deg": float(np.degrees(s["theta"][end - 1])),
            "final_precession_hz": float(np.mean(precession[last])),
            "peak_precession_hz": float(precession[k]), "peak_precession_t_s": float(t[k])}


def _first_finite(t, x):
    good = np.isfinite(x)
    return float(t[good][0]) if good.any() else None


def _median(x):
    x = np.asarray(x, dtype=float)
    good = np.isfinite(x)
    return float(np.median(x[good])) if good.any() else None
