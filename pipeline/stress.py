"""Stress tests of the simulator: convergence, long runs, end of motion, stiffness, fuzzing.

:func:`run_stress` runs six sections and writes ``summary.json``, one PNG per section and
``index.html`` (the numbers and the figures) into ``out_dir``. It prints nothing; each step
is reported to the optional ``progress`` callback as one line of text.

Sections (every run is bounded by ``solver.max_steps``, so none can hang):

* **friction_law** -- the paper's pseudosteady scene (16 s) as the width of the sgn()
  regularisation tanh(x / width) shrinks by decades. For each width, ``max_rel_change`` is
  the change of the answer from the previous (coarser) width: per signal (theta, phi', Fz)
  max |a - b| / max |b| over the samples both runs hold (b = this width's run), and the
  largest of the three. ``friction_law_converged_width[tol]`` is the largest width w such
  that every further refinement tested changes the answer by less than tol (so the answer
  at w is within ~tol of the finest width tested); null when no tested width gets there.
  ``to_exact`` is each width's distance (same measure) from the exact law at rtol 1e-13, the
  limit the widths converge to (``friction_law_settings.exact`` records that run).
* **tolerance** -- ``solver.rtol`` swept on a smooth-friction variant (width 0.1 rad/s,
  8 s) against a reference at rtol 1e-13; error = the largest over theta, phi', w1, Fz of
  max |x - x_ref| / max |x_ref|. ``tolerance_order`` is the least-squares slope of
  log(error) against log(rtol) over the tolerances at least 100x the reference's (below
  that the reference's own error is not negligible).
* **long_run** -- the conservative scene (d = 0, beta = 0) for 100 s: energy drift
  max |E - E0| / E0 and the largest constraint residual (``traj.checks``), both also in
  windows over time for the plot.
* **end_of_motion** -- the paper's pseudosteady, soft and nonsteady scenes run on to 60 s
  with ``solver.theta_min_deg`` 1.0 (default), 0.1 and 0 (no stop angle: only the step cap
  ends the run): stop reason, stop time, the last theta and phi', whether every sample is
  finite.
* **stiffness** -- E from 1e8 to 1e12 Pa (plus the paper's steel) for each fidelity level
  (flexible, quasistatic, rigid), 4 s at fs 500, with the paper's friction width (1e-5) and a
  smooth one (0.1): cost (steps, RHS evaluations, run time) and the distance of each model's
  theta, phi' and Fz from the flexible run's. A model's ``error`` is the largest of theta,
  phi' and Fz over the second half of the run (``Fz_late``: the flexible run starts with
  w1 = 0, off the static sag, and its bending mode rings in Fz until the structural damping
  removes it; the full-run ``Fz`` distance is reported too); ``error_motion`` is theta and
  phi' only. ``handover[model]`` (and ``handover_motion``, and ``handover_width_0.1`` for the
  smooth law) is the smallest E from which on (every larger E of the grid too) the model's
  error is below 1e-3 and its RHS evaluations fewer than the flexible model's. With the
  paper's sharp friction law every switch of d1 tanh(theta'/width) kicks the bending mode,
  whose ringing in Fz no rigid model has: its Fz distance does not fall with E.
* **fuzz** -- ``n_fuzz`` scenes drawn from a wide physical box (:func:`fuzz_scene`), each
  run at fs = min(default, 5000) Hz with a step cap: finished (t_end), stopped (per named
  reason), rejected by the scene validation, crashed (the simulation raised), non-finite (any
  non-finite sample, stop time or check), and the worst energy-budget closure
  ``checks['energy_budget_error']``. The analysis stage is run on every trajectory as well
  (``analysis_crashes``), and trajectories without a single sample are counted
  (``empty_trajectories``).

``quick=True`` runs a tiny version of every section (for tests, a few seconds).
"""
import copy
import html
import math
import re
import time
import traceback
import warnings
from pathlib import Path

import numpy as np

from . import physics
from .analysis.measure import measure
from .io import atomic_path, write_json
from .physics.friction import DEFAULT_WIDTH as DEFAULT_SIGN_WIDTH
from .scene import PAPER_SCENE as PAPER_BASE
from .scene import SceneError, scene_from_dict
from .simulation import budget_checks, default_sample_rate, simulate

#: The paper's pseudosteady scene with its solver settings spelled out; every stress scene is a
#: variation of it.
PAPER_SCENE = {
    **copy.deepcopy(PAPER_BASE),
    "model": "flexible",
    "friction": {"sign": "smooth", "width": DEFAULT_SIGN_WIDTH},
    "solver": {"rtol": 1e-10, "fs": None, "theta_min_deg": 1.0, "max_steps": 20_000_000, "method": "auto"},
}
PAPER_MASS = 7860 * 0.01 * math.pi * 0.5 ** 2      # kg
PAPER_MGR = PAPER_MASS * 9.81 * 0.5                # N m, scale of the dissipative moments

#: The variations of the paper scene named in the README.
PAPER_VARIANTS = {
    "pseudosteady": {},
    "soft": {"disk": {"E": 96.5e9}},
    "nonsteady": {"dissipation": {"d": [15, 1.5, 0]},
                  "initial": {"kind": "axis_spin", "theta_deg": 20, "omega": -1.5, "P": [1.0, 1.0],
                              "phi_deg": 0, "psi_deg": 0}},
    "conservative": {"dissipation": {"d": [0, 0, 0], "beta": 0}},
}

FRICTION_SIGNALS = ("theta", "phidot", "Fz")
TOLERANCE_SIGNALS = ("theta", "phidot", "w1", "Fz")
CONVERGENCE_LEVELS = (1e-3, 1e-6)
FULL_WIDTHS = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
QUICK_WIDTHS = (1e-1, 1e-2, 1e-3)
FULL_RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
QUICK_RTOLS = (1e-5, 1e-8)
REF_RTOL = 1e-13
FULL_E = (1e8, 3e8, 1e9, 3e9, 1e10, 3e10, 1e11, 193e9, 3e11, 1e12)
QUICK_E = (1e9, 1e11)
MODELS = ("flexible", "quasistatic", "rigid")
STIFFNESS_WIDTHS = (DEFAULT_SIGN_WIDTH, 0.1)   # the default sharp law, and a smooth one
HANDOVER_ERROR = 1e-3
FUZZ_FS_CAP = 5000.0
FUZZ_MAX_STEPS = 400_000
ENERGY_CLOSURE_TOL = 1e-6       # an energy budget "closes" below this


def _merge(base, changes):
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict) and key != "initial":
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def paper_scene(variant="pseudosteady", name=None, **changes):
    """A validated :class:`~pipeline.scene.Scene`: a paper variant with nested ``changes``."""
    data = _merge(_merge(PAPER_SCENE, PAPER_VARIANTS[variant]), changes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return scene_from_dict(data, name=name or variant)


def rel_distance(a, b, names, *, start=0.0):
    """Per signal max |a - b| / max |b| over the samples both hold (and t >= ``start``)."""
    n = min(len(a["t"]), len(b["t"]))
    keep = b["t"][:n] >= start
    out = {}
    for name in names:
        x, ref = np.asarray(a[name][:n])[keep], np.asarray(b[name][:n])[keep]
        scale = float(np.max(np.abs(ref), initial=0.0))
        out[name] = float(np.max(np.abs(x - ref), initial=0.0) / scale) if scale > 0 else float(np.max(np.abs(x - ref), initial=0.0))
    return out


def _finite_run(traj):
    """True when every sample, the stop time and every check is finite."""
    if not math.isfinite(traj.t_stop):
        return False
    if not all(np.all(np.isfinite(v)) for v in traj.signals.values()):
        return False
    return all(math.isfinite(v) for v in traj.checks.values())


def _say(progress):
    return progress if progress is not None else (lambda msg: None)


# ----------------------------------------------------------------------------- sections


def friction_law_section(*, quick=False, progress=None):
    """Convergence of theta, phi', Fz as the sgn() width shrinks (see the module docstring)."""
    say = _say(progress)
    widths = QUICK_WIDTHS if quick else FULL_WIDTHS
    t_end = 4.0 if quick else 16.0
    limit = simulate(paper_scene(t_end=t_end, friction={"sign": "exact"}, solver={"rtol": REF_RTOL}))
    rows, previous = [], None
    for width in widths:
        scene = paper_scene(t_end=t_end, friction={"width": width})
        traj = simulate(scene)
        row = {"width": width, "max_rel_change": None, "per_signal": None, "steps": traj.stats["steps"],
               "rhs_evaluations": traj.stats["rhs_evaluations"], "implicit_steps": traj.stats["implicit_steps"],
               "run_s": traj.stats["run_s"], "stop_reason": traj.stop_reason, "t_stop": traj.t_stop,
               "to_exact": rel_distance(traj.signals, limit.signals, FRICTION_SIGNALS)}
        if previous is not None:
            per = rel_distance(previous.signals, traj.signals, FRICTION_SIGNALS)
            row["per_signal"] = per
            row["max_rel_change"] = max(per.values())
        rows.append(row)
        previous = traj
        say(f"friction law: width {width:g} rad/s: {row['steps']} steps, {row['run_s']:.2f} s, change "
            f"{'-' if row['max_rel_change'] is None else format(row['max_rel_change'], '.2e')}, theta from the "
            f"exact law {row['to_exact']['theta']:.1e}")
    exact = {"rtol": REF_RTOL, "steps": limit.stats["steps"], "run_s": limit.stats["run_s"],
             "friction_segments": limit.stats["friction_segments"], "stop_reason": limit.stop_reason,
             "t_stop": limit.t_stop}
    return {"t_end": t_end, "signals": list(FRICTION_SIGNALS), "rows": rows,
            "converged_width": converged_widths(rows), "exact": exact}


def converged_widths(rows, levels=CONVERGENCE_LEVELS):
    """{"1e-3": w, ...}: the largest width from which every further refinement changes < level."""
    out = {}
    changes = [r["max_rel_change"] for r in rows]
    for level in levels:
        found = None
        for i in range(len(rows) - 1):
            later = changes[i + 1:]
            if later and all(c is not None and c < level for c in later):
                found = rows[i]["width"]
                break
        out[f"{level:.0e}".replace("e-0", "e-")] = found
    return out


def tolerance_section(*, quick=False, progress=None):
    """Error against a rtol 1e-13 reference as rtol is swept, and the observed order."""
    say = _say(progress)
    rtols = QUICK_RTOLS if quick else FULL_RTOLS
    t_end = 2.0 if quick else 8.0
    make = lambda rtol: paper_scene(t_end=t_end, friction={"width": 0.1}, solver={"rtol": rtol})
    ref = simulate(make(REF_RTOL))
    rows = []
    for rtol in rtols:
        traj = simulate(make(rtol))
        per = rel_distance(traj.signals, ref.signals, TOLERANCE_SIGNALS)
        rows.append({"rtol": rtol, "error": max(per.values()), "per_signal": per, "steps": traj.stats["steps"],
                     "rhs_evaluations": traj.stats["rhs_evaluations"], "run_s": traj.stats["run_s"]})
        say(f"tolerance: rtol {rtol:g}: error {rows[-1]['error']:.2e}, {traj.stats['steps']} steps")
    used = [r for r in rows if r["rtol"] >= 100 * REF_RTOL and r["error"] > 0]
    order = None
    if len(used) >= 2:
        order = float(np.polyfit(np.log10([r["rtol"] for r in used]), np.log10([r["error"] for r in used]), 1)[0])
    return {"t_end": t_end, "friction_width": 0.1, "reference": {"rtol": REF_RTOL, "steps": ref.stats["steps"]},
            "signals": list(TOLERANCE_SIGNALS), "rows": rows, "order": order,
            "order_fit_rtols": [r["rtol"] for r in used]}


def long_run_section(*, quick=False, progress=None, windows=200):
    """Conservative scene: energy drift and constraint residuals, overall and over time."""
    say = _say(progress)
    t_end = 5.0 if quick else 100.0
    scene = paper_scene("conservative", t_end=t_end)
    traj = simulate(scene)
    s = traj.signals
    energy = s["energy"]
    drift = np.abs(energy - energy[0]) / abs(energy[0])
    p = physics.parameter_vector(scene)
    edges = np.linspace(0, len(energy), min(windows, len(energy)) + 1).astype(int)
    t_mid, holo, roll, drift_w = [], [], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        if b <= a:
            continue
        chunk = {k: v[a:b] for k, v in s.items()}
        c = budget_checks(chunk, p)
        t_mid.append(float(s["t"][(a + b - 1) // 2]))
        holo.append(c["holonomic_residual"])
        roll.append(c["rolling_residual"])
        drift_w.append(float(np.max(drift[a:b])))
    residual = max(traj.checks["holonomic_residual"], traj.checks["rolling_residual"])
    out = {"t_end": t_end, "t_stop": traj.t_stop, "stop_reason": traj.stop_reason,
           "energy_drift": float(np.max(drift)), "energy_drift_end": float(drift[-1]),
           "max_constraint_residual": residual, "checks": dict(traj.checks),
           "steps": traj.stats["steps"], "run_s": traj.stats["run_s"], "finite": _finite_run(traj),
           "series": {"t": t_mid, "energy_drift": drift_w, "holonomic_residual": holo, "rolling_residual": roll}}
    say(f"long run: {t_end:g} s conservative: drift {out['energy_drift']:.2e}, residual {residual:.2e}, "
        f"{traj.stats['steps']} steps, {traj.stats['run_s']:.2f} s")
    return out


def _why(reason, traj, theta_min_deg):
    s = traj.signals
    last = f"theta {math.degrees(s['theta'][-1]):.3g} deg, phi' {s['phidot'][-1]:.4g} rad/s at the last sample"
    if reason == "theta_min":
        return f"theta fell to theta_min_deg = {theta_min_deg:g} at t = {traj.t_stop:.4f} s ({last})"
    if reason == "t_end":
        return f"reached t_end ({last})"
    if reason == "liftoff":
        return f"the normal force Fz fell to 0 at t = {traj.t_stop:.4f} s ({last})"
    if reason == "max_steps":
        return (f"the step cap ({traj.stats['steps']} steps) ended the run at t = {traj.t_stop:.4f} s: the "
                f"finite-time singularity (phi' grows without bound as theta -> 0) needs ever smaller steps ({last})")
    return f"{reason} at t = {traj.t_stop:.4f} s ({last})"


def end_of_motion_section(*, quick=False, progress=None):
    """Where and why the paper's scenes stop when run on past 16 s."""
    say = _say(progress)
    t_end = 20.0 if quick else 60.0
    cases = ((1.0, 200_000),) if quick else ((1.0, 2_000_000), (0.1, 2_000_000), (0.0, 1_000_000))
    rows = []
    for variant in ("pseudosteady", "soft", "nonsteady"):
        for theta_min, max_steps in cases:
            scene = paper_scene(variant, t_end=t_end, solver={"theta_min_deg": theta_min, "max_steps": max_steps})
            tick = time.perf_counter()
            traj = simulate(scene)
            wall = time.perf_counter() - tick
            s = traj.signals
            row = {"scene": variant, "theta_min_deg": theta_min, "t_end": t_end, "max_steps": max_steps,
                   "stop_reason": traj.stop_reason, "t_stop": traj.t_stop, "n_samples": int(len(s["t"])),
                   "theta_deg_last": math.degrees(float(s["theta"][-1])), "phidot_last": float(s["phidot"][-1]),
                   "Fz_min": float(np.min(s["Fz"])), "steps": traj.stats["steps"], "run_s": traj.stats["run_s"],
                   "wall_s": wall, "finite": _finite_run(traj),
                   "energy_budget_error": traj.checks["energy_budget_error"],
                   "why": _why(traj.stop_reason, traj, theta_min)}
            step = max(1, len(s["t"]) // 2000)
            row["_curve"] = (s["t"][::step].tolist(), np.degrees(s["theta"][::step]).tolist())
            rows.append(row)
            say(f"end of motion: {variant}, theta_min {theta_min:g} deg: {row['stop_reason']} at "
                f"{row['t_stop']:.3f} s ({row['steps']} steps, {wall:.1f} s)")
    return {"t_end": t_end, "rows": rows}


def stiffness_section(*, quick=False, progress=None, repeats=None, widths=STIFFNESS_WIDTHS):
    """Cost and accuracy of each fidelity level as the disk stiffens, for each friction width."""
    say = _say(progress)
    values = QUICK_E if quick else FULL_E
    t_end, fs = (1.0, 500.0) if quick else (4.0, 500.0)
    repeats = repeats or (1 if quick else 3)
    rows = []
    for width in widths:
        for E in values:
            flexible = None
            for model in MODELS:
                scene = paper_scene(t_end=t_end, model=model, disk={"E": E}, friction={"width": width},
                                    solver={"fs": fs, "max_steps": 5_000_000})
                times = []
                for _ in range(repeats):
                    traj = simulate(scene)
                    times.append(traj.stats["run_s"])
                if model == "flexible":
                    flexible = traj
                dist = rel_distance(traj.signals, flexible.signals, ("theta", "phidot", "Fz"))
                late = rel_distance(traj.signals, flexible.signals, ("Fz", "w1"), start=0.5 * t_end)
                dist["Fz_late"], dist["w1_late"] = late["Fz"], late["w1"]
                row = {"E": E, "width": width, "natural_hz": physics.rolling_bending_hz(scene.disk),
                       "model": model, "steps": traj.stats["steps"],
                       "rhs_evaluations": traj.stats["rhs_evaluations"], "run_s": float(np.median(times)),
                       "stop_reason": traj.stop_reason, "t_stop": traj.t_stop, "distance": dist,
                       "error": max(dist["theta"], dist["phidot"], dist["Fz_late"]),
                       "error_motion": max(dist["theta"], dist["phidot"]), "finite": _finite_run(traj)}
                rows.append(row)
                say(f"stiffness: width {width:g}, E {E:.3g} Pa, {model}: {row['steps']} steps, "
                    f"{row['run_s']:.3f} s, error vs flexible {row['error']:.2e}")
    paper = [r for r in rows if r["width"] == widths[0]]
    out = {"t_end": t_end, "fs": fs, "repeats": repeats, "widths": list(widths), "rows": rows,
           "handover": handover(paper), "handover_motion": handover(paper, key="error_motion"),
           "error_definition": "error: max of theta, phi' (whole run) and Fz over t >= t_end/2, relative to the "
                               "flexible run's peak; error_motion: theta and phi' only",
           "handover_rule": f"smallest E from which on the model's error < {HANDOVER_ERROR:g} and its RHS "
                            f"evaluations < the flexible model's (at that E and every larger E of the grid); "
                            f"handover and handover_motion at the paper's friction width {widths[0]:g}"}
    for width in widths[1:]:
        out[f"handover_width_{width:g}"] = handover([r for r in rows if r["width"] == width])
    return out


def handover(rows, level=HANDOVER_ERROR, key="error"):
    """{model: {"E": E or None, ...}}: from which E on each cheaper model can take over."""
    out = {}
    by_E = {}
    for r in rows:
        by_E.setdefault(r["E"], {})[r["model"]] = r
    values = sorted(by_E)
    for model in MODELS[1:]:
        good = []
        for E in values:
            r, f = by_E[E].get(model), by_E[E].get("flexible")
            good.append(bool(r and f and r[key] < level and r["rhs_evaluations"] < f["rhs_evaluations"]))
        chosen = None
        for i, E in enumerate(values):
            if all(good[i:]):
                chosen = E
                break
        entry = {"E": chosen}
        if chosen is not None:
            r, f = by_E[chosen][model], by_E[chosen]["flexible"]
            entry.update(error=r[key], rhs_ratio=r["rhs_evaluations"] / f["rhs_evaluations"],
                         time_ratio=r["run_s"] / f["run_s"] if f["run_s"] > 0 else None,
                         natural_hz=f["natural_hz"])
        else:
            worst = max((by_E[E][model][key] for E in values if model in by_E[E]), default=None)
            best = min((by_E[E][model][key] for E in values if model in by_E[E]), default=None)
            entry.update(smallest_error=best, largest_error=worst)
        out[model] = entry
    return out


# ----------------------------------------------------------------------------- fuzz


def _loguniform(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def fuzz_scene(seed, index):
    """The raw scene mapping of fuzz scene ``index`` (reproducible from ``(seed, index)``).

    Box: R 0.01-1 m, c/R 0.005-0.1, E 1e8-1e12 Pa, rho 500-20000 kg/m^3 (log-uniform),
    nu 0-0.49, theta 3-85 deg; half the starts pseudosteady with b in (-R cos(theta)/6, R/2)
    (its valid range, open at the bound), half axis spin with |omega| 0.1-30 rad/s
    (log-uniform, either sign); d = (u1 45, u2 4.5, u3 1.5) N m and beta = u 200 kg/s scaled
    by m g R and m of the disk over the paper's; t_end 0.5-3 s; P, phi, psi random.
    """
    rng = np.random.default_rng([int(seed), int(index)])
    R = _loguniform(rng, 0.01, 1.0)
    c = R * _loguniform(rng, 0.005, 0.1)
    E = _loguniform(rng, 1e8, 1e12)
    rho = _loguniform(rng, 500.0, 20000.0)
    nu = float(rng.uniform(0.0, 0.49))
    theta = float(rng.uniform(3.0, 85.0))
    mass = rho * c * math.pi * R ** 2
    d_scale = mass * 9.81 * R / PAPER_MGR
    d = [float(u * m * d_scale) for u, m in zip(rng.uniform(0, 1, 3), (45.0, 4.5, 1.5))]
    beta = float(rng.uniform(0, 200.0) * mass / PAPER_MASS)
    common = {"theta_deg": theta, "P": [float(v) for v in rng.uniform(-1, 1, 2)],
              "phi_deg": float(rng.uniform(0, 360)), "psi_deg": float(rng.uniform(0, 360))}
    if rng.uniform() < 0.5:
        bound = -R * math.cos(math.radians(theta)) / 6.0
        b = float(bound + (0.5 * R - bound) * rng.uniform(1e-3, 1.0))
        initial = {"kind": "pseudosteady", "b": b, **common}
    else:
        omega = _loguniform(rng, 0.1, 30.0) * (1 if rng.uniform() < 0.5 else -1)
        initial = {"kind": "axis_spin", "omega": omega, **common}
    return {
        "model": "flexible",
        "disk": {"E": E, "rho": rho, "nu": nu, "R": R, "c": c},
        "g": 9.81,
        "dissipation": {"d": d, "beta": beta},
        "initial": initial,
        "t_end": float(rng.uniform(0.5, 3.0)),
        "friction": {"sign": "smooth", "width": DEFAULT_SIGN_WIDTH},
        "solver": {"rtol": 1e-10, "fs": None, "theta_min_deg": 1.0, "max_steps": FUZZ_MAX_STEPS},
    }


def run_fuzz_scene(data, name="fuzz", *, analyze=True):
    """Validate, simulate (and measure) one fuzz scene; a JSON-ready record of what happened.

    ``outcome`` is ``rejected`` (the validation refused it), ``crash`` (the simulation raised),
    ``nonfinite``, ``finished`` or ``stopped``; with ``analyze`` the analysis stage
    (:func:`pipeline.analysis.measure.measure`) is run on the trajectory as well, its failure
    recorded in ``analysis`` / ``analysis_error`` (not an outcome of the simulator).
    """
    rec = {"name": name, "outcome": None}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            scene = scene_from_dict(data, name=name)
    except SceneError as err:
        rec.update(outcome="rejected", error=str(err))
        return rec
    disk = scene.disk
    fs = min(default_sample_rate(disk), FUZZ_FS_CAP)
    rec.update(R=disk.R, c=disk.c, E=disk.E, rho=disk.rho, nu=disk.nu, kind=scene.initial.kind,
               theta_deg=scene.initial.theta_deg, t_end=scene.t_end, fs=fs,
               natural_hz=physics.rolling_bending_hz(disk))
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            tick = time.perf_counter()
            traj = simulate(scene, fs=fs)
            rec["wall_s"] = time.perf_counter() - tick
    except Exception as exc:  # noqa: BLE001 -- a crash is what the fuzz looks for
        rec.update(outcome="crash", error=f"{type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc(limit=6))
        return rec
    rec["warnings"] = sorted({f"{w.category.__name__}: {w.message}" for w in caught})[:5]
    finite = _finite_run(traj)
    thetadot = traj.signals["thetadot"]
    rec["stick_fraction"] = float(np.mean(np.abs(thetadot) < scene.friction.width)) if thetadot.size else 0.0
    rec.update(stop_reason=traj.stop_reason, t_stop=traj.t_stop, steps=traj.stats["steps"],
               run_s=traj.stats["run_s"], finite=finite,
               energy_closure=traj.checks["energy_budget_error"],
               holonomic_residual=traj.checks["holonomic_residual"],
               rolling_residual=traj.checks["rolling_residual"])
    rec["n_samples"] = int(len(traj.signals["t"]))
    if analyze:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                summary = measure(traj.signals, scene, traj.fs).summary
            rec["analysis"] = "ok" if not summary.get("skipped") else "skipped: " + ", ".join(summary["skipped"])
        except Exception as exc:  # noqa: BLE001 -- the analysis stage is stressed too
            rec["analysis"] = "crash"
            rec["analysis_error"] = f"{type(exc).__name__}: {exc}"
    if not finite:
        rec["outcome"] = "nonfinite"
    elif traj.stop_reason == "t_end":
        rec["outcome"] = "finished"
    else:
        rec["outcome"] = "stopped"
    return rec


def fuzz_section(*, n=200, seed=0, progress=None, analyze=True):
    """Run ``n`` random scenes and count the outcomes (see the module docstring)."""
    say = _say(progress)
    records = []
    tick = time.perf_counter()
    for i in range(n):
        data = fuzz_scene(seed, i)
        rec = run_fuzz_scene(data, name=f"fuzz_{i:04d}", analyze=analyze)
        rec["index"] = i
        if rec["outcome"] in ("crash", "nonfinite") or rec.get("analysis") == "crash" or rec.get("n_samples") == 0:
            rec["scene"] = data
        records.append(rec)
        if (i + 1) % max(1, n // 10) == 0 or rec["outcome"] in ("crash", "nonfinite"):
            say(f"fuzz: {i + 1}/{n} scenes ({time.perf_counter() - tick:.0f} s); scene {i}: {rec['outcome']}"
                f"{'' if rec.get('stop_reason') is None else ' (' + rec['stop_reason'] + ')'}")
    return summarize_fuzz(records, seed=seed, wall_s=time.perf_counter() - tick), records


def summarize_fuzz(records, *, seed=0, wall_s=None):
    """The ``fuzz`` block of summary.json from per-scene records."""
    stopped = {}
    for r in records:
        if r["outcome"] == "stopped":
            stopped[r["stop_reason"]] = stopped.get(r["stop_reason"], 0) + 1
    ran = [r for r in records if r.get("energy_closure") is not None]
    closures = [r["energy_closure"] for r in ran if math.isfinite(r["energy_closure"])]
    worst = max(ran, key=lambda r: r["energy_closure"] if math.isfinite(r["energy_closure"]) else math.inf,
                default=None)
    examples = {}
    for r in records:
        if r["outcome"] == "stopped":
            examples.setdefault(r["stop_reason"], _brief(r))
    capped = [r for r in records if r.get("stop_reason") == "max_steps"]
    return {
        "scenes": len(records),
        "finished": sum(r["outcome"] == "finished" for r in records),
        "stopped": stopped,
        "rejected": sum(r["outcome"] == "rejected" for r in records),
        "crashes": sum(r["outcome"] == "crash" for r in records),
        "nonfinite": sum(r["outcome"] == "nonfinite" for r in records),
        "worst_energy_closure": max(closures) if closures else None,
        "worst_energy_closure_scene": None if worst is None else _brief(worst),
        "energy_closure_tol": ENERGY_CLOSURE_TOL,
        "budget_open": sum(1 for r in ran if not r["energy_closure"] < ENERGY_CLOSURE_TOL),
        "median_energy_closure": float(np.median(closures)) if closures else None,
        "with_warnings": sum(1 for r in records if r.get("warnings")),
        "crash_examples": [{"index": r["index"], "error": r.get("error"), "traceback": r.get("traceback"),
                            "scene": r.get("scene")} for r in records if r["outcome"] == "crash"][:5],
        "nonfinite_examples": [{"index": r["index"], "stop_reason": r.get("stop_reason"), "scene": r.get("scene")}
                               for r in records if r["outcome"] == "nonfinite"][:5],
        "rejected_examples": [{"index": r["index"], "error": r.get("error")}
                              for r in records if r["outcome"] == "rejected"][:5],
        "empty_trajectories": sum(1 for r in records if r.get("n_samples") == 0),
        "empty_examples": [{"index": r["index"], "stop_reason": r.get("stop_reason"), "t_stop": r.get("t_stop"),
                            "scene": r.get("scene")} for r in records if r.get("n_samples") == 0][:5],
        "analysis_crashes": sum(1 for r in records if r.get("analysis") == "crash"),
        "analysis_crash_kinds": _kinds(r.get("analysis_error", "") for r in records if r.get("analysis") == "crash"),
        "analysis_crash_examples": [{"index": r["index"], "n_samples": r.get("n_samples"),
                                     "stop_reason": r.get("stop_reason"), "error": r.get("analysis_error")}
                                    for r in records if r.get("analysis") == "crash"][:5],
        "stop_examples": examples,
        "max_steps_median_stick_fraction": float(np.median([r["stick_fraction"] for r in capped])) if capped else None,
        "max_steps_note": ("stick_fraction = share of the samples with |theta'| < friction.width, where "
                           "d1 tanh(theta'/width) is stiff (time scale ~ (m R^2/4) width / d1) and the integrator "
                           "runs Rodas5P"),
        "seed": seed,
        "fs_cap": FUZZ_FS_CAP,
        "max_steps": FUZZ_MAX_STEPS,
        "wall_s": wall_s,
    }


def _kinds(messages):
    """{message with its numbers replaced by '#': count}."""
    out = {}
    for msg in messages:
        key = re.sub(r"[-+]?\d+(\.\d*)?([eE][-+]?\d+)?", "#", msg)[:160]
        out[key] = out.get(key, 0) + 1
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def _brief(r):
    keys = ("index", "kind", "R", "c", "E", "rho", "nu", "theta_deg", "t_end", "stop_reason", "t_stop", "steps",
            "energy_closure")
    return {k: r.get(k) for k in keys if k in r}


# ----------------------------------------------------------------------------- plots


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path):
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    _plt().close(fig)


def plot_friction(section, path):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    rows = [r for r in section["rows"] if r["per_signal"]]
    for i, name in enumerate(section["signals"]):
        color = f"C{i}"
        ax.loglog([r["width"] for r in rows], [max(r["per_signal"][name], 1e-17) for r in rows], "o-",
                  color=color, label=f"{name}: change from the previous width")
        ax.loglog([r["width"] for r in section["rows"]], [max(r["to_exact"][name], 1e-17) for r in section["rows"]],
                  "s--", color=color, ms=3, lw=0.9, label=f"{name}: distance to the exact law")
    for level in CONVERGENCE_LEVELS:
        ax.axhline(level, color="0.6", ls=":", lw=0.8)
    ax.invert_xaxis()
    ax.set_xlabel("sgn() width (rad/s)")
    ax.set_ylabel("max |a - b| / max |b|")
    ax.set_title(f"Friction law convergence (pseudosteady, {section['t_end']:g} s)")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7)
    _save(fig, path)


def plot_tolerance(section, path):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    rows = section["rows"]
    ax.loglog([r["rtol"] for r in rows], [r["error"] for r in rows], "ko-", lw=2, label="max over signals")
    for name in section["signals"]:
        ax.loglog([r["rtol"] for r in rows], [max(r["per_signal"][name], 1e-17) for r in rows], ".--", lw=0.8,
                  label=name)
    order = section["order"]
    ax.set_xlabel("solver.rtol")
    ax.set_ylabel(f"error vs rtol {REF_RTOL:g} reference")
    ax.set_title(f"Tolerance convergence (width 0.1, {section['t_end']:g} s): order "
                 f"{'n/a' if order is None else format(order, '.2f')}")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)


def plot_long_run(section, path):
    plt = _plt()
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ser = section["series"]
    ax[0].semilogy(ser["t"], np.maximum(ser["energy_drift"], 1e-18), "k-")
    ax[0].set_ylabel("|E - E0| / E0 (window max)")
    ax[0].set_title(f"Conservative scene, {section['t_end']:g} s: drift {section['energy_drift']:.2e}")
    ax[1].semilogy(ser["t"], np.maximum(ser["holonomic_residual"], 1e-18), label="holonomic (Eq. 8)")
    ax[1].semilogy(ser["t"], np.maximum(ser["rolling_residual"], 1e-18), label="rolling (Eqs. 9-10)")
    ax[1].set_ylabel("constraint residual (window max)")
    ax[1].set_xlabel("t (s)")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    _save(fig, path)


def plot_end_of_motion(section, path):
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [1.3, 1]})
    longest = {}
    for r in section["rows"]:          # the runs of a scene agree until each stops: draw the longest
        if r["scene"] not in longest or r["t_stop"] > longest[r["scene"]]["t_stop"]:
            longest[r["scene"]] = r
    colors = dict(zip(longest, ("tab:blue", "tab:orange", "tab:green", "tab:red")))
    for name, r in longest.items():
        t, th = r["_curve"]
        ax[0].semilogy(t, np.maximum(th, 1e-6), lw=1, color=colors[name], label=name)
    markers = {}
    for r in section["rows"]:
        m = markers.setdefault(r["stop_reason"], "oxs^v"[len(markers) % 5])
        ax[0].semilogy([r["t_stop"]], [max(r["theta_deg_last"], 1e-6)], m, color=colors[r["scene"]], ms=7,
                       mfc="none", label=f"stop: {r['stop_reason']}"
                       if f"stop: {r['stop_reason']}" not in ax[0].get_legend_handles_labels()[1] else None)
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("theta (deg)")
    ax[0].set_title("Approach to the end of motion")
    ax[0].grid(True, alpha=0.3)
    ax[0].legend(fontsize=7)
    ax[1].axis("off")
    cells = [[r["scene"], f"{r['theta_min_deg']:g}", r["stop_reason"], f"{r['t_stop']:.3f}",
              f"{r['theta_deg_last']:.2g}", f"{r['phidot_last']:.4g}", str(r["steps"]), "yes" if r["finite"] else "NO"]
             for r in section["rows"]]
    table = ax[1].table(cellText=cells, colLabels=["scene", "theta_min", "stop", "t_stop (s)", "theta (deg)",
                                                   "phi' (rad/s)", "steps", "finite"], loc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(7)
    table.scale(1, 1.3)
    _save(fig, path)


def plot_stiffness(section, path):
    plt = _plt()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
    paper_width = section["widths"][0]
    for model in MODELS:
        rows = [r for r in section["rows"] if r["model"] == model and r["width"] == paper_width]
        E = [r["E"] for r in rows]
        ax[0].loglog(E, [r["rhs_evaluations"] for r in rows], "o-", label=model)
        ax[1].loglog(E, [max(r["run_s"], 1e-5) for r in rows], "o-", label=model)
    styles = {"theta": "o-", "phidot": "s-", "Fz_late": "^-"}
    for width, ls in zip(section["widths"], ("-", "--")):
        rows = [r for r in section["rows"] if r["model"] == "rigid" and r["width"] == width]
        for name, style in styles.items():
            ax[2].loglog([r["E"] for r in rows], [max(r["distance"][name], 1e-17) for r in rows], style[:1] + ls,
                         ms=4, label=f"rigid {name}, width {width:g}")
    ax[2].axhline(HANDOVER_ERROR, color="0.6", ls=":")
    ax[0].set_ylabel(f"RHS evaluations (width {paper_width:g})")
    ax[1].set_ylabel(f"run time (s, median; width {paper_width:g})")
    ax[2].set_ylabel("rigid (= quasistatic) vs flexible")
    for a in ax:
        a.set_xlabel("E (Pa)")
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    ho, hm = section["handover"], section["handover_motion"]
    show = lambda E: "none in the grid" if E is None else f"{E:.3g} Pa"
    fig.suptitle(f"Stiffness ({section['t_end']:g} s, fs {section['fs']:g}), friction width {paper_width:g}: "
                 f"hand-over to rigid at E = {show(ho['rigid']['E'])} (theta, phi', Fz), {show(hm['rigid']['E'])} "
                 f"(theta, phi' only)", fontsize=10)
    _save(fig, path)


def plot_fuzz(summary, records, path):
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.4))
    labels = ["finished"] + [f"stopped: {k}" for k in sorted(summary["stopped"])] + ["rejected", "crashes", "nonfinite"]
    counts = ([summary["finished"]] + [summary["stopped"][k] for k in sorted(summary["stopped"])]
              + [summary["rejected"], summary["crashes"], summary["nonfinite"]])
    colors = ["tab:green"] + ["tab:blue"] * len(summary["stopped"]) + ["0.6", "tab:red", "tab:red"]
    ax[0].bar(range(len(labels)), counts, color=colors)
    ax[0].set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=8)
    for i, c in enumerate(counts):
        ax[0].text(i, c, str(c), ha="center", va="bottom", fontsize=8)
    ax[0].set_title(f"Fuzz outcomes ({summary['scenes']} scenes)")
    closures = [r["energy_closure"] for r in records if r.get("energy_closure") is not None]
    closures = np.log10(np.maximum(np.array(closures, dtype=float), 1e-17)) if closures else np.array([])
    if closures.size:
        ax[1].hist(closures, bins=30, color="tab:blue")
    ax[1].axvline(math.log10(ENERGY_CLOSURE_TOL), color="tab:red", ls=":")
    ax[1].set_xlabel("log10 energy-budget closure max |E + W - E0| / E0")
    ax[1].set_ylabel("scenes")
    worst = summary["worst_energy_closure"]
    ax[1].set_title(f"energy budget: worst {'n/a' if worst is None else format(worst, '.2e')} "
                    f"(dotted: {ENERGY_CLOSURE_TOL:g})")
    _save(fig, path)


FIGURES = {
    "friction_law.png": "Friction-law convergence",
    "tolerance.png": "Tolerance convergence",
    "long_run.png": "Long run: energy drift and constraint residuals",
    "end_of_motion.png": "End of motion",
    "stiffness.png": "Stiffness: cost and accuracy per model",
    "fuzz.png": "Fuzz outcomes",
}


def write_index(summary, path):
    """A small HTML page: the key numbers and the figures."""
    fz = summary["fuzz"]
    lines = [
        ("fuzz", f"{fz['scenes']} scenes: {fz['finished']} finished, stopped {fz['stopped']}, {fz['rejected']} "
                 f"rejected, {fz['crashes']} crashes, {fz['nonfinite']} non-finite; worst energy closure "
                 f"{fz['worst_energy_closure']}"),
        ("friction law converged width", str(summary["friction_law_converged_width"])),
        ("tolerance order", str(summary["tolerance_order"])),
        ("long run", f"{summary['long_run']['t_end']:g} s: energy drift {summary['long_run']['energy_drift']:.3g}, "
                     f"max constraint residual {summary['long_run']['max_constraint_residual']:.3g}"),
        ("end of motion", "; ".join(f"{r['scene']} (theta_min {r['theta_min_deg']:g}): {r['stop_reason']} at "
                                    f"{r['t_stop']:.3f} s" for r in summary["end_of_motion"]["rows"])),
        ("stiffness hand-over (theta, phi', Fz)", str(summary["stiffness"]["handover"])),
        ("stiffness hand-over (theta, phi')", str(summary["stiffness"]["handover_motion"])),
        ("fuzz: analysis stage", f"{fz['analysis_crashes']} crashes of measure(); {fz['empty_trajectories']} "
                                 f"trajectories with no sample"),
        ("run time", f"{summary['run_s']:.1f} s"),
    ]
    rows = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in lines)
    figs = "\n".join(f'<h2>{html.escape(title)}</h2>\n<img src="{name}" alt="{html.escape(title)}">'
                     for name, title in FIGURES.items())
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>euler-disk stress</title>
<style>body{{font-family:sans-serif;max-width:1200px;margin:1em auto}} th{{text-align:left;padding-right:1em;
vertical-align:top}} img{{max-width:100%}}</style></head>
<body><h1>euler-disk stress report{' (quick)' if summary['quick'] else ''}</h1>
<table>{rows}</table>
<p>All numbers: <a href="summary.json">summary.json</a>.</p>
{figs}
</body></html>
"""
    with atomic_path(path) as tmp:
        tmp.write_text(page)


# ----------------------------------------------------------------------------- entry point


def run_stress(*, out_dir="reports/stress", quick=False, n_fuzz=200, seed=0, progress=None):
    """Run every stress section; write ``summary.json``, the PNGs and ``index.html`` into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Output folder, created if missing.
    quick : bool
        A tiny version of every section (few widths, 2 tolerances, 5 s long run, 3 fuzz
        scenes, 2 stiffness values), for tests.
    n_fuzz : int
        Fuzz scenes (3 with ``quick``).
    seed : int
        Seed of the fuzz draws; scene i is reproducible from (seed, i) by :func:`fuzz_scene`.
    progress : callable, optional
        Called with one line of text per step.

    Returns
    -------
    dict
        The summary (as written to ``summary.json``).
    """
    say = _say(progress)
    started = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if quick:
        n_fuzz = min(n_fuzz, 3)

    warm = simulate(paper_scene(t_end=0.01))
    say(f"kernel ready in {warm.stats['compile_s']:.1f} s")
    timings = {}

    def timed(name, fn, *args, **kwargs):
        tick = time.perf_counter()
        result = fn(*args, **kwargs)
        timings[name] = time.perf_counter() - tick
        return result

    friction = timed("friction_law", friction_law_section, quick=quick, progress=progress)
    tolerance = timed("tolerance", tolerance_section, quick=quick, progress=progress)
    long_run = timed("long_run", long_run_section, quick=quick, progress=progress)
    eom = timed("end_of_motion", end_of_motion_section, quick=quick, progress=progress)
    stiffness = timed("stiffness", stiffness_section, quick=quick, progress=progress)
    fuzz, records = timed("fuzz", fuzz_section, n=n_fuzz, seed=seed, progress=progress)

    curves = [r.pop("_curve") for r in eom["rows"]]
    summary = {
        "quick": bool(quick),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "friction_law": friction["rows"],
        "friction_law_converged_width": friction["converged_width"],
        "friction_law_settings": {"t_end": friction["t_end"], "signals": friction["signals"],
                                  "max_rel_change": "per signal max|a-b|/max|b| between this width (b) and the "
                                                    "previous, coarser one (a), over the common samples",
                                  "to_exact": "the same measure against the exact law (b)", "exact": friction["exact"]},
        "tolerance": tolerance["rows"],
        "tolerance_order": tolerance["order"],
        "tolerance_settings": {k: tolerance[k] for k in ("t_end", "friction_width", "reference", "signals",
                                                         "order_fit_rtols")},
        "long_run": long_run,
        "end_of_motion": eom,
        "stiffness": stiffness,
        "fuzz": fuzz,
        "section_s": timings,
    }
    say("plots")
    for r, curve in zip(eom["rows"], curves):
        r["_curve"] = curve
    plot_friction(friction, out_dir / "friction_law.png")
    plot_tolerance(tolerance, out_dir / "tolerance.png")
    plot_long_run(long_run, out_dir / "long_run.png")
    plot_end_of_motion(eom, out_dir / "end_of_motion.png")
    plot_stiffness(stiffness, out_dir / "stiffness.png")
    plot_fuzz(fuzz, records, out_dir / "fuzz.png")
    for r in eom["rows"]:
        r.pop("_curve")
    summary["run_s"] = time.perf_counter() - started
    write_json(out_dir / "fuzz_scenes.json", records)
    write_index(summary, out_dir / "index.html")
    write_json(out_dir / "summary.json", summary)
    say(f"stress done in {summary['run_s']:.1f} s: fuzz {fuzz['finished']} finished, stopped {fuzz['stopped']}, "
        f"{fuzz['rejected']} rejected, {fuzz['crashes']} crashes, {fuzz['nonfinite']} non-finite")
    return summary
