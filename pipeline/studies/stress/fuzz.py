"""Fuzzing: scenes drawn from a wide physical box, run and analysed, their outcomes counted."""
import math
import re
import time
import traceback
import warnings

import numpy as np

from ... import physics
from ...analysis.measure import measure
from ...physics.friction import DEFAULT_WIDTH as DEFAULT_SIGN_WIDTH
from ...scene import SceneError, scene_from_dict
from ...simulation import sample_rate, simulate
from .scenes import finite_run, paper_scales, say_to


FUZZ_FS_CAP = 5000.0

FUZZ_MAX_STEPS = 400_000


ENERGY_CLOSURE_TOL = 1e-6       # an energy budget "closes" below this
#: The plate model's mode lists a fuzz scene may draw.
PLATE_MODES = ([[0, 1]], [[0, 1], [2, 0]], [[2, 0], [3, 0]], [[0, 1], [1, 1]])


def _loguniform(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def fuzz_scene(seed, index):
    """The raw scene mapping of fuzz scene ``index`` (reproducible from ``(seed, index)``).

    Box: R 0.01-1 m, c/R 0.005-0.1, E 1e8-1e12 Pa, rho 500-20000 kg/m^3 (log-uniform),
    nu 0-0.49, theta 3-85 deg; half the starts pseudosteady with b in (-R cos(theta)/6, R/2)
    (its valid range, open at the bound), half axis spin with |omega| 0.1-30 rad/s
    (log-uniform, either sign); d = (u1 45, u2 4.5, u3 1.5) N m and beta = u 200 kg/s scaled
    by m g R and m of the disk over the paper's; t_end 0.5-3 s; P, phi, psi random; on half the
    scenes each, rolling resistance u 1e-3 R, an air layer of 1e-6-1e-3 Pa s (log-uniform, up to
    50 times air's) and Coulomb contact with mu 0.1-1, and on half the rolling ones the plate
    model (one of :data:`PLATE_MODES`, free shapes, the exact friction law), drawn last so that the
    other draws stay those of the earlier box.
    """
    rng = np.random.default_rng([int(seed), int(index)])
    R = _loguniform(rng, 0.01, 1.0)
    c = R * _loguniform(rng, 0.005, 0.1)
    E = _loguniform(rng, 1e8, 1e12)
    rho = _loguniform(rng, 500.0, 20000.0)
    nu = float(rng.uniform(0.0, 0.49))
    theta = float(rng.uniform(3.0, 85.0))
    mass = rho * c * math.pi * R ** 2
    paper_mass, paper_mgr = paper_scales()
    d_scale = mass * 9.81 * R / paper_mgr
    d = [float(u * m * d_scale) for u, m in zip(rng.uniform(0, 1, 3), (45.0, 4.5, 1.5))]
    beta = float(rng.uniform(0, 200.0) * mass / paper_mass)
    common = {"theta_deg": theta, "P": [float(v) for v in rng.uniform(-1, 1, 2)],
              "phi_deg": float(rng.uniform(0, 360)), "psi_deg": float(rng.uniform(0, 360))}
    if rng.uniform() < 0.5:
        bound = -R * math.cos(math.radians(theta)) / 6.0
        b = float(bound + (0.5 * R - bound) * rng.uniform(1e-3, 1.0))
        initial = {"kind": "pseudosteady", "b": b, **common}
    else:
        omega = _loguniform(rng, 0.1, 30.0) * (1 if rng.uniform() < 0.5 else -1)
        initial = {"kind": "axis_spin", "omega": omega, **common}
    t_end = float(rng.uniform(0.5, 3.0))
    rolling = float(rng.uniform(0, 1e-3) * R) if rng.uniform() < 0.5 else 0.0
    air = _loguniform(rng, 1e-6, 1e-3) if rng.uniform() < 0.5 else 0.0
    contact = ({"law": "coulomb", "mu": float(rng.uniform(0.1, 1.0))} if rng.uniform() < 0.5
               else {"law": "rolling"})
    plated = rng.uniform() < 0.5 and contact["law"] == "rolling"
    modes = PLATE_MODES[int(rng.integers(len(PLATE_MODES)))]
    return {
        "model": "plate" if plated else "flexible",
        **({"plate": {"modes": modes}} if plated else {}),
        "disk": {"E": E, "rho": rho, "nu": nu, "R": R, "c": c},
        "g": 9.81,
        "dissipation": {"d": d, "beta": beta, "rolling_resistance": rolling, "air_viscosity": air},
        "initial": initial,
        "t_end": t_end,
        "friction": {"sign": "exact" if plated else "smooth", "width": DEFAULT_SIGN_WIDTH},
        "contact": contact,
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
    fs = min(sample_rate(scene), FUZZ_FS_CAP)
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
    finite = finite_run(traj)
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
                summary = measure(traj.signals, scene, traj.fs, solver=traj.stats, contact=traj.contact).summary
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
    say = say_to(progress)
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
