"""The plate model's modal coordinates: each member's forced lines and its natural line.

A member of a mode with ``n`` nodal diameters sees the contact load sweep through the plate at
the rate -psi' (the contact's material angle is -pi/2 - psi): its ``cos(n gamma)`` shape
is loaded at ``n |psi'| / 2 pi``, the *sweep* line, where an axisymmetric member (n = 0) sees
only the load's size, which the wobble modulates. Every member is searched for:

- the *wobble* line, as the forced analysis searches w1 (0.4 to 1.6 x |psi'| / 2 pi);
- for n >= 1 the *sweep* line, within ``SWEEP_BAND`` of ``n |psi'| / 2 pi`` (narrow, so
  that it keeps clear of the wobble's second harmonic near 1.6 |psi'|);
- its *natural* line, near the member's free-plate frequency (:func:`pipeline.analysis.natural.natural_track`).

Each forced line is reported against |psi'|/2pi, |phi'|/2pi and the wobble prediction, by
inclination (psi' and phi' differ by cos(theta) on a disk rolling near b = 0: 6 % at 20 deg,
nothing near the end, so the early bins tell them apart), and against the phase it would follow
if locked: the *lock* of a sweep line to psi is ``|<y e^{-i n psi}>| / <|y|>``, y the member's
coordinate band-passed around the line (analytic), 1 for a line that follows ``n psi`` exactly;
likewise its lock to phi. The locks tell psi from phi only where their phases part by a turn
or more over the run (``parting_turns``, n |max - min| of psi + phi over 2 pi).
"""
import numpy as np
from scipy import signal

from .frequencies import FORCED_BAND, forced_track, on_grid, ratio_by_theta, window_mean
from .natural import natural_track
from .spectral import ratio_statistics, track_adaptive

#: Half-width of the sweep line's search band, relative to n |psi'| / 2 pi.
SWEEP_BAND = 0.15
#: The natural line is searched in this range of the member's free-plate frequency.
NATURAL_BAND = (0.5, 2.0)
#: Half-width of the band-pass of the lock test, relative to the line.
LOCK_BAND = 0.1
#: Width of the inclination bins of a line's ratios, degrees.
BIN_DEG = 2.0


def _ratios(hz, references):
    out = {}
    for label, reference in references.items():
        stats = ratio_statistics(hz, reference)
        out[f"ratio_{label}_median"], out[f"ratio_{label}_p5"], out[f"ratio_{label}_p95"] = (
            stats["median"], stats["p5"], stats["p95"])
    return out


def phase_lock(x, fs, centre_hz, phase):
    """``|<y e^{-i phase}>| / <|y|>`` of ``x`` band-passed to ``centre_hz (1 +- LOCK_BAND)``, ``y``
    its analytic signal: 1 where the line follows ``phase`` (rad, per sample) exactly."""
    low, high = (1 - LOCK_BAND) * centre_hz, (1 + LOCK_BAND) * centre_hz
    if not 0 < low < high < 0.5 * fs or x.size < 64:
        return None
    sos = signal.butter(4, [low, high], btype="bandpass", fs=fs, output="sos")
    y = signal.hilbert(signal.sosfiltfilt(sos, x - np.mean(x)))
    size = np.mean(np.abs(y))
    return float(np.abs(np.mean(y * np.exp(-1j * phase))) / size) if size > 0 else None


def forced_line(x, fs, s, *, multiple, band, wobble=None):
    """One forced line of ``x``: its track near ``multiple |psi'| / 2 pi`` and its ratios.

    Returns ``(summary, track)``: ``forced_hz_median``, the ratios to |psi'|/2pi, |phi'|/2pi
    (and to the wobble prediction ``wobble = (t, hz)``, where given) with their 5-95 % ranges,
    ``hz_err_median`` (the frames' 1-sigma), ``amplitude_median`` (x's units) and ``frames``.
    """
    t = s["t"]
    guess = (t, np.maximum(multiple * np.abs(s["psidot"]) / (2 * np.pi), 1e-3))
    track = (forced_track(x, fs, guess) if band == FORCED_BAND else
             track_adaptive(x, fs, f_guess=guess, rel_band=band))
    half = 0.25 * np.asarray(track.window_s)
    references = {"psidot": window_mean(t, np.abs(s["psidot"]), track.t, half) / (2 * np.pi),
                  "phidot": window_mean(t, np.abs(s["phidot"]), track.t, half) / (2 * np.pi)}
    if wobble is not None:
        references["wobble"] = np.interp(track.t, *wobble, left=np.nan, right=np.nan)
    good = np.isfinite(track.hz)
    theta = window_mean(t, s["theta"], track.t, half)
    ratios = {f"ratio_{label}": track.hz / reference for label, reference in references.items()}
    errors = {f"ratio_{label}": track.hz_err / reference for label, reference in references.items()}
    summary = {"forced_hz_median": float(np.median(track.hz[good])) if good.any() else None,
               **_ratios(track.hz, references),
               "ratio_vs_theta": ratio_by_theta(theta, ratios, errors=errors, bin_deg=BIN_DEG),
               "hz_err_median": float(np.median(track.hz_err[good])) if good.any() else None,
               "amplitude_median": float(np.median(track.amplitude[good])) if good.any() else None,
               "frames": int(np.count_nonzero(good))}
    return summary, track


def modal_lines(s, fs, members, *, grid, wobble=None):
    """The forced and natural lines of every member of the plate model.

    Parameters
    ----------
    s : mapping of str to ndarray
        Trajectory signals: ``t``, ``psi``, ``phi``, ``psidot``, ``phidot``, ``Fz`` and each
        member's coordinate (``w1`` for the first).
    fs : float
        Sample rate, Hz.
    members : sequence of pipeline.physics.modes.Member
        The scene's members, in order.
    grid : ndarray, keyword-only
        Frame times (s) the line tracks are returned on (the forced analysis' frames).
    wobble : tuple of ndarray, keyword-only
        ``(t, hz)``: the wobble prediction (the forced analysis'), for the ratios to it.

    Returns
    -------
    summaries : list of dict
        One per member: ``name`` (its signal), ``mode`` ([n, s]), ``member`` (cos or sin),
        ``lines`` (``{kind: summary}`` for ``wobble`` and, n >= 1, ``sweep``, with the sweep's
        ``lock_psi`` and ``lock_phi`` and the normal force's amplitude at the same line,
        ``Fz_amplitude_median``, N), the strongest line's ``forced_hz_median``,
        ``ratio_psidot_median`` and ``ratio_wobble_median`` (``line`` names it), and ``natural_hz``
        (median of the natural track) with ``natural_spread_hz`` and ``free_hz``, the member's
        free-plate frequency.
    tracks : dict of str to ndarray
        ``f_<name>_<kind>`` and ``f_<name>_<kind>_err`` (Hz) on ``grid``, per member and line.
    """
    out, tracks, normal = [], {}, {}
    parting = float(np.ptp(s["psi"] + s["phi"])) / (2 * np.pi) if s["t"].size else 0.0
    for k, member in enumerate(members):
        name = "w1" if k == 0 else member.name
        x = s[name]
        lines = {}
        for kind, multiple, band in (("wobble", 1, FORCED_BAND), ("sweep", member.n, SWEEP_BAND))[:1 + (member.n >= 1)]:
            line, track = forced_line(x, fs, s, multiple=multiple, band=band, wobble=wobble)
            if (multiple, band) not in normal:  # the normal force's line is the same for every member
                normal[multiple, band] = forced_line(s["Fz"], fs, s, multiple=multiple, band=band)[0]["amplitude_median"]
            line["Fz_amplitude_median"] = normal[multiple, band]
            tracks[f"f_{name}_{kind}"], tracks[f"f_{name}_{kind}_err"], _ = on_grid(track, grid)
            lines[kind] = line
        if "sweep" in lines and lines["sweep"]["forced_hz_median"]:
            centre = lines["sweep"]["forced_hz_median"]
            for angle in ("psi", "phi"):  # the analytic signal turns forward: the angle's phase, signed to rise
                rising = member.n * s[angle] * np.sign(s[angle][-1] - s[angle][0])
                lines["sweep"][f"lock_{angle}"] = phase_lock(x, fs, centre, rising)
            lines["sweep"]["parting_turns"] = member.n * parting
        strongest = max(lines, key=lambda kind: lines[kind]["amplitude_median"] or 0.0)
        natural = natural_track({"w1": x}, fs, (NATURAL_BAND[0] * member.frequency_hz,
                                                NATURAL_BAND[1] * member.frequency_hz))
        good = np.isfinite(natural.hz)
        out.append({
            "name": name, "mode": [member.n, member.s], "member": member.trig, "lines": lines, "line": strongest,
            "forced_hz_median": lines[strongest]["forced_hz_median"],
            "ratio_psidot_median": lines[strongest]["ratio_psidot_median"],
            "ratio_wobble_median": lines[strongest].get("ratio_wobble_median"),
            "natural_hz": float(np.median(natural.hz[good])) if good.any() else None,
            "natural_spread_hz": float(1.4826 * np.median(np.abs(natural.hz[good] - np.median(natural.hz[good]))))
            if good.any() else None,
            "free_hz": member.frequency_hz,
        })
    return out, tracks
