"""A verdict on every claim of Villanueva & Epstein (2005), from the pipeline's own measurements.

:func:`paper_claims` is pure: the scenes' run records, analyses, trajectories and tracks in,
a JSON-ready dict out (``reports/claims.json``, the first table of ``reports/index.html``).

Each claim is one row: ``id``, ``claim`` (the paper's statement in one sentence), ``figure``,
``verdict`` (one of :data:`VERDICTS`, or None when a number it needs was not measured),
``numbers`` (the measurements behind it; :data:`NOT_MEASURED` where absent), ``units`` (the
unit of every key of ``numbers``, "1" for a pure number), ``scene`` (the scenes measured),
``decisive`` (the keys the verdict is decided on), ``why`` (one or two sentences) and ``missing``
(the keys of ``numbers`` not measured).

Verdicts follow from the numbers by the thresholds below, the same for every row:
a ratio within :data:`VALUE_TOL` of its reference holds *in value*; a correlation of at
least :data:`SHAPE_MIN_CORRELATION` holds *in shape*; a trend holds when the rank
correlation is at least :data:`MONOTONE_MIN` in size. The scenes are recognised by what they
are, not by their names: the *reference* is the pseudosteady start with dissipation on the
flexible model, its *softer twin* the scene that differs from it only in the material
(:func:`pipeline.analysis.material.material_pairs`) with a smaller E, the *nonsteady* scene the
``axis_spin`` start with dissipation, the *conservative* one the flexible pseudosteady start
without any. Where several scenes fit a role, the one named after it (``pseudosteady``,
``nonsteady``, ``conservative``) wins, then the stiffest, then the longest run.
"""
import math
import types
import warnings

import numpy as np
from scipy import stats

from ..analysis.frequencies import rigid_nutation_ratio
from ..analysis.material import compare_material, material_difference, material_pairs
from ..physics.kinematics import contact_path
from ..physics.modes import plate_members
from ..stages.common import model_used

PAPER = "R. Villanueva and M. Epstein, Vibrations of Euler's disk, Phys. Rev. E 71, 066609 (2005)"

HOLDS = "holds"
SHAPE_ONLY = "holds in shape, not in value"
FAILS = "does not hold"
UNTESTABLE = "not testable in this model"
#: The verdicts a row can get (besides None, when a number it needs is missing).
VERDICTS = (HOLDS, SHAPE_ONLY, FAILS, UNTESTABLE)
#: What ``numbers`` holds for a measurement that could not be made.
NOT_MEASURED = "not measured"

#: A ratio within this relative distance of its reference holds in value.
VALUE_TOL = 0.05
#: A Pearson correlation at least this high holds in shape.
SHAPE_MIN_CORRELATION = 0.99
#: A Spearman rank correlation at least this large in size is a monotone trend.
MONOTONE_MIN = 0.9
#: A frequency track with fewer finite frames is not measured.
MIN_FRAMES = 5
#: Forced oscillation of w1 at least this fraction of its static sag counts as vibration
#: (the integration tolerance is 1e-10 relative: anything above 1e-3 is the motion's own).
VIBRATION_MIN = 1e-3
#: Two frequencies are distinct when the natural one is at least this many times the
#: largest forced one.
SEPARATION_MIN = 3.0
#: "Much weaker": the natural amplitude at most this fraction of the forced one (-14 dB).
WEAK_MAX = 0.2
#: "Damped": the bending mode's late ringing at most this fraction of its ringing at the start.
DAMPED_MAX = 0.1
#: "Grows": the friction force's last tenth of the run at least this many times its first tenth.
GROWTH_MIN = 2.0
#: "Roughly circular": every revolution of P within this rms radial distance of its fitted
#: circle, relative to the radius.
ROUNDNESS_MAX = 0.05
#: ... and the fitted centres of all revolutions within this fraction of the radius of the first.
CENTRE_DRIFT_MAX = 0.1
#: "Vibrates more": the softer disk's forced amplitude at least this many times the stiffer's.
LOUDER_MIN = 1.1
#: "Tracks as in the pseudosteady run": at least this fraction of the nonsteady frames (those
#: within the reference's range of theta) after which every frame agrees in value.
TRACKED_MIN_FRACTION = 0.5

#: The bending mode's start ringing is its largest per-period envelope within this time, s.
RING_START_S = 0.25
#: Friction growth is measured on this many equal windows of the run.
GROWTH_WINDOWS = 10
#: Lift-off is looked for over this last fraction of the run (the small angles).
LATE_FRACTION = 0.25
#: Rolling resistance of steel on steel as a lever arm, m (~0.5 mm or less).
STEEL_ROLLING_LEVER_M = 5e-4
#: Scene keys in which the reference's sliding twin may differ from it: the contact law, and what the
#: later stages read (the motion is the same until the contact slides).
CONTACT_TWIN_KEYS = ("contact", "analysis", "audio")
#: ...and the reference with the plate's own modes, the same but for these keys (and its sign law:
#: the plate model runs the exact one at a fourteenth of the smooth law's cost).
PLATE_TWIN_KEYS = ("model", "plate", "friction", "analysis", "audio")
#: A sweep line is locked to n psi' when its median over |psi'|/2pi lies within this share of n
#: and n sits inside its 5-95 % range.
LOCK_TOLERANCE = 0.01
#: Slipping "ends the motion abruptly" when it brings the stop forward by at least this share of the run.
ABRUPT_MIN = 0.01

THRESHOLDS = {
    "VALUE_TOL": (VALUE_TOL, "a ratio within this relative distance of its reference holds in value"),
    "SHAPE_MIN_CORRELATION": (SHAPE_MIN_CORRELATION, "a Pearson correlation at least this high holds in shape"),
    "MONOTONE_MIN": (MONOTONE_MIN, "a Spearman rank correlation at least this large in size is a monotone trend"),
    "MIN_FRAMES": (MIN_FRAMES, "a frequency track needs at least this many finite frames"),
    "VIBRATION_MIN": (VIBRATION_MIN, "forced oscillation of w1 over its static sag, at least"),
    "SEPARATION_MIN": (SEPARATION_MIN, "natural over the largest forced frequency, at least"),
    "WEAK_MAX": (WEAK_MAX, "natural over forced amplitude, at most ('much weaker')"),
    "DAMPED_MAX": (DAMPED_MAX, "late over start ringing of the bending mode, at most ('damped')"),
    "GROWTH_MIN": (GROWTH_MIN, "friction force, last over first tenth of the run, at least ('grows')"),
    "ROUNDNESS_MAX": (ROUNDNESS_MAX, "rms radial residual of P about each revolution's circle over its radius, "
                                     "at most"),
    "CENTRE_DRIFT_MAX": (CENTRE_DRIFT_MAX, "drift of the revolutions' centres over the radius, at most"),
    "LOUDER_MIN": (LOUDER_MIN, "softer over stiffer forced amplitude, at least ('vibrates more')"),
    "TRACKED_MIN_FRACTION": (TRACKED_MIN_FRACTION,
                             "share of the nonsteady frames from which on it agrees with the reference, at least"),
    "ABRUPT_MIN": (ABRUPT_MIN, "stop brought forward by Coulomb contact, share of the rolling run's, at least "
                               "('slipping ends the motion')"),
}

STRUCTURAL_NOTES = (
    "psi is a cyclic coordinate and the shape function f = 1 - (X^2 + Y^2)/R^2 is axisymmetric, so in this "
    "one-mode model no frequency can be set by psi' itself: the load's sweep through the material at -psi' "
    "is invisible to an axisymmetric mode.",
)


def paper_claims(runs, *, comparisons=()):
    """Every claim of the paper with its verdict and the numbers behind it.

    Parameters
    ----------
    runs : mapping of str to mapping
        Scene name -> ``{"run": run.json dict, "analysis": analysis.json dict or None,
        "trajectory": mapping of signal arrays (SI units, as in trajectory.npz) or None,
        "tracks": mapping of arrays (as in analysis.npz) or None}``; the last three may
        also be absent.
    comparisons : sequence of dict, keyword-only
        Material comparisons (:func:`pipeline.stages.compare.run_compare` results); the
        softer twin's is computed from the tracks when it is not among them.

    Returns
    -------
    dict
        ``paper``, ``scenes`` (role -> scene name or None: ``reference``, ``softer``,
        ``nonsteady``, ``conservative``), ``thresholds`` (name -> ``{"value", "rule"}``),
        ``claims`` (the rows, see the module docstring), ``verdicts`` (id -> verdict, for
        ``dvc metrics``), ``structural_facts`` (``notes``: sentences; ``numbers``, ``units``,
        ``scene``) and ``verdict_counts``.
    """
    runs = {name: entry for name, entry in runs.items() if entry.get("run") and "scene" in entry["run"]}
    roles = identify_scenes(runs)
    ctx = _Context(runs, roles, list(comparisons))
    rows = [build(ctx) for build in _CLAIMS]
    counts = {v: sum(r["verdict"] == v for r in rows) for v in VERDICTS}
    counts["null"] = sum(r["verdict"] is None for r in rows)
    return {
        "paper": PAPER,
        "scenes": roles,
        "thresholds": {name: {"value": value, "rule": rule} for name, (value, rule) in THRESHOLDS.items()},
        "claims": rows,
        "verdicts": {row["id"]: row["verdict"] for row in rows},
        "structural_facts": _structural_facts(ctx),
        "verdict_counts": counts,
    }


def identify_scenes(runs):
    """The role of each scene: reference, softer twin, sliding twin (the reference under Coulomb
    contact), nonsteady, conservative; all but the sliding twin roll, as the paper's disk does.

    Parameters
    ----------
    runs : mapping of str to mapping
        As for :func:`paper_claims` (only ``run["scene"]`` and ``run["t_stop_s"]`` are read).

    Returns
    -------
    dict of str to (str or None)
    """
    scenes = {name: entry["run"]["scene"] for name, entry in runs.items()}

    def pick(role, names):
        names = list(names)
        if not names:
            return None
        return min(names, key=lambda n: (n != role, -scenes[n]["disk"]["E"],
                                         -(runs[n]["run"].get("t_stop_s") or 0.0), list(scenes).index(n)))

    flexible = [n for n, entry in runs.items() if model_used(entry["run"]) == "flexible"
                and (scenes[n].get("contact") or {}).get("law", "rolling") == "rolling"]  # the paper's model
    lossy = [n for n in flexible if _dissipative(scenes[n])]
    reference = pick("pseudosteady", (n for n in lossy if scenes[n]["initial"]["kind"] == "pseudosteady"))
    softer = None
    if reference is not None:
        twins = [b if a == reference else a for a, b in material_pairs(list(scenes.items()))
                 if reference in (a, b)]
        twins = [n for n in twins if scenes[n]["disk"]["E"] < scenes[reference]["disk"]["E"]]
        softer = twins[0] if twins else None
    sliding = None
    if reference is not None:  # the reference under Coulomb contact: the motion the same but for the contact
        twins = [n for n in scenes if n != reference and (scenes[n].get("contact") or {}).get("law") == "coulomb"
                 and all(path.split(".")[0] in CONTACT_TWIN_KEYS
                         for path in material_difference(scenes[reference], scenes[n]))]
        sliding = twins[0] if twins else None
    plate = None
    if reference is not None:  # the reference with the plate's own modes: the motion the same but for the model
        twins = [n for n in scenes if model_used(runs[n]["run"]) == "plate"
                 and all(path.split(".")[0] in PLATE_TWIN_KEYS
                         for path in material_difference(scenes[reference], scenes[n]))]
        plate = twins[0] if twins else None
    return {
        "reference": reference,
        "softer": softer,
        "sliding": sliding,
        "plate": plate,
        "nonsteady": pick("nonsteady", (n for n in lossy if scenes[n]["initial"]["kind"] == "axis_spin")),
        "conservative": pick("conservative", (n for n in flexible if not _dissipative(scenes[n])
                                              and scenes[n]["initial"]["kind"] == "pseudosteady")),
    }


def path_roundness(phi, x, y):
    """Circle fits of a path, one per complete revolution of phi.

    Parameters
    ----------
    phi : ndarray, shape (n,)
        Heading angle, rad (P goes round once per turn of phi).
    x, y : ndarray, shape (n,)
        The path, m.

    Returns
    -------
    dict
        ``revolutions``; ``roundness_max`` and ``roundness_median`` (rms radial residual
        over radius, per revolution); ``radius_first_m``, ``radius_last_m``,
        ``radius_spread`` ((max - min) / median); ``centre_drift_m`` (largest distance of
        a revolution's centre from the first's); values None when no revolution is complete.
    """
    phi = np.unwrap(np.asarray(phi, dtype=float))
    turn = np.floor(np.abs(phi - phi[0]) / (2.0 * np.pi)).astype(int)
    fits = []
    for k in range(int(turn.max())):
        use = turn == k
        if np.count_nonzero(use) >= 8:
            fits.append(_circle_fit(x[use], y[use]))
    if not fits:
        return {"revolutions": 0, "roundness_max": None, "roundness_median": None, "radius_first_m": None,
                "radius_last_m": None, "radius_spread": None, "centre_drift_m": None}
    cx, cy, r, rms = (np.array(column) for column in zip(*fits))
    return {"revolutions": len(fits), "roundness_max": float(np.max(rms / r)),
            "roundness_median": float(np.median(rms / r)), "radius_first_m": float(r[0]),
            "radius_last_m": float(r[-1]), "radius_spread": float(np.ptp(r) / np.median(r)),
            "centre_drift_m": float(np.max(np.hypot(cx - cx[0], cy - cy[0])))}


def natural_ringdown(t, w1, natural_hz, *, start_s=RING_START_S):
    """The bending mode's ringing envelope at the start and late in the run.

    w1 minus its mean over one period of the mode (which removes the sag and the slow forced
    vibration and keeps the mode) gives, per period, the largest excursion: the envelope.

    Parameters
    ----------
    t, w1 : ndarray, shape (n,)
        Uniform sample times (s) and the bending amplitude (m).
    natural_hz : float
        The mode's frequency, Hz.
    start_s : float, keyword-only
        The start ringing is the envelope's largest value within this time, s.

    Returns
    -------
    dict
        ``start_m`` and ``late_m`` (median envelope over the run's second half), m; both None
        when the run is shorter than 4 periods.
    """
    t, w1 = np.asarray(t, dtype=float), np.asarray(w1, dtype=float)
    if t.size < 2 or not _finite(natural_hz) or natural_hz <= 0:
        return {"start_m": None, "late_m": None}
    period = int(round(1.0 / ((t[1] - t[0]) * natural_hz)))
    if period < 3 or t.size < 4 * period:
        return {"start_m": None, "late_m": None}
    mean = np.convolve(w1, np.ones(period) / period, mode="valid")
    offset = period // 2
    ringing = np.abs(w1[offset:offset + mean.size] - mean)
    k = ringing.size // period
    envelope = ringing[:k * period].reshape(k, period).max(axis=1)
    tk = t[offset:offset + k * period].reshape(k, period).mean(axis=1)
    early = tk <= t[0] + start_s
    return {"start_m": float(envelope[early].max() if early.any() else envelope[0]),
            "late_m": float(np.median(envelope[tk >= 0.5 * (t[0] + t[-1])]))}


# -- internals -------------------------------------------------------------------------------

def _dissipative(scene):
    diss = scene.get("dissipation") or {}
    return (any(abs(float(d)) > 0 for d in diss.get("d", ()))
            or any(float(diss.get(key) or 0.0) > 0 for key in ("beta", "rolling_resistance", "air_viscosity")))


def _mass(scene):
    disk = scene["disk"]
    return disk["rho"] * disk["c"] * math.pi * disk["R"] ** 2


def _circle_fit(x, y):
    """Algebraic (Kasa) circle fit: centre, radius and rms radial residual, m."""
    design = np.column_stack([x, y, np.ones_like(x)])
    (bx, by, c), *_ = np.linalg.lstsq(design, x ** 2 + y ** 2, rcond=None)
    cx, cy = 0.5 * bx, 0.5 * by
    r = math.sqrt(max(c + cx ** 2 + cy ** 2, 0.0))
    rms = float(np.sqrt(np.mean((np.hypot(x - cx, y - cy) - r) ** 2)))
    return cx, cy, r, rms


def _finite(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _rank_correlation(x, y):
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    use = np.isfinite(x) & np.isfinite(y)
    if np.count_nonzero(use) < MIN_FRAMES or np.ptp(x[use]) == 0 or np.ptp(y[use]) == 0:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rho = stats.spearmanr(x[use], y[use])[0]
    return float(rho) if np.isfinite(rho) else None


def _median(x):
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.median(x)) if x.size else None


def _ratio(a, b):
    return a / b if _finite(a) and _finite(b) and b != 0 else None


def _shape_value(ratio, correlation):
    """The verdict of a ratio to a reference and the correlation with it."""
    if correlation < SHAPE_MIN_CORRELATION:
        return FAILS
    return HOLDS if abs(ratio - 1.0) <= VALUE_TOL else SHAPE_ONLY


def _g(value, digits=3):
    return f"{value:.{digits}g}" if _finite(value) else NOT_MEASURED


class _Context:
    """The scenes by role, with access to their analysis blocks and arrays that tolerates absence."""

    def __init__(self, runs, roles, comparisons):
        self.runs, self.roles, self.comparisons = runs, roles, comparisons

    def entry(self, role):
        name = self.roles.get(role)
        return None if name is None else self.runs[name]

    def block(self, role, *path):
        node = (self.entry(role) or {}).get("analysis") or {}
        for key in path:
            node = node.get(key) if isinstance(node, dict) else None
            if node is None:
                return {}
        return node

    def arrays(self, role, kind, keys=()):
        """The role's ``trajectory`` or ``tracks``, or None when absent or lacking any of ``keys``."""
        arrays = (self.entry(role) or {}).get(kind)
        return arrays if arrays is not None and all(k in arrays for k in keys) else None

    def scene(self, role):
        entry = self.entry(role)
        return None if entry is None else entry["run"]["scene"]

    def need(self, role, text):
        """``text`` (what a row needs of the scene) when the scene exists, else why it does not."""
        return text if self.roles.get(role) is not None else _no_scene(role)


class _Row:
    """One claim's numbers, units and verdict."""

    def __init__(self, ident, claim, figure, scenes):
        self.ident, self.claim, self.figure = ident, claim, figure
        self.scenes = [s for s in scenes if s is not None]
        self.numbers, self.units, self.missing, self.decisive = {}, {}, [], []

    def put(self, key, value, unit="1", *, optional=False):
        """Record a number (None or non-finite -> not measured, unless ``optional``: then skipped)."""
        if isinstance(value, (np.floating, np.integer)):
            value = value.item()
        if value is None or (isinstance(value, float) and not math.isfinite(value)):
            if optional:
                return None
            self.numbers[key] = NOT_MEASURED
            self.missing.append(key)
            self.units[key] = unit
            return None
        self.numbers[key] = value
        self.units[key] = unit
        return value

    def done(self, verdict, why):
        assert verdict is None or verdict in VERDICTS
        return {"id": self.ident, "claim": self.claim, "figure": self.figure, "verdict": verdict,
                "numbers": self.numbers, "units": self.units, "decisive": self.decisive, "scene": self.scenes,
                "why": why, "missing": self.missing}

    def lacking(self, needed, context=""):
        """The null-verdict row when any of ``needed`` (the verdict's inputs) is not measured, else None."""
        self.decisive = list(needed)
        absent = [k for k in needed if k in self.missing or k not in self.numbers]
        if not absent:
            return None
        why = f"Not measured: {', '.join(absent)}" + (f" ({context})" if context else "") + "; no verdict."
        return self.done(None, why)


def _no_scene(role):
    return {"reference": "no pseudosteady-start scene with dissipation on the flexible model",
            "softer": "no scene that differs from the reference only in the material, with a smaller E",
            "nonsteady": "no axis_spin-start scene with dissipation on the flexible model"}[role]


def _claim_vibrations(ctx):
    row = _Row("1", "In the deformable model, vibrations of the disk are initiated: w1 oscillates about its "
               "static sag.", "Fig. 3", [ctx.roles["reference"]])
    forced = ctx.block("reference", "forced")
    traj = ctx.arrays("reference", "trajectory", ("w1",))
    sag = _median(traj["w1"]) if traj is not None else None
    amp = row.put("forced_amplitude_m", forced.get("amplitude_m"), "m")
    frames = row.put("forced_frames", forced.get("frames"))
    row.put("sag_m", sag, "m")
    rel = row.put("forced_amplitude_over_sag", _ratio(amp, abs(sag)) if sag else None)
    lacking = row.lacking(["forced_amplitude_m", "forced_frames", "sag_m", "forced_amplitude_over_sag"],
                          ctx.need("reference", "needs the reference's forced analysis and trajectory"))
    if lacking:
        return lacking
    verdict = HOLDS if frames >= MIN_FRAMES and rel >= VIBRATION_MIN else FAILS
    return row.done(verdict, f"w1 sags to {_g(sag)} m under the contact load and oscillates about it at the "
                             f"forced frequency with {_g(amp)} m ({_g(100 * rel, 2)} % of the sag), tracked in "
                             f"{frames} frames.")


def _claim_two_frequencies(ctx):
    row = _Row("2", "w1 shows two prevalent frequencies: a forced frequency and the much higher natural "
               "frequency of the disk.", "Fig. 3 (and a short-time plot not shown)", [ctx.roles["reference"]])
    forced, natural = ctx.block("reference", "forced"), ctx.block("reference", "natural")
    tracks = ctx.arrays("reference", "tracks", ("f_forced",))
    f_max = None
    if tracks is not None:
        f = np.asarray(tracks["f_forced"], dtype=float)
        f_max = float(np.nanmax(f)) if np.isfinite(f).any() else None
    row.put("forced_frames", forced.get("frames"))
    row.put("forced_hz_max", f_max, "Hz")
    row.put("natural_frames", natural.get("frames"))
    row.put("natural_hz", natural.get("hz"), "Hz", optional=True)
    row.put("natural_hz_err", natural.get("hz_err"), "Hz", optional=True)
    hz = row.put("natural_slip_hz", natural.get("slip_hz"), "Hz")
    predicted = row.put("natural_slip_predicted_hz", natural.get("slip_predicted_hz"), "Hz")
    for key in ("rolling_hz", "rim_held_hz", "free_hz", "stick_hz"):
        row.put(f"natural_{key}", natural.get(key), "Hz", optional=True)
    separation = row.put("natural_over_forced_max", _ratio(hz, f_max))
    match = row.put("natural_over_predicted", _ratio(hz, predicted))
    lacking = row.lacking(["forced_frames", "natural_frames", "natural_over_forced_max", "natural_over_predicted"],
                          ctx.need("reference", "needs the reference's forced and natural analyses"))
    if lacking:
        return lacking
    frames = min(row.numbers["forced_frames"], row.numbers["natural_frames"])
    two = frames >= MIN_FRAMES and separation >= SEPARATION_MIN
    if not two:
        verdict = FAILS
    else:
        verdict = HOLDS if abs(match - 1.0) <= VALUE_TOL else SHAPE_ONLY
    return row.done(verdict, f"The forced line rises to {_g(f_max)} Hz; the natural line, while theta' slips, sits "
                             f"at {_g(hz, 4)} Hz, {_g(separation)} times higher and {_g(match, 4)} of the model's "
                             f"linearized bending mode ({_g(predicted, 4)} Hz).")


def _claim_rise(ctx):
    row = _Row("3", "The forced frequency increases as the inclination theta decreases.", "Figs. 3-4",
               [ctx.roles["reference"]])
    tracks = ctx.arrays("reference", "tracks", ("f_forced", "theta_mean"))
    rho = first = last = th_first = th_last = None
    if tracks is not None:
        f, th = np.asarray(tracks["f_forced"], dtype=float), np.asarray(tracks["theta_mean"], dtype=float)
        good = np.flatnonzero(np.isfinite(f) & np.isfinite(th))
        if good.size >= MIN_FRAMES:
            rho = _rank_correlation(f, th)
            first, last = float(f[good[0]]), float(f[good[-1]])
            th_first, th_last = math.degrees(th[good[0]]), math.degrees(th[good[-1]])
    row.put("rank_correlation_forced_theta", rho)
    row.put("forced_hz_first", first, "Hz")
    row.put("forced_hz_last", last, "Hz")
    row.put("theta_first_deg", th_first, "deg")
    row.put("theta_last_deg", th_last, "deg")
    rise = ctx.block("reference", "rise_fit")
    row.put("rise_fit_n", rise.get("n"), optional=True)
    row.put("rise_fit_n_err", rise.get("n_err"), optional=True)
    row.put("rise_fit_t0_s", rise.get("t0"), "s", optional=True)
    spread = rise.get("window_spread") or {}
    row.put("rise_fit_n_range", spread.get("n_range"), optional=True)
    row.put("rise_fit_t0_range_s", spread.get("t0_range"), "s", optional=True)
    row.put("rise_fit_t0_beyond_data_s", rise.get("t0_beyond_data_s"), "s", optional=True)
    lacking = row.lacking(["rank_correlation_forced_theta", "forced_hz_first", "forced_hz_last"],
                          ctx.need("reference", "needs the reference's forced track (analysis.npz)"))
    if lacking:
        return lacking
    verdict = HOLDS if rho <= -MONOTONE_MIN and last > first else FAILS
    return row.done(verdict, f"From theta = {_g(th_first)} to {_g(th_last)} deg the forced frequency goes from "
                             f"{_g(first)} to {_g(last)} Hz; its rank correlation with theta is {_g(rho, 4)}.")


def _claim_psidot(ctx):
    row = _Row("4", "The forced frequency arises from the rate of change of the contact point's material position "
               "gamma_p = -psi: psi' correlates very well with it (read as equal: 'corresponds with the angular "
               "velocity of the contact point').", "Figs. 3-4", [ctx.roles["reference"]])
    forced = ctx.block("reference", "forced")
    ratio = row.put("ratio_psidot_median", forced.get("ratio_psidot_median"))
    row.put("ratio_psidot_p5", forced.get("ratio_psidot_p5"))
    row.put("ratio_psidot_p95", forced.get("ratio_psidot_p95"))
    corr = row.put("correlation_psidot", forced.get("correlation_psidot"))
    row.put("ratio_phidot_median", forced.get("ratio_phidot_median"), optional=True)
    wobble = row.put("ratio_wobble_pred_median", forced.get("ratio_wobble_pred_median"), optional=True)
    row.put("ratio_over_rigid_nutation_median", _nutation_ratio(ctx.arrays("reference", "tracks")), optional=True)
    by_theta = forced.get("ratio_vs_theta")
    if by_theta:
        row.numbers["ratio_vs_theta"] = by_theta
        row.units["ratio_vs_theta"] = "list of {theta_deg: deg, ratio_*: 1, frames: 1}"
    lacking = row.lacking(["ratio_psidot_median", "correlation_psidot"],
                          ctx.need("reference", "needs the reference's forced analysis"))
    if lacking:
        return lacking
    verdict = _shape_value(ratio, corr)
    why = (f"The forced frequency over |psi'|/2pi is {_g(ratio)} (5-95 %: {_g(row.numbers['ratio_psidot_p5'])}-"
           f"{_g(row.numbers['ratio_psidot_p95'])}) with correlation {_g(corr, 6)}: ")
    why += {HOLDS: "they are equal and move together.",
            SHAPE_ONLY: "they move together, but psi' is not the frequency",
            FAILS: "they do not move together."}[verdict]
    if verdict == SHAPE_ONLY:
        why += (f"; it is the wobble ({_g(wobble)} of the model's linearized wobble)." if wobble is not None
                else ".")
    return row.done(verdict, why)


def _claim_psidot_rim(ctx):
    row = _Row("4b", "With the plate's own rim modes in the model (the paper's future work), a line locked to psi' "
               "appears: the contact load sweeps through the material at -psi' and drives the modes with nodal "
               "diameters.", "Sec. IV (future work)", [ctx.roles["reference"], ctx.roles["plate"]])
    twin = ctx.entry("plate")
    if ctx.roles["reference"] is None:
        return row.done(None, f"Not measured: {_no_scene('reference')}; no verdict.")
    if twin is None:
        return row.done(UNTESTABLE, "No scene runs the reference with model plate: in the one-mode model psi is "
                                    "cyclic and the mode axisymmetric, so no line can follow psi' (4).")
    modes = (twin.get("analysis") or {}).get("modes") or []
    wobble = next((m["lines"]["wobble"] for m in modes if m["name"] == "w1"), {})
    fz_wobble = row.put("Fz_wobble_amplitude_N", wobble.get("Fz_amplitude_median"), "N")
    locked = []
    for member in modes:
        sweep = member["lines"].get("sweep")
        if not sweep or sweep.get("ratio_psidot_median") is None:
            continue
        n, key = member["mode"][0], member["name"]
        ratio = row.put(f"{key}_sweep_over_psidot", sweep["ratio_psidot_median"])
        low, high = sweep["ratio_psidot_p5"], sweep["ratio_psidot_p95"]
        row.put(f"{key}_sweep_over_psidot_p5", low)
        row.put(f"{key}_sweep_over_psidot_p95", high)
        row.put(f"{key}_sweep_over_phidot", sweep.get("ratio_phidot_median"))
        early = (sweep.get("ratio_vs_theta") or [{}])[0]
        row.put(f"{key}_earliest_theta_deg", early.get("theta_deg"), "deg", optional=True)
        row.put(f"{key}_earliest_over_psidot", early.get("ratio_psidot"), optional=True)
        row.put(f"{key}_earliest_over_psidot_err", early.get("ratio_psidot_err"), optional=True)
        row.put(f"{key}_earliest_over_phidot", early.get("ratio_phidot"), optional=True)
        row.put(f"{key}_earliest_over_phidot_err", early.get("ratio_phidot_err"), optional=True)
        row.put(f"{key}_amplitude_m", sweep.get("amplitude_median"), "m")
        fz = row.put(f"{key}_Fz_amplitude_N", sweep.get("Fz_amplitude_median"), "N")
        if abs(ratio - n) <= LOCK_TOLERANCE * n and low <= n <= high:
            locked.append((member, n, fz))
    lacking = row.lacking(["Fz_wobble_amplitude_N"], "needs the plate twin's modes analysis")
    if lacking:
        return lacking
    if not locked:
        return row.done(FAILS, "No member's sweep line follows n |psi'|/2pi within "
                               f"{100 * LOCK_TOLERANCE:g} % with n inside its 5-95 % range.")
    member, n, fz = locked[0]
    key = member["name"]
    share = row.put("Fz_sweep_over_wobble", _ratio(fz, fz_wobble))
    heard = row.put("modal_sound_sweep_over_wobble", _modal_velocity_ratio(twin["run"]["scene"], modes, key),
                    optional=True)
    sweep_hz = row.put(f"{key}_sweep_hz_median", member["lines"]["sweep"].get("forced_hz_median"), "Hz",
                       optional=True)
    early = (member["lines"]["sweep"].get("ratio_vs_theta") or [{}])[0]
    apart = ""
    if early.get("ratio_phidot") is not None:
        apart = (f"; at theta = {_g(early['theta_deg'])} deg it is {_g(early['ratio_psidot'], 4)} +- "
                 f"{_g(early['ratio_psidot_err'], 2)} x |psi'| against {_g(early['ratio_phidot'], 4)} +- "
                 f"{_g(early['ratio_phidot_err'], 2)} x |phi'|, so psi', not phi', sets it")
    return row.done(HOLDS, (
        f"In {ctx.roles['plate']}, the ({member['mode'][0]},{member['mode'][1]}) members carry a line at "
        f"{_g(row.numbers[f'{key}_sweep_over_psidot'], 5)} x |psi'|/2pi (5-95 %: "
        f"{_g(row.numbers[f'{key}_sweep_over_psidot_p5'], 4)}-{_g(row.numbers[f'{key}_sweep_over_psidot_p95'], 4)}): "
        f"{n} psi', the load's sweep{apart}. It reaches Fz at {_g(100 * share, 2)} % of the wobble line's amplitude "
        f"({_g(fz, 3)} N against {_g(fz_wobble, 3)} N)"
        + (f", and the modal sound (audio/modal.wav) at {_g(heard, 3)} x the wobble line's surface velocity, at "
           f"{_g(sweep_hz, 3)} Hz (median){', below hearing' if sweep_hz < 20.0 else ''}"
           if heard is not None and sweep_hz is not None else "")
        + "; the dominant line of w1 and Fz stays the wobble, so the paper's reading of its forced frequency as "
        "psi' (4) still does not hold."))


def _modal_velocity_ratio(scene, modes, key):
    """The modal render's velocity at member ``key``'s sweep line over the first member's at its wobble
    line: 2 pi f x amplitude x sqrt(c_k / m) each (:func:`pipeline.audio.renders.render_modal`'s weights)."""
    try:
        members = plate_members(types.SimpleNamespace(**scene["disk"]), [tuple(m) for m in scene["plate"]["modes"]],
                                scene["plate"]["shape"])
    except (KeyError, TypeError, ValueError):
        return None
    weight = {("w1" if k == 0 else m.name): math.sqrt(m.mass) for k, m in enumerate(members)}
    lines = {m["name"]: m["lines"] for m in modes}

    def velocity(name, kind):
        line = lines.get(name, {}).get(kind) or {}
        f, a = line.get("forced_hz_median"), line.get("amplitude_median")
        return None if f is None or a is None or name not in weight else 2 * math.pi * f * a * weight[name]

    return _ratio(velocity(key, "sweep"), velocity("w1", "wobble"))


def _nutation_ratio(tracks):
    """Median of the forced frequency over the rigid nutation sqrt((3 + sin^2 theta)/5) |phi'|/2pi."""
    if tracks is None or not {"f_forced", "theta_mean", "phidot_hz"} <= set(tracks):
        return None
    nutation = rigid_nutation_ratio(np.asarray(tracks["theta_mean"])) * np.asarray(tracks["phidot_hz"])
    with np.errstate(divide="ignore", invalid="ignore"):
        return _median(np.asarray(tracks["f_forced"]) / nutation)


def _claim_natural_weak(ctx):
    row = _Row("5", "The natural frequency is much weaker than the forced one, and further mitigated by the "
               "structural damping.", "Fig. 3 (text)", [ctx.roles["reference"], ctx.roles["nonsteady"]])
    forced, natural = ctx.block("reference", "forced"), ctx.block("reference", "natural")
    row.put("natural_amplitude_m", natural.get("amplitude_m"), "m")
    row.put("forced_amplitude_m", forced.get("amplitude_m"), "m")
    weak = row.put("natural_over_forced_amplitude", _ratio(natural.get("amplitude_m"), forced.get("amplitude_m")))
    row.put("nonsteady_natural_over_forced_amplitude",
            _ratio(ctx.block("nonsteady", "natural").get("amplitude_m"),
                   ctx.block("nonsteady", "forced").get("amplitude_m")), optional=True)
    ring = _ringdown(ctx, "reference")
    row.put("ring_start_m", ring["start_m"], "m")
    row.put("ring_late_m", ring["late_m"], "m")
    damped = row.put("ring_late_over_start", _ratio(ring["late_m"], ring["start_m"]))
    control = _ringdown(ctx, "conservative")
    control = row.put("conservative_ring_late_over_start", _ratio(control["late_m"], control["start_m"]),
                      optional=True)
    lacking = row.lacking(["natural_over_forced_amplitude", "ring_late_over_start"],
                          ctx.need("reference", "needs the reference's analyses and trajectory"))
    if lacking:
        return lacking
    verdict = HOLDS if weak <= WEAK_MAX and damped <= DAMPED_MAX else FAILS
    why = (f"The natural amplitude is {_g(weak, 2)} of the forced one; the mode's ringing from the unbent start "
           f"({_g(row.numbers['ring_start_m'])} m) falls to {_g(row.numbers['ring_late_m'])} m ({_g(damped, 2)} "
           f"of it)")
    if control is not None:
        why += f", where without dissipation ({ctx.roles['conservative']}) it keeps {_g(control, 3)} of it"
    return row.done(verdict, why + ".")


def _ringdown(ctx, role):
    traj, hz = ctx.arrays(role, "trajectory", ("t", "w1")), ctx.block(role, "natural").get("hz")
    if traj is None or not _finite(hz):
        return {"start_m": None, "late_m": None}
    return natural_ringdown(traj["t"], traj["w1"], hz)


def _claim_forces(ctx):
    row = _Row("6", "The friction and normal reaction forces oscillate at the forced frequency, which increases "
               "with time.", "Figs. 5-6", [ctx.roles["reference"]])
    forced = ctx.block("reference", "forced")
    tracks = ctx.arrays("reference", "tracks")
    w1_ratio = forced.get("ratio_psidot_median")
    for name in ("Fz", "Ft"):
        block = forced.get(f"from_{name}") or {}
        row.put(f"{name}_ratio_psidot_median", block.get("ratio_psidot_median"), optional=True)
        same = rising = None
        if tracks is not None and {f"f_forced_{name}", "f_forced", "t"} <= set(tracks):
            with np.errstate(divide="ignore", invalid="ignore"):
                same = _median(np.asarray(tracks[f"f_forced_{name}"]) / np.asarray(tracks["f_forced"]))
            rising = _rank_correlation(tracks[f"f_forced_{name}"], tracks["t"])
        elif _finite(block.get("ratio_psidot_median")) and _finite(w1_ratio):
            same = block["ratio_psidot_median"] / w1_ratio
        row.put(f"{name}_over_w1_forced_median", same)
        row.put(f"{name}_rank_correlation_time", rising)
    lacking = row.lacking(["Fz_over_w1_forced_median", "Ft_over_w1_forced_median", "Fz_rank_correlation_time",
                           "Ft_rank_correlation_time"],
                          ctx.need("reference", "needs the reference's force tracks (analysis.npz)"))
    if lacking:
        return lacking
    n = row.numbers
    ok = all(abs(n[f"{k}_over_w1_forced_median"] - 1.0) <= VALUE_TOL and n[f"{k}_rank_correlation_time"] >= MONOTONE_MIN
             for k in ("Fz", "Ft"))
    return row.done(HOLDS if ok else FAILS,
                    f"The tracks of Fz and |F_t| run at {_g(n['Fz_over_w1_forced_median'], 5)} and "
                    f"{_g(n['Ft_over_w1_forced_median'], 5)} of w1's forced frequency; their rank correlations "
                    f"with time are {_g(n['Fz_rank_correlation_time'], 4)} and {_g(n['Ft_rank_correlation_time'], 4)}.")


def _window_means(t, x, n):
    edges = np.linspace(t[0], t[-1], n + 1)
    index = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, n - 1)
    return np.bincount(index, weights=x, minlength=n) / np.maximum(np.bincount(index, minlength=n), 1)


def _slip_onsets(row, contact):
    for mu, onset in (contact.get("slip_onset_s") or {}).items():
        row.numbers[f"slip_onset_mu_{mu}_s"] = onset
        row.units[f"slip_onset_mu_{mu}_s"] = "s (null: never)"


def _claim_friction_grows(ctx):
    row = _Row("7", "The magnitude of the friction force grows rapidly with time as the disk declines, so that a "
               "threshold beyond which the disk slips will be reached.", "Fig. 5", [ctx.roles["reference"]])
    traj, scene = ctx.arrays("reference", "trajectory", ("t", "Fx", "Fy")), ctx.scene("reference")
    contact = ctx.block("reference", "contact")
    first = last = rho = None
    if traj is not None:
        means = _window_means(np.asarray(traj["t"]), np.hypot(traj["Fx"], traj["Fy"]), GROWTH_WINDOWS)
        first, last = float(means[0]), float(means[-1])
        rho = _rank_correlation(np.arange(GROWTH_WINDOWS), means)
    row.put("friction_first_tenth_N", first, "N")
    row.put("friction_last_tenth_N", last, "N")
    growth = row.put("friction_growth", _ratio(last, first))
    rho = row.put("friction_rank_correlation_time", rho)
    top = row.put("max_friction_ratio", contact.get("max_friction_ratio"))
    mu_max = row.put("mu_max_tested", max(scene["mu"]) if scene and scene.get("mu") else None)
    _slip_onsets(row, contact)
    lacking = row.lacking(["friction_growth", "friction_rank_correlation_time", "max_friction_ratio", "mu_max_tested"],
                          ctx.need("reference", "needs the reference's trajectory and contact analysis"))
    if lacking:
        return lacking
    verdict = HOLDS if growth >= GROWTH_MIN and rho >= MONOTONE_MIN and top > mu_max else FAILS
    return row.done(verdict, f"|F_t| grows {_g(growth)} times from the first to the last tenth of the run (rank "
                             f"correlation {_g(rho, 3)}); rolling needs |F_t|/Fz up to {_g(top)}, against the "
                             f"largest mu tested, {_g(mu_max)}.")


def _claim_slip_ends(ctx):
    row = _Row("7b", "Slipping beyond that friction threshold is partially responsible for the abrupt end of the "
               "motion.", "Fig. 5 (text)", [ctx.roles["reference"]])
    contact, analysis = ctx.block("reference", "contact"), ctx.block("reference")
    _slip_onsets(row, contact)
    row.put("stop_s", analysis.get("t_stop_s"), "s", optional=True)
    if "stop_reason" in analysis:
        row.numbers["stop_reason"] = analysis["stop_reason"]
        row.units["stop_reason"] = "name"
    onsets = ", ".join(f"{f'{v} s' if v is not None else 'never'} for mu = {k}"
                       for k, v in (contact.get("slip_onset_s") or {}).items())
    twin = ctx.entry("sliding")
    if twin is None:
        why = ("The model's contact rolls by constraint: it cannot slip, so slipping cannot end its motion "
               "(no scene runs the reference under Coulomb contact).")
        if onsets:
            why += f" A contact with friction coefficient mu would start slipping (|F_t| > mu Fz) at {onsets}."
        return row.done(UNTESTABLE, why)
    row.scenes.append(ctx.roles["sliding"])
    run, sliding = twin["run"], twin["run"].get("contact") or {}
    stop = row.put("rolling_stop_s", ctx.entry("reference")["run"].get("t_stop_s"), "s")
    slid_stop = row.put("coulomb_stop_s", run.get("t_stop_s"), "s")
    row.numbers["coulomb_stop_reason"], row.units["coulomb_stop_reason"] = run.get("stop_reason"), "name"
    mu = row.put("coulomb_mu", sliding.get("mu"))
    first = row.put("first_slide_s", sliding.get("first_slide_s"), "s (null: never)", optional=True)
    share = row.put("sliding_fraction", sliding.get("sliding_fraction"))
    traj = twin.get("trajectory")
    work = sliding.get("sliding_work_J")
    total = float(np.asarray(traj["dissipated"])[-1]) if traj is not None and "dissipated" in traj else None
    work_share = row.put("sliding_work_share", _ratio(work, total))
    shift = row.put("stop_brought_forward", None if stop is None or slid_stop is None else (stop - slid_stop) / stop)
    lacking = row.lacking(["rolling_stop_s", "coulomb_stop_s", "stop_brought_forward", "sliding_fraction"],
                          "needs the sliding twin's run record")
    if lacking:
        return lacking
    verdict = HOLDS if shift >= ABRUPT_MIN or run.get("stop_reason") == "liftoff" else FAILS
    slid = (f"slides from {_g(first)} s on, {_g(100 * share)} % of the run, and its sliding takes "
            f"{_g(100 * work_share) if work_share is not None else 'an unmeasured share'} % of the dissipated work"
            if first is not None else "never slides")
    return row.done(verdict, f"Under Coulomb contact with mu = {_g(mu)} the reference {slid}; it stops "
                             f"({run.get('stop_reason')}) at {_g(slid_stop, 6)} s against {_g(stop, 6)} s rolling: "
                             f"{_g(100 * shift, 2)} % earlier.")


def _claim_circle(ctx):
    row = _Row("8", "The contact point P moves on a roughly circular path, as expected with pseudosteady motion.",
               "Fig. 7", [ctx.roles["reference"]])
    traj = ctx.arrays("reference", "trajectory", ("x1", "y1", "z1", "phi", "theta", "psi"))
    scene = ctx.scene("reference")
    fit = path_roundness(traj["phi"], *contact_path(traj["x1"], traj["y1"], traj["phi"], traj["theta"],
                                                              scene["disk"]["R"])) if traj is not None else {}
    row.put("revolutions", fit.get("revolutions"))
    worst = row.put("roundness_max", fit.get("roundness_max"))
    row.put("roundness_median", fit.get("roundness_median"))
    r0 = row.put("radius_first_m", fit.get("radius_first_m"), "m")
    row.put("radius_last_m", fit.get("radius_last_m"), "m")
    row.put("radius_spread", fit.get("radius_spread"))
    row.put("centre_drift_m", fit.get("centre_drift_m"), "m")
    drift = row.put("centre_drift_over_radius", _ratio(fit.get("centre_drift_m"), r0))
    lacking = row.lacking(["roundness_max", "centre_drift_over_radius"],
                          ctx.need("reference", "needs the reference's trajectory with a complete revolution"))
    if lacking:
        return lacking
    verdict = HOLDS if worst <= ROUNDNESS_MAX and drift <= CENTRE_DRIFT_MAX else FAILS
    return row.done(verdict, f"Over {fit['revolutions']} revolutions P stays within {_g(100 * worst, 2)} % (rms) of "
                             f"each revolution's circle, whose centre moves by {_g(100 * drift, 2)} % of the radius "
                             f"while the radius goes from {_g(r0, 4)} to {_g(fit['radius_last_m'], 4)} m.")


def _material_comparison(ctx):
    """The softer twin against the reference: ``(comparison with b = softer, source)`` or ``(None, reason)``."""
    ref, soft = ctx.roles["reference"], ctx.roles["softer"]
    if ref is None or soft is None:
        return None, _no_scene("reference" if ref is None else "softer")
    for c in ctx.comparisons:
        if (c.get("a"), c.get("b")) == (ref, soft):
            return c, "comparison"
        if (c.get("a"), c.get("b")) == (soft, ref):
            return _inverted(c), "comparison (inverted)"
    tracks_a, tracks_b = ctx.arrays("reference", "tracks", ("t",)), ctx.arrays("softer", "tracks", ("t",))
    if tracks_a is None or tracks_b is None:
        return None, "no material comparison and no tracks to compute one"
    return compare_material({"name": ref, "E": ctx.scene("reference")["disk"]["E"], "tracks": tracks_a},
                            {"name": soft, "E": ctx.scene("softer")["disk"]["E"], "tracks": tracks_b}), "tracks"


def _inverted(c):
    def inv(x):
        return 1.0 / x if _finite(x) and x != 0 else None

    out = {"a": c["b"], "b": c["a"], "E_ratio": inv(c.get("E_ratio")), "span_s": c.get("span_s")}
    for kind in ("forced", "natural"):
        stats_ = c.get(f"{kind}_hz_ratio") or {}
        out[f"{kind}_hz_ratio"] = {"median": inv(stats_.get("median")), "p5": inv(stats_.get("p95")),
                                   "p95": inv(stats_.get("p5")), "correlation": stats_.get("correlation")}
        out[f"{kind}_amplitude_ratio"] = inv(c.get(f"{kind}_amplitude_ratio"))
    return out


def _claim_material(ctx):
    row = _Row("9", "Halving Young's modulus increases the magnitude of the vibration but leaves the forced "
               "frequency unchanged: the material affects the intensity and quality of the sound, not its pitch.",
               "Figs. 3 and 8", [ctx.roles["reference"], ctx.roles["softer"]])
    comparison, source = _material_comparison(ctx)
    c = comparison or {}
    forced_hz = c.get("forced_hz_ratio") or {}
    e_ratio = row.put("E_ratio", c.get("E_ratio"))
    pitch = row.put("forced_hz_ratio_median", forced_hz.get("median"))
    row.put("forced_hz_ratio_p5", forced_hz.get("p5"), optional=True)
    row.put("forced_hz_ratio_p95", forced_hz.get("p95"), optional=True)
    louder = row.put("forced_amplitude_ratio", c.get("forced_amplitude_ratio"))
    row.put("natural_hz_ratio_median", (c.get("natural_hz_ratio") or {}).get("median"), optional=True)
    row.put("sqrt_E_ratio", math.sqrt(e_ratio) if e_ratio and e_ratio > 0 else None, optional=True)
    span = c.get("span_s")
    if span:
        row.numbers["span_s"], row.units["span_s"] = span, "s ([start, end])"
    lacking = row.lacking(["E_ratio", "forced_hz_ratio_median", "forced_amplitude_ratio"],
                          source if comparison is None else "")
    if lacking:
        return lacking
    same_pitch = abs(pitch - 1.0) <= VALUE_TOL
    verdict = HOLDS if e_ratio < 1.0 and same_pitch and louder >= LOUDER_MIN else FAILS
    return row.done(verdict, f"With E x {_g(e_ratio)} the forced frequency is x {_g(pitch, 5)} and the forced "
                             f"amplitude x {_g(louder)} (same span, from the {source}); the bending mode moves by "
                             f"x {_g(row.numbers.get('natural_hz_ratio_median'), 4)}.")


def _claim_nonsteady(ctx):
    row = _Row("10", "The nonsteady (axis-spin) start degenerates into pseudosteady motion, its initial vibrations "
               "decrease, and by the end its forced frequency tracks psi' as in the pseudosteady motion.",
               "Figs. 9-11", [ctx.roles["nonsteady"], ctx.roles["reference"]])
    keys = ("t", "ratio_psidot", "theta_mean", "f_forced", "psidot_hz", "amplitude_forced")
    ns, ref = ctx.arrays("nonsteady", "tracks", keys), ctx.arrays("reference", "tracks", keys)
    m = _tracks_against_reference(ns, ref) if ns is not None and ref is not None else {}
    row.put("comparable_frames", m.get("comparable_frames"))
    since = row.put("agrees_from_s", m.get("agrees_from_s"), "s")
    share = row.put("agreeing_fraction", m.get("agreeing_fraction"))
    row.put("late_ratio_psidot_median", m.get("late_ratio_psidot_median"))
    row.put("reference_ratio_psidot_at_same_theta", m.get("reference_ratio_at_same_theta"))
    corr = row.put("late_correlation_psidot", m.get("late_correlation_psidot"))
    row.put("forced_amplitude_first_m", m.get("amplitude_first_m"), "m")
    row.put("forced_amplitude_late_m", m.get("amplitude_late_m"), "m")
    by_theta = ctx.block("nonsteady", "forced").get("ratio_vs_theta")
    if by_theta:
        row.numbers["ratio_vs_theta"] = by_theta
        row.units["ratio_vs_theta"] = "list of {theta_deg: deg, ratio_*: 1, frames: 1}"
    context = ("needs the forced tracks (analysis.npz) of both" if ctx.roles["nonsteady"] and ctx.roles["reference"]
               else _no_scene("nonsteady" if ctx.roles["nonsteady"] is None else "reference"))
    lacking = row.lacking(["agreeing_fraction"], context)
    if lacking:
        return lacking
    if share < TRACKED_MIN_FRACTION:
        return row.done(FAILS, f"Only the last {_g(100 * share, 2)} % of the nonsteady frames (within the reference's "
                               f"range of theta) agree within {_g(100 * VALUE_TOL, 2)} % with the pseudosteady "
                               f"forced/|psi'| ratio at the same theta.")
    lacking = row.lacking(["agreeing_fraction", "late_correlation_psidot", "forced_amplitude_first_m",
                           "forced_amplitude_late_m"], context)
    if lacking:
        return lacking
    n = row.numbers
    decreased = n["forced_amplitude_late_m"] < n["forced_amplitude_first_m"]
    verdict = HOLDS if corr >= SHAPE_MIN_CORRELATION and decreased else FAILS
    return row.done(verdict, f"From t = {_g(since)} s on (the last {_g(100 * share, 2)} % of its frames) the "
                             f"nonsteady forced/|psi'| ratio is within {_g(100 * VALUE_TOL, 2)} % of the pseudosteady "
                             f"one at the same theta ({_g(n['late_ratio_psidot_median'], 4)} against "
                             f"{_g(n['reference_ratio_psidot_at_same_theta'], 4)}: the same wobble, not 1, see "
                             f"claim 4), correlation with psi' {_g(corr, 6)}; the forced amplitude falls from "
                             f"{_g(n['forced_amplitude_first_m'], 2)} to {_g(n['forced_amplitude_late_m'], 2)} m.")


def _tracks_against_reference(ns, ref):
    """The nonsteady ratio track against the reference's at the same theta (frames inside its theta range)."""
    th_ref, r_ref = np.asarray(ref["theta_mean"], dtype=float), np.asarray(ref["ratio_psidot"], dtype=float)
    good = np.isfinite(th_ref) & np.isfinite(r_ref)
    if np.count_nonzero(good) < 2:
        return {}
    order = np.argsort(th_ref[good])
    th_sorted, r_sorted = th_ref[good][order], r_ref[good][order]
    th, ratio = np.asarray(ns["theta_mean"], dtype=float), np.asarray(ns["ratio_psidot"], dtype=float)
    inside = np.isfinite(th) & np.isfinite(ratio) & (th >= th_sorted[0]) & (th <= th_sorted[-1])
    idx = np.flatnonzero(inside)
    if idx.size < MIN_FRAMES:
        return {"comparable_frames": int(idx.size)}
    expected = np.interp(th[idx], th_sorted, r_sorted)
    agrees = np.abs(ratio[idx] / expected - 1.0) <= VALUE_TOL
    failing = np.flatnonzero(~agrees)
    start = failing[-1] + 1 if failing.size else 0
    out = {"comparable_frames": int(idx.size), "agreeing_fraction": float((idx.size - start) / idx.size)}
    if start >= idx.size:
        return out
    late = idx[start:]
    f, p = np.asarray(ns["f_forced"], dtype=float)[late], np.asarray(ns["psidot_hz"], dtype=float)[late]
    amplitude = np.asarray(ns["amplitude_forced"], dtype=float)
    finite = np.flatnonzero(np.isfinite(amplitude))
    out.update({
        "agrees_from_s": float(np.asarray(ns["t"])[late[0]]),
        "late_ratio_psidot_median": _median(ratio[late]),
        "reference_ratio_at_same_theta": _median(expected[start:]),
        "late_correlation_psidot": (float(np.corrcoef(f, p)[0, 1]) if late.size >= MIN_FRAMES and np.ptp(p) > 0
                                    else None),
        "amplitude_first_m": float(amplitude[finite[0]]) if finite.size else None,
        "amplitude_late_m": _median(amplitude[late]),
    })
    return out


def _claim_liftoff(ctx):
    row = _Row("11", "The vibrations cause a loss of contact with the surface at small inclinations, contributing "
               "to the abrupt end (the Kessler-O'Reilly conjecture the model is said to support).",
               "none (abstract, Secs. III A and IV)", [ctx.roles["reference"]])
    analysis, scene = ctx.block("reference"), ctx.scene("reference")
    traj = ctx.arrays("reference", "trajectory", ("Fz", "theta"))
    contact = analysis.get("contact")
    late_min = theta_stop = None
    if traj is not None:
        fz = np.asarray(traj["Fz"], dtype=float)
        late_min = float(fz[int((1.0 - LATE_FRACTION) * fz.size):].min())
        theta_stop = math.degrees(float(traj["theta"][-1]))
    row.put("min_normal_late_N", late_min, "N")
    weight = _mass(scene) * scene["g"] if scene else None
    row.put("min_normal_late_over_mg", _ratio(late_min, weight))
    row.put("theta_stop_deg", theta_stop, "deg", optional=True)
    if contact is None:
        row.put("liftoff_s", None, "s")
    else:
        row.numbers["liftoff_s"], row.units["liftoff_s"] = contact.get("liftoff_s"), "s (null: never)"
        row.numbers["stop_reason"], row.units["stop_reason"] = analysis.get("stop_reason"), "name"
    lacking = row.lacking(["liftoff_s", "min_normal_late_over_mg"],
                          ctx.need("reference", "needs the reference's contact analysis and trajectory"))
    if lacking:
        return lacking
    lost = contact.get("liftoff_s") is not None or analysis.get("stop_reason") == "liftoff"
    if lost:
        return row.done(HOLDS, f"Fz reaches zero at t = {_g(contact.get('liftoff_s'))} s.")
    return row.done(FAILS, f"No lift-off before the run stops ({analysis.get('stop_reason')}, theta = "
                           f"{_g(theta_stop, 2)} deg): over the last {_g(100 * LATE_FRACTION, 2)} % of the run Fz "
                           f"stays at or above {_g(row.numbers['min_normal_late_over_mg'], 3)} m g.")


def _structural_facts(ctx):
    numbers, units = {}, {}

    def put(key, value, unit="1"):
        if _finite(value):
            numbers[key], units[key] = float(value), unit

    notes = list(STRUCTURAL_NOTES)
    scene, forced = ctx.scene("reference"), ctx.block("reference", "forced")
    cons = ctx.block("conservative", "forced")
    put("reference_forced_over_wobble_pred", forced.get("ratio_wobble_pred_median"))
    put("reference_forced_over_rigid_nutation", _nutation_ratio(ctx.arrays("reference", "tracks")))
    put("conservative_forced_over_wobble_pred", cons.get("ratio_wobble_pred_median"))
    put("conservative_forced_over_psidot", cons.get("ratio_psidot_median"))
    sentence = ("The forced frequency is the wobble of the pseudosteady motion: the rigid nutation "
                "sqrt((3 + sin^2 theta)/5) phi'")
    c_scene = ctx.scene("conservative")
    if c_scene is not None and c_scene["initial"]["kind"] == "pseudosteady":
        th = math.radians(c_scene["initial"]["theta_deg"])
        b, radius = c_scene["initial"].get("b", 0.0), c_scene["disk"]["R"]
        put("nutation_over_psidot_at_start", float(rigid_nutation_ratio(th)) / abs(b / radius + math.cos(th)))
    if "conservative_forced_over_psidot" in numbers and "nutation_over_psidot_at_start" in numbers:
        sentence += (f", which is {numbers['nutation_over_psidot_at_start']:.4f} |psi'| at the conservative start "
                     f"(measured: {numbers['conservative_forced_over_psidot']:.4f})")
    if "reference_forced_over_wobble_pred" in numbers:
        sentence += (f"; with the paper's friction the forced frequency is "
                     f"{numbers['reference_forced_over_wobble_pred']:.3f} of the linearized wobble")
    notes.append(sentence + ".")
    if scene is not None:
        d1, m, g = float(scene["dissipation"]["d"][0]), _mass(scene), scene["g"]
        put("d1_Nm", d1, "N m")
        put("mass_kg", m, "kg")
        put("d1_lever_arm_m", d1 / (m * g), "m")
        put("steel_rolling_lever_m", STEEL_ROLLING_LEVER_M, "m")
        put("lever_arm_over_steel_rolling", d1 / (m * g) / STEEL_ROLLING_LEVER_M)
        th0 = math.radians(scene["initial"]["theta_deg"])
        put("d1_over_mgR_cos_theta0", d1 / (m * g * scene["disk"]["R"] * math.cos(th0)))
        if d1 > 0:
            notes.append(f"The paper's d1 = {d1:g} N m is a lever arm d1/(m g) = {100 * d1 / (m * g):.1f} cm "
                         f"(m = rho c pi R^2 = {m:.1f} kg), about {d1 / (m * g) / STEEL_ROLLING_LEVER_M:.0f} times "
                         f"a steel-on-steel rolling resistance ({1000 * STEEL_ROLLING_LEVER_M:g} mm or less): "
                         f"a qualitative device, not a measured friction.")
    stick = ctx.block("reference", "natural").get("stick_fraction")
    put("stick_fraction", stick)
    if "stick_fraction" in numbers:
        notes.append(f"The motion is stick-slip in tilt: d1 sgn(theta') holds theta' at zero for {100 * stick:.1f} % "
                     f"of the run (natural.stick_fraction) and lets it slip the rest of the time.")
    else:
        notes.append("The motion is stick-slip in tilt: d1 sgn(theta') holds theta' at zero part of the time "
                     "(share not measured).")
    return {"notes": notes, "numbers": numbers, "units": units,
            "scene": [s for s in (ctx.roles["reference"], ctx.roles["conservative"]) if s]}


_CLAIMS = (_claim_vibrations, _claim_two_frequencies, _claim_rise, _claim_psidot, _claim_psidot_rim,
           _claim_natural_weak,
           _claim_forces, _claim_friction_grows, _claim_slip_ends, _claim_circle, _claim_material,
           _claim_nonsteady, _claim_liftoff)
