"""Work-precision benchmark: the project's compiled loop against scipy's ``solve_ivp``.

For each benchmark scene, every method is run over a sweep of relative tolerances; each
run is scored by its **error** against a reference solution and its **cost** (median wall
time of several runs, and right-hand-side evaluations). The curves error-vs-time and
error-vs-evaluations are the SciML-style work-precision diagram.

* **Scenes** (:data:`BENCH_SCENES`): the paper's pseudosteady scene (16 s requested; it
  stops at theta = 1 deg, ~15.23 s), the paper's nonsteady scene (axis spin omega = -1.5,
  d = [15, 1.5, 0], 16 s), a smooth-friction scene (pseudosteady start, friction width
  0.1 rad/s, 8 s) and the paper's pseudosteady scene under the exact friction law (scipy
  then runs the same chain of friction segments: both go through
  :func:`pipeline.integrate.driver.run`, with another stepper).
* **Reference**: the project's integrator at rtol :data:`REF_RTOL` (1e-13), checked against
  scipy's Radau (an independent, implicit method) at tight tolerance on the same right-hand
  side; the largest difference between the two is the reference's error estimate. Two more
  checks are recorded: the project's own run at rtol 3e-14 (self-convergence) and scipy's
  DOP853 at 1e-13 (same tableau, independent implementation).
* **Project**: :func:`pipeline.simulation.simulate` with ``solver.rtol`` swept, as the scene
  asks (``ours``: ``solver.method`` auto) and held to DOP853 (``ours_dop853``: what the
  switch to Rodas5P buys, ``speedup_vs_dop853_only``); time =
  ``stats["run_s"]`` (the kernel is compiled or loaded before timing), median of ``repeats``
  runs (more for runs of a few ms, see :meth:`Point.planned_runs`).
* **scipy**: ``solve_ivp`` with RK45, DOP853, Radau and LSODA
  (:class:`pipeline.integrate.steppers.ScipyStepper`), driven by the same compiled
  ``pipeline.physics.rhs`` wrapped as ``f(t, y)`` (allocating its output), the same
  per-component ``atol`` (:func:`pipeline.simulation.absolute_tolerance`), the same start,
  outputs at the same sample times (``t_eval``) and the theta_min stop as a terminal event
  (with the exact law, the switch events too). Radau and LSODA
  estimate their Jacobians themselves. Time = wall time of the ``solve_ivp`` call, median of
  up to ``repeats`` runs (fewer for slow runs, see :func:`run_repeats`); RHS evaluations are
  counted in the wrapper, so they include the Jacobian's finite differences.
* **Timing order**: each point is run once (and scored), then timed again round-robin over
  the method's tolerances (:func:`time_rounds`), so its runs are spread over the sweep; and
  ours (``solver.method`` as the scene asks) runs one more round after each scipy method's
  sweep, so its median spans the minutes in which scipy was timed (the machine's speed drifts
  within one process).
* **Error** of a run: for each of theta, phi', w1 and Fz (recomputed from the sampled states
  by :func:`pipeline.simulation.sample_signals`), max over the samples both runs hold of
  |x - x_ref|, divided by max |x_ref|; the run's error is the largest of the four. A run
  that covers less than :data:`MIN_SPAN` of the reference's samples is marked invalid.
* **Speedup** at a matched error E: for every method, the cost at error E interpolated
  log-log along its Pareto front (the runs that are more accurate than every cheaper run);
  the fastest scipy method's time over ours. ``null`` where a method does not reach E.
  ``speedup_vs_scipy_min_times`` repeats it with the best instead of the median times (a
  check against a busy machine; ``machine.load_average_*`` records how busy it was).
* **Side checks**: ``memory`` (tracemalloc peaks, :func:`memory_check`), ``linearity`` (run
  time against simulated time, :func:`linearity_check`), ``profile`` (motion vs lift-off
  check vs loop, :func:`kernel_profile`) and ``compile_s`` (:func:`compile_times`).

:func:`run_bench` writes ``work_precision.json`` and ``work_precision.png``; it prints
nothing itself, messages go to the ``progress`` callback.
"""
import copy
import dataclasses
import gc
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from pathlib import Path

import numba
import numpy as np
import scipy

from . import physics
from ._numba_cache import package_cache
from .integrate import rk
from .io import atomic_path, write_json
from .physics import parameters as P
from .physics.dynamics import dynamics_at as _dynamics_at
from .scene import Scene, scene_from_dict
from .integrate import driver
from .integrate.steppers import CompiledStepper, ScipyStepper
from .simulation import DISK_BINDINGS, disk_problem, integrate_disk, sample_rate, simulate, trajectory

PAPER_DISK = {"E": 193e9, "rho": 7860, "nu": 0.30, "R": 0.5, "c": 0.01}
_PSEUDOSTEADY_START = {"kind": "pseudosteady", "theta_deg": 20, "b": 0.0, "P": [1.0, 1.0], "phi_deg": 0, "psi_deg": 0}

#: The benchmark scenes, as scene dicts (:func:`pipeline.scene.scene_from_dict`).
BENCH_SCENES = {
    "pseudosteady": {
        "disk": PAPER_DISK, "g": 9.81, "dissipation": {"d": [30, 3, 0], "beta": 100},
        "initial": _PSEUDOSTEADY_START, "t_end": 16.0,
    },
    "nonsteady": {
        "disk": PAPER_DISK, "g": 9.81, "dissipation": {"d": [15, 1.5, 0], "beta": 100},
        "initial": {"kind": "axis_spin", "theta_deg": 20, "omega": -1.5, "P": [1.0, 1.0], "phi_deg": 0, "psi_deg": 0},
        "t_end": 16.0,
    },
    "smooth": {
        "disk": PAPER_DISK, "g": 9.81, "dissipation": {"d": [30, 3, 0], "beta": 100},
        "initial": _PSEUDOSTEADY_START, "t_end": 8.0, "friction": {"sign": "smooth", "width": 0.1},
    },
    "pseudosteady_exact": {
        "disk": PAPER_DISK, "g": 9.81, "dissipation": {"d": [30, 3, 0], "beta": 100},
        "initial": _PSEUDOSTEADY_START, "t_end": 16.0, "friction": {"sign": "exact"},
    },
}

#: The project's integrator as the scene asks (``solver.method``, default ``auto``), and the
#: same loop held to DOP853 (what the automatic switch to Rodas5P buys).
OURS, OURS_EXPLICIT = "ours", "ours_dop853"
PROJECT_METHODS = {OURS: None, OURS_EXPLICIT: "dop853"}
SCIPY_METHODS = ("RK45", "DOP853", "Radau", "LSODA")
METHODS = tuple(PROJECT_METHODS) + SCIPY_METHODS
ERROR_SIGNALS = ("theta", "phidot", "w1", "Fz")
TARGETS = (1e-4, 1e-6, 1e-8)

REF_RTOL = 1e-13            # the project's reference run
SELF_CHECK_RTOL = 3e-14     # its self-convergence check
DOP853_CHECK_RTOL = 1e-13   # scipy DOP853 check (same tableau, independent code)
RADAU_CHECK_RTOL = 1e-12    # scipy Radau check (independent method); ~55 s on the paper's scene
QUICK_RADAU_CHECK_RTOL = 1e-11

#: A run must hold this fraction of the reference's samples to be scored as valid.
MIN_SPAN = 0.99
#: Skip a method's remaining (tighter) tolerances once one of its runs took longer, s.
SCIPY_CAP_S = 30.0
QUICK_SCIPY_CAP_S = 10.0
#: A single scipy run is stopped after this long, s (it reports ``over the wall cap`` and is
#: scored on the samples it reached, i.e. invalid): explicit methods on a stiff knee can take
#: hours.
SCIPY_RUN_CAP_S = 180.0
QUICK_SCIPY_RUN_CAP_S = 30.0
QUICK_T_END = 0.5

_DECADES = [10.0 ** -k for k in range(3, 13)]            # 1e-3 .. 1e-12
_HALF_DECADES = [10.0 ** (-k / 2) for k in range(6, 25)]  # 1e-3, 3.2e-4, ..., 1e-12


#: Tolerance grids of the full run (chosen to keep it within ~15 min on 2 cores).
FULL_TOLERANCES = {
    OURS: _HALF_DECADES,
    OURS_EXPLICIT: _DECADES,
    "RK45": [10.0 ** -k for k in range(3, 11)],     # 1e-3 .. 1e-10 (5th order: slow when tight)
    "DOP853": _DECADES,
    "Radau": [10.0 ** -k for k in range(3, 11)],    # 1e-3 .. 1e-10 (1e-10: ~18 s on the paper's scene)
    "LSODA": [10.0 ** -k for k in range(3, 12)],    # 1e-3 .. 1e-11
}
QUICK_TOLERANCES = {m: [1e-4, 1e-7, 1e-10] for m in METHODS}


# ----------------------------------------------------------------------------- scenes


def bench_scenes(scenes=None, *, quick=False):
    """The scenes to benchmark, as ``{name: Scene}``.

    ``scenes`` may be None (all of :data:`BENCH_SCENES`), a list of names of
    :data:`BENCH_SCENES` or of :class:`Scene` objects, or a dict of name to a scene dict
    or :class:`Scene`. With ``quick``, every scene's ``t_end`` is cut to 0.5 s.
    """
    if scenes is None:
        scenes = list(BENCH_SCENES)
    if isinstance(scenes, dict):
        items = list(scenes.items())
    else:
        items = []
        for s in scenes:
            if isinstance(s, Scene):
                items.append((s.name, s))
            elif s in BENCH_SCENES:
                items.append((s, BENCH_SCENES[s]))
            else:
                raise ValueError(f"scenes: unknown benchmark scene {s!r}; choose from {sorted(BENCH_SCENES)}")
    out = {}
    for name, s in items:
        scene = s if isinstance(s, Scene) else scene_from_dict(copy.deepcopy(dict(s)), name=name)
        if quick:
            scene = dataclasses.replace(scene, t_end=min(scene.t_end, QUICK_T_END))
        out[name] = scene
    return out


def with_rtol(scene, rtol):
    """``scene`` with ``solver.rtol`` replaced."""
    return dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, rtol=float(rtol)))


# ----------------------------------------------------------------------------- errors


def signal_errors(signals, ref):
    """Per-signal error of ``signals`` against ``ref`` over the samples both hold.

    Returns ``(errors, n)``: ``errors[name] = max |x - x_ref| / max |x_ref|`` (the
    denominator over the reference's whole span) for :data:`ERROR_SIGNALS`, and ``n``, the
    number of samples compared.
    """
    n = min(len(signals["t"]), len(ref["t"]))
    errors = {}
    for name in ERROR_SIGNALS:
        x, x_ref = np.asarray(signals[name][:n]), np.asarray(ref[name])
        peak = float(np.max(np.abs(x_ref))) if x_ref.size else 0.0
        diff = float(np.max(np.abs(x - x_ref[:n]))) if n else math.inf
        errors[name] = diff / peak if peak > 0.0 else diff
        if not math.isfinite(errors[name]):
            errors[name] = math.inf
    return errors, n


def _score(row, signals, ref):
    errors, n = signal_errors(signals, ref)
    row["errors"] = errors
    row["error"] = max(errors.values())
    row["n_compared"] = n
    row["valid"] = bool(n >= MIN_SPAN * len(ref["t"]) and math.isfinite(row["error"]))
    return row


# ----------------------------------------------------------------------------- runs


#: Short runs of ours are repeated until they add up to this, s (at most OURS_MAX_RUNS runs).
OURS_MIN_TOTAL_S = 0.25
OURS_MAX_RUNS = 25


@dataclasses.dataclass
class Point:
    """One (method, tolerance) point of a sweep: its scored row and how to time it again.

    ``row["seconds_all"]`` holds the first run's time; :func:`time_rounds` adds the others and
    sets ``seconds`` (median), ``seconds_min`` and ``runs``.
    """

    row: dict
    signals: dict
    again: object  # callable() -> seconds of one more run
    project: bool

    def planned_runs(self, repeats):
        """Timed runs in all: :func:`run_repeats`; ours' runs of a few ms also until they add
        up to :data:`OURS_MIN_TOTAL_S` (at most :data:`OURS_MAX_RUNS`), because a 5 ms run's
        median of 5 is at the mercy of the machine."""
        first = self.row["seconds_all"][0]
        n = run_repeats(first, repeats)
        if self.project:
            n = max(n, min(OURS_MAX_RUNS, math.ceil(OURS_MIN_TOTAL_S / max(first, 1e-9))))
        return n


def time_rounds(points, repeats):
    """Time every point again, round-robin over the points, and set their medians.

    Round k runs each point that still wants a k-th run, so the runs of one point are spread
    over the whole sweep: a slow spell of the machine lands on one run of many points, not on
    all the runs of one (the medians of back-to-back repeats moved the paper's 1e-6 ratio from
    28x to 17x between two runs of the benchmark).
    """
    wanted = [pt.planned_runs(repeats) for pt in points]
    for k in range(1, max(wanted, default=1)):
        for pt, n in zip(points, wanted):
            if k < n:
                pt.row["seconds_all"].append(pt.again())
    return set_medians(points)


def set_medians(points):
    """Set ``seconds`` (median), ``seconds_min`` and ``runs`` of each point from its ``seconds_all``."""
    for pt in points:
        times = pt.row["seconds_all"]
        pt.row.update(seconds=statistics.median(times), seconds_min=min(times), runs=len(times))
    return points


def first_run_ours(scene, rtol, *, method=None):
    """The project's integrator at ``rtol``, run once: a :class:`Point`.

    ``method`` overrides the scene's ``solver.method`` (None keeps it). ``row``:
    ``tolerance``, ``seconds_all`` (``stats["run_s"]``), ``rhs_evals``, ``steps``,
    ``rejected_steps``, ``implicit_steps``, ``method_switches``, ``t_stop_s``, ``stop_reason``
    (and ``segments`` with the exact law).
    """
    scene = with_rtol(scene, rtol)
    if method is not None:
        scene = dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, method=method))
    traj = simulate(scene)
    row = {
        "tolerance": float(rtol), "seconds_all": [traj.stats["run_s"]],
        "rhs_evals": traj.stats["rhs_evaluations"], "steps": traj.stats["steps"],
        "rejected_steps": traj.stats["rejected_steps"], "implicit_steps": traj.stats["implicit_steps"],
        "method_switches": traj.stats["method_switches"],
        "t_stop_s": traj.t_stop, "stop_reason": traj.stop_reason,
    }
    if scene.friction.sign == "exact":
        row["segments"] = 1 + sum(traj.stats["friction_segments"].values())
    return Point(row, traj.signals, lambda: simulate(scene).stats["run_s"], project=True)


def run_repeats(first_s, repeats):
    """Runs of a configuration whose first run took ``first_s``: all ``repeats`` when fast,
    3 under 3 s, 1 beyond."""
    if first_s < 0.5:
        return max(1, repeats)
    if first_s < 3.0:
        return min(max(1, repeats), 3)
    return 1


def run_scipy(scene, method, rtol, *, wall_cap=math.inf):
    """``solve_ivp(method)`` on ``scene`` at ``rtol``, through the project's driver (the same
    segments, events and stops as :func:`simulate`): a :class:`pipeline.simulation.Trajectory`.

    A run still going after ``wall_cap`` seconds stops as ``failed: over the wall cap``, the
    samples of its finished segments kept. ``stats`` holds the stepper's counters
    (:meth:`pipeline.integrate.steppers.ScipyStepper.counters`) and ``run_s``.
    """
    problem = disk_problem(with_rtol(scene, rtol))
    return trajectory(problem, driver.run(problem, ScipyStepper(method, wall_cap=wall_cap)))


def first_run_scipy(scene, method, rtol, *, wall_cap=math.inf):
    """:func:`run_scipy`, run once: a :class:`Point` (row as :func:`first_run_ours`, with
    ``rhs_evals`` counting every call of the right-hand side, plus ``nfev``, ``njev``, ``nlu``,
    and ``warnings`` when there were any)."""
    traj = run_scipy(scene, method, rtol, wall_cap=wall_cap)
    st = traj.stats
    row = {
        "tolerance": float(rtol), "seconds_all": [st["run_s"]], "rhs_evals": st["rhs_calls"], "nfev": st["nfev"],
        "njev": st["njev"], "nlu": st["nlu"], "t_stop_s": traj.t_stop, "stop_reason": traj.stop_reason,
    }
    if scene.friction.sign == "exact":
        row["segments"] = 1 + sum(st["friction_segments"].values())
    if st["warnings"]:
        row["warnings"] = st["warnings"]
    return Point(row, traj.signals, lambda: run_scipy(scene, method, rtol, wall_cap=wall_cap).stats["run_s"],
                 project=False)


# ----------------------------------------------------------------------------- reference


def reference(scene, *, quick=False, progress=None):
    """The scene's reference signals and a record of how far they can be trusted."""
    say = progress or (lambda msg: None)
    traj = simulate(with_rtol(scene, REF_RTOL))
    ref = traj.signals
    info = {
        "method": "ours", "rtol": REF_RTOL, "seconds": traj.stats["run_s"], "steps": traj.stats["steps"],
        "rhs_evals": traj.stats["rhs_evaluations"], "t_stop_s": traj.t_stop, "stop_reason": traj.stop_reason,
        "n_samples": len(ref["t"]),
    }
    checks = {}
    tight = simulate(with_rtol(scene, SELF_CHECK_RTOL)).signals
    errors, n = signal_errors(tight, ref)
    checks["self_convergence"] = {"method": "ours", "rtol": SELF_CHECK_RTOL, "errors": errors,
                                  "error": max(errors.values()), "n_compared": n}
    for method, rtol in (("DOP853", DOP853_CHECK_RTOL),
                         ("Radau", QUICK_RADAU_CHECK_RTOL if quick else RADAU_CHECK_RTOL)):
        check = run_scipy(scene, method, rtol)
        seconds = check.stats["run_s"]
        errors, n = signal_errors(check.signals, ref)
        checks[method] = {"method": f"scipy {method}", "rtol": rtol, "errors": errors, "error": max(errors.values()),
                          "n_compared": n, "seconds": seconds, "rhs_evals": check.stats["rhs_calls"],
                          "stop_reason": check.stop_reason, "t_stop_s": check.t_stop}
        say(f"{scene.name}: reference vs scipy {method} (rtol {rtol:g}): {max(errors.values()):.2g} "
            f"({seconds:.1f} s)")
    info["checks"] = checks
    radau = checks["Radau"]
    info["error_estimate"] = radau["error"]
    info["error_estimate_signals"] = radau["errors"]
    info["error_estimate_method"] = (f"largest relative difference from scipy Radau at rtol {radau['rtol']:g} "
                                     "(an upper bound: Radau's own error is included)")
    return ref, info


# ----------------------------------------------------------------------------- work-precision


def pareto_front(rows, key="seconds"):
    """Valid ``(cost, error)`` points, cheapest first, each more accurate than all cheaper ones."""
    pts = sorted((r[key], r["error"]) for r in rows
                 if r.get("valid") and r.get(key) and r.get("error") is not None and 0.0 < r["error"] < math.inf)
    front = []
    for cost, err in pts:
        if not front or err < front[-1][1]:
            front.append((cost, err))
    return front


def cost_at_error(rows, target, key="seconds"):
    """Cost of reaching ``target`` error, interpolated log-log along the Pareto front.

    Returns ``(cost, how)``: ``how`` is ``"interpolated"``, ``"bound"`` (even the cheapest
    run is within ``target``: its cost is an upper bound) or ``"not_reached"`` (cost None).
    """
    front = pareto_front(rows, key)
    if not front or target < front[-1][1]:
        return None, "not_reached"
    if target >= front[0][1]:
        return front[0][0], "bound"
    for (c0, e0), (c1, e1) in zip(front, front[1:]):
        if e0 >= target >= e1:
            w = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(c0) + w * (math.log(c1) - math.log(c0))), "interpolated"
    return None, "not_reached"  # unreachable: the front is monotone


def target_key(target):
    return f"1e{round(math.log10(target))}"


def speedups(methods, key="seconds"):
    """``(speedup_vs_scipy, detail)`` of one scene's method rows at :data:`TARGETS`.

    ``key`` is the cost: ``"seconds"`` (median times) or ``"seconds_min"`` (best times).
    """
    out, detail = {}, {}
    for target in TARGETS:
        tkey = target_key(target)
        ours, ours_how = cost_at_error(methods[OURS]["rows"], target, key)
        per_method = {}
        for m in SCIPY_METHODS:
            if m in methods:
                cost, how = cost_at_error(methods[m]["rows"], target, key)
                evals = cost_at_error(methods[m]["rows"], target, "rhs_evals")[0]
                per_method[m] = {"seconds": cost, "how": how, "rhs_evals": evals}
        reached = {m: v for m, v in per_method.items() if v["seconds"] is not None}
        best = min(reached, key=lambda m: reached[m]["seconds"]) if reached else None
        ratio = None
        if ours is not None and best is not None:
            ratio = reached[best]["seconds"] / ours
        bound = None
        if ratio is not None:
            if ours_how == "bound" and reached[best]["how"] == "bound":
                bound = "unknown (both at their loosest tolerance)"
            elif ours_how == "bound":
                bound = "lower bound (our loosest run is already within the target)"
            elif reached[best]["how"] == "bound":
                bound = "upper bound (the scipy method's loosest run is already within the target)"
        ours_evals = cost_at_error(methods[OURS]["rows"], target, "rhs_evals")[0]
        out[tkey] = ratio
        detail[tkey] = {"cost": key, "ours_s": ours, "ours_how": ours_how, "fastest_scipy": best,
                        "fastest_scipy_s": reached[best]["seconds"] if best else None,
                        "scipy": per_method, "bound": bound, "ours_rhs_evals": ours_evals,
                        "fastest_scipy_rhs_evals": reached[best]["rhs_evals"] if best else None}
    return out, detail


def bench_scene(scene, *, tolerances, repeats, quick, progress=None):
    """Reference, sweeps and speedups of one scene (the scene's JSON record)."""
    say = progress or (lambda msg: None)
    ref, ref_info = reference(scene, quick=quick, progress=progress)
    cap = QUICK_SCIPY_CAP_S if quick else SCIPY_CAP_S
    run_cap = QUICK_SCIPY_RUN_CAP_S if quick else SCIPY_RUN_CAP_S
    methods, ours_points = {}, []
    for method in METHODS:
        points, skipped, slow = [], [], None
        for rtol in tolerances[method]:
            if slow is not None:
                skipped.append({"tolerance": rtol, "reason": f"previous tolerance took {slow:.1f} s > {cap:g} s"})
                continue
            if method in PROJECT_METHODS:
                pt = first_run_ours(scene, rtol, method=PROJECT_METHODS[method])
            else:
                pt = first_run_scipy(scene, method, rtol, wall_cap=run_cap)
            row = _score(pt.row, pt.signals, ref)
            pt.signals = None  # scored: the timing rounds need only the row
            if row["seconds_all"][0] > cap:
                slow = row["seconds_all"][0]
            points.append(pt)
            say(f"{scene.name}: {method:6s} rtol {rtol:.1e}: error {row['error']:.2e}, {row['seconds_all'][0]:.4f} s "
                f"(first run), {row['rhs_evals']} RHS evaluations"
                f"{'' if row['valid'] else ' (INVALID: ' + row['stop_reason'] + ')'}")
        time_rounds(points, repeats)
        say(f"{scene.name}: {method:6s} timed: " + ", ".join(f"{pt.row['tolerance']:.0e} {pt.row['seconds']:.4f} s"
                                                           for pt in points))
        if method == OURS:
            ours_points = points
        elif method in SCIPY_METHODS:  # one more round of ours, between scipy's sweeps
            for pt in ours_points:
                pt.row["seconds_all"].append(pt.again())
            set_medians(ours_points)
        methods[method] = {"kind": "project" if method in PROJECT_METHODS else "scipy.integrate.solve_ivp",
                           "rows": [pt.row for pt in points], "skipped": skipped}
    ratio, detail = speedups(methods)
    ratio_min, _ = speedups(methods, "seconds_min")
    switch_gain = {}
    for target in TARGETS:
        ours, explicit = (cost_at_error(methods[m]["rows"], target)[0] for m in (OURS, OURS_EXPLICIT))
        switch_gain[target_key(target)] = explicit / ours if ours and explicit else None
    return {
        "scene": scene.to_dict(), "fs_hz": sample_rate(scene), "n_samples": ref_info["n_samples"],
        "t_stop_s": ref_info["t_stop_s"], "stop_reason": ref_info["stop_reason"],
        "reference": ref_info, "methods": methods,
        "speedup_vs_scipy": ratio, "speedup_detail": detail, "speedup_vs_scipy_min_times": ratio_min,
        "speedup_vs_dop853_only": switch_gain,
    }


# ----------------------------------------------------------------------------- side checks


def _traced_peak(fn):
    gc.collect()
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def memory_check(scene, *, tolerances=(1e-6, 1e-12)):
    """tracemalloc peaks of the project vs scipy's DOP853, at two tolerances (two step counts).

    Two parts each: ``integration`` (ours: the compiled loop filling its n_samples x 11
    buffer; scipy: the ``solve_ivp`` call) and ``outputs`` (ours: all of :func:`simulate`;
    scipy: ``solve_ivp`` + :func:`sample_signals` + :func:`budget_checks`, the same outputs).
    The project's working arrays inside the compiled loop (16 x 11 stages, the interpolant)
    are allocated by numba, a few kB whatever the step count, and are not traced.
    """
    for stepper in (CompiledStepper(integrate_disk), ScipyStepper("DOP853")):  # load the kernels untraced
        driver.run(disk_problem(dataclasses.replace(scene, t_end=1e-3)), stepper)
    n = disk_problem(scene).n_samples
    out = {"method": "tracemalloc peak of Python/numpy allocations during one call (numba's fixed-size "
                     "work arrays inside the compiled loop are not traced)",
           "scene": scene.name, "n_samples": n, "state_output_bytes": n * P.N_STATE * 8, "runs": []}
    for rtol in tolerances:
        holder = {}
        peak = _traced_peak(lambda: holder.setdefault("drive", _drive(integrate_disk, with_rtol(scene, rtol))))
        steps = holder["drive"].stats["steps"]
        out["runs"].append({"method": OURS, "part": "integration", "rtol": rtol, "steps": steps, "peak_bytes": peak})
        peak = _traced_peak(lambda: simulate(with_rtol(scene, rtol)))
        out["runs"].append({"method": OURS, "part": "outputs", "rtol": rtol, "steps": steps, "peak_bytes": peak})

        gc.collect()
        tracemalloc.start()
        try:
            problem = disk_problem(with_rtol(scene, rtol))
            sol = driver.run(problem, ScipyStepper("DOP853"))
            integration = tracemalloc.get_traced_memory()[1]
            trajectory(problem, sol)
            outputs = max(integration, tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
        steps = sol.stats["event_calls"]
        del sol
        out["runs"].append({"method": "DOP853", "part": "integration", "rtol": rtol, "steps": steps,
                            "peak_bytes": integration})
        out["runs"].append({"method": "DOP853", "part": "outputs", "rtol": rtol, "steps": steps,
                            "peak_bytes": outputs})
    for part in ("integration", "outputs"):
        ours = [r for r in out["runs"] if r["method"] == OURS and r["part"] == part]
        theirs = [r for r in out["runs"] if r["method"] != OURS and r["part"] == part]
        out[part] = {
            "ours_peak_bytes": [r["peak_bytes"] for r in ours],
            "scipy_peak_bytes": [r["peak_bytes"] for r in theirs],
            "ours_peak_ratio_tight_vs_loose": ours[-1]["peak_bytes"] / ours[0]["peak_bytes"],
            "scipy_peak_ratio_tight_vs_loose": theirs[-1]["peak_bytes"] / theirs[0]["peak_bytes"],
            "steps_ratio_tight_vs_loose": ours[-1]["steps"] / max(1, ours[0]["steps"]),
            "scipy_over_ours": [t["peak_bytes"] / o["peak_bytes"] for o, t in zip(ours, theirs)],
        }
    return out


def linearity_check(scene, *, t_ends=(4.0, 8.0, 16.0), repeats=5):
    """Our run time against simulated time on ``scene``; slope of log(time) vs log(t_stop).

    The durations are timed round-robin (:func:`time_rounds`), as the sweeps are."""
    points = [first_run_ours(dataclasses.replace(scene, t_end=float(t_end)), scene.solver.rtol) for t_end in t_ends]
    rows = []
    for t_end, pt in zip(t_ends, time_rounds(points, max(5, repeats))):
        r = pt.row
        rows.append({"t_end": float(t_end), "t_stop_s": r["t_stop_s"], "stop_reason": r["stop_reason"],
                     "seconds": r["seconds"], "steps": r["steps"], "rhs_evals": r["rhs_evals"],
                     "seconds_per_simulated_s": r["seconds"] / r["t_stop_s"],
                     "us_per_step": 1e6 * r["seconds"] / r["steps"], "runs": r["runs"]})
    x = np.log([r["t_stop_s"] for r in rows])
    slope = lambda key: float(np.polyfit(x, np.log([r[key] for r in rows]), 1)[0])  # noqa: E731
    return {"scene": scene.name, "rtol": scene.solver.rtol, "rows": rows,
            "time_exponent": slope("seconds"), "steps_exponent": slope("steps"),
            "note": "exponent 1 = cost linear in simulated time; us_per_step constant = cost linear in steps"}


# The profile's kernels are cached with the package's own (a folder keyed by the package
# source), so a changed ``motion`` can never be loaded stale into them.
with package_cache():
    @numba.njit(cache=True)
    def _rhs_motion_twice(t, y, p, dydt):
        """:func:`pipeline.physics.rhs` with the dynamics evaluated once more (every extra result
        kept alive, the output unchanged): its extra run time over the real kernel is the
        in-situ cost of the dynamics times the evaluations. (The dynamics are inlined: an unused
        result would be optimized away, and with it the work that only it needs.)"""
        udot, velocity, force, power, hold = _dynamics_at(y, physics.knee_rate(y[P.THETADOT], p), p)
        physics.rhs(t, y, p, dydt)
        dydt[P.DISSIPATED] += 0.0 * (sum(udot) + sum(velocity) + sum(force) + power + hold)

    @numba.njit(cache=True)
    def _theta_event_only(t, y, dydt, p, g):
        """The stop on theta alone: :func:`pipeline.physics.events` without the lift-off check
        (no friction switch either: the profile's scene has the smooth law)."""
        g[0] = y[P.THETA] - p[P.THETA_MIN]
        for i in range(1, g.shape[0]):
            g[i] = 1.0

    _LOOP_MOTION_TWICE = rk.compile_loop("bench_motion_twice", **{**DISK_BINDINGS, "rhs": _rhs_motion_twice})
    _LOOP_NO_LIFTOFF = rk.compile_loop("bench_no_liftoff", **{**DISK_BINDINGS, "events": _theta_event_only})


def _drive(loop, scene):
    """Run ``scene`` with a variant of the compiled loop, as :func:`simulate` does: the
    :class:`pipeline.integrate.driver.Solution`."""
    stepper = CompiledStepper(loop, method=scene.solver.method, max_steps=scene.solver.max_steps)
    return driver.run(disk_problem(scene), stepper)


def kernel_profile(scene, *, rtol=None, rounds=7):
    """Where the project's run time goes: ``motion`` vs the lift-off check vs the loop itself.

    Three specializations of the same loop are timed, interleaved, best of ``rounds``: the
    project's kernel, one whose RHS evaluates ``motion`` twice, and one without the lift-off
    event. The differences give motion's in-situ cost per RHS evaluation and the cost of the
    lift-off check; the rest is the loop (stage sums, error norm, dense output, sampling).
    """
    rtol = float(rtol or scene.solver.rtol)
    kernels = {"project": integrate_disk, "motion_twice": _LOOP_MOTION_TWICE, "no_liftoff_check": _LOOP_NO_LIFTOFF}
    scene = with_rtol(scene, rtol)
    compile_s = {name: _drive(kern, dataclasses.replace(scene, t_end=1e-3)).compile_s for name, kern in kernels.items()}
    times = {name: [] for name in kernels}
    stats = {}
    for _ in range(max(1, rounds)):
        for name, kern in kernels.items():
            sol = _drive(kern, scene)
            stats[name] = sol.stats
            times[name].append(sol.run_s)
    best = {name: min(v) for name, v in times.items()}
    steps, rejected, evals = (stats["project"][key] for key in ("steps", "rejected_steps", "rhs_evaluations"))
    motion_s = max(0.0, best["motion_twice"] - best["project"])
    liftoff_s = max(0.0, best["project"] - best["no_liftoff_check"])
    loop_s = best["project"] - motion_s - liftoff_s
    dense_steps = max(0, (evals - 12 * (steps + rejected) - 2) // 3)
    run = best["project"]
    return {
        "scene": scene.name, "rtol": rtol, "rounds": rounds, "seconds_best": best, "seconds_all": times,
        "compile_s": compile_s, "same_steps": stats["project"] == stats["motion_twice"] == stats["no_liftoff_check"],
        "steps": steps, "rejected_steps": rejected, "rhs_evals": evals, "dense_output_steps": dense_steps,
        "rhs_evals_per_step": evals / max(1, steps),
        "us_per_step": 1e6 * run / max(1, steps), "ns_per_rhs_eval_total": 1e9 * run / max(1, evals),
        "motion_ns_per_eval": 1e9 * motion_s / max(1, evals),
        "liftoff_check_ns_per_step": 1e9 * liftoff_s / max(1, steps),
        "share": {"motion": motion_s / run, "liftoff_check": liftoff_s / run, "loop": loop_s / run},
        "note": "motion_twice's second call runs on warm caches, so motion's share is a slight underestimate",
    }


_COMPILE_SNIPPET = """
import json, time
tick = time.perf_counter()
from pipeline.scene import scene_from_dict
from pipeline.simulation import simulate
imported = time.perf_counter() - tick
scene = scene_from_dict({scene!r}, name="compile")
tick = time.perf_counter()
traj = simulate(scene)
print(json.dumps({{"import_s": imported, "compile_s": traj.stats["compile_s"],
                  "first_call_s": time.perf_counter() - tick}}))
"""


def compile_times(first_call_s, *, cold=True):
    """Compile and cache-load times of the kernel.

    ``first_call_s`` is what this process paid before its first timed run. With ``cold``,
    two fresh interpreters measure a compile into an empty cache folder and a load from it.
    """
    out = {"this_process_s": first_call_s, "cold_compile_s": None, "cached_load_s": None}
    if not cold:
        return out
    scene = dict(BENCH_SCENES["smooth"], t_end=0.01)
    code = _COMPILE_SNIPPET.format(scene=scene)
    with tempfile.TemporaryDirectory(prefix="euler-disk-bench-cache-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for key in ("cold_compile_s", "cached_load_s"):
            try:
                res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                     timeout=600, check=True)
                rec = json.loads(res.stdout.strip().splitlines()[-1])
                out[key] = rec["compile_s"]
                out[key.replace("_s", "_first_call_s")] = rec["first_call_s"]
            except (subprocess.SubprocessError, ValueError, IndexError) as exc:
                out[key + "_error"] = str(exc)[:300]
    return out


def machine_info():
    cpu = None
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"python": platform.python_version(), "platform": platform.platform(), "cpu": cpu,
            "cpu_count": os.cpu_count(), "numpy": np.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "load_average_start": _load_average()}


def _load_average():
    try:
        return list(os.getloadavg())
    except OSError:
        return None


# ----------------------------------------------------------------------------- plot


def plot(result, path):
    """Work-precision diagram: error vs time (top) and vs RHS evaluations (bottom), per scene."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    names = list(result["scenes"])
    fig, axes = plt.subplots(2, len(names), figsize=(5.2 * len(names), 8.5), squeeze=False)
    styles = {OURS: ("k", "o", "ours (numba DOP853 + Rodas5P, auto)"),
              OURS_EXPLICIT: ("0.55", "o", "ours, DOP853 only"), "RK45": ("tab:blue", "s", "scipy RK45"),
              "DOP853": ("tab:orange", "^", "scipy DOP853"), "Radau": ("tab:green", "v", "scipy Radau"),
              "LSODA": ("tab:red", "D", "scipy LSODA")}
    for col, name in enumerate(names):
        rec = result["scenes"][name]
        for row, (key, label) in enumerate((("seconds", "wall time (s, median)"), ("rhs_evals", "RHS evaluations"))):
            ax = axes[row][col]
            for m, data in rec["methods"].items():
                pts = [(r[key], r["error"]) for r in data["rows"] if r["valid"] and r["error"] and r[key]]
                if not pts:
                    continue
                color, marker, text = styles.get(m, ("gray", "x", m))
                ax.loglog([p[0] for p in pts], [p[1] for p in pts], color=color, marker=marker, ms=4,
                          lw=2.0 if m == OURS else 1.2, label=text)
            for target in TARGETS:
                ax.axhline(target, color="0.8", lw=0.8, ls=":")
            est = rec["reference"].get("error_estimate")
            if est and est > 0:
                ax.axhspan(ax.get_ylim()[0], est, color="0.92", zorder=0)
                ax.axhline(est, color="0.6", lw=0.8, ls="--")
            ax.set_xlabel(label)
            ax.set_ylabel("max rel. error (theta, phi', w1, Fz)")
            ax.grid(True, which="major", alpha=0.3)
            ax.xaxis.set_minor_formatter(NullFormatter())
            if row == 0:
                sp = rec["speedup_vs_scipy"]
                text = ", ".join(f"{k}: {'-' if v is None else f'{v:.1f}x'}" for k, v in sp.items())
                ax.set_title(f"{name} (t_stop {rec['t_stop_s']:.2f} s)\nspeedup vs fastest scipy: {text}", fontsize=9)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9, frameon=False)
    fig.suptitle("Work-precision: error vs cost (shaded: below the reference's error estimate)", fontsize=10)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------------------- entry point


def _tolerance_grid(tolerances, quick):
    base = QUICK_TOLERANCES if quick else FULL_TOLERANCES
    if tolerances is None:
        return {m: list(base[m]) for m in METHODS}
    if isinstance(tolerances, dict):
        return {m: [float(t) for t in tolerances.get(m, base[m])] for m in METHODS}
    return {m: [float(t) for t in tolerances] for m in METHODS}


def summary_lines(result):
    """One line per scene: the speedup at each matched error."""
    lines = []
    for name, rec in result["scenes"].items():
        parts = []
        for key, ratio in rec["speedup_vs_scipy"].items():
            d = rec["speedup_detail"][key]
            if ratio is None:
                why = "ours not reached" if d["ours_s"] is None else "no scipy method reached it"
                parts.append(f"{key}: n/a ({why})")
            else:
                flag = "" if d["bound"] is None else f", {d['bound'].split(' (')[0]}"
                parts.append(f"{key}: {ratio:.1f}x vs {d['fastest_scipy']}{flag}")
        gain = ", ".join(f"{k}: {'n/a' if v is None else f'{v:.2f}x'}"
                         for k, v in rec["speedup_vs_dop853_only"].items())
        lines.append(f"{name}: speedup at matched error " + "; ".join(parts)
                     + f" [reference error estimate {rec['reference']['error_estimate']:.1e}]"
                     + f"; auto vs DOP853 only: {gain}")
    return lines


def side_lines(result):
    """Compile, memory, linearity and profile results, one line each."""
    c, m, lin, prof = result["compile_s"], result["memory"], result["linearity"], result["profile"]
    fmt = lambda v: "n/a" if v is None else f"{v:.2f} s"  # noqa: E731
    mi = m["integration"]
    return [
        f"compile: this process {fmt(c['this_process_s'])}, cold {fmt(c['cold_compile_s'])}, "
        f"cached load {fmt(c['cached_load_s'])}",
        f"memory ({m['scene']}, {m['n_samples']} samples, steps x{mi['steps_ratio_tight_vs_loose']:.2f}): "
        f"integration ours {[round(b / 1e6, 2) for b in mi['ours_peak_bytes']]} MB, scipy DOP853 "
        f"{[round(b / 1e6, 2) for b in mi['scipy_peak_bytes']]} MB; with signals and checks "
        f"{[round(b / 1e6, 1) for b in m['outputs']['ours_peak_bytes']]} vs "
        f"{[round(b / 1e6, 1) for b in m['outputs']['scipy_peak_bytes']]} MB",
        f"linearity ({lin['scene']}): " + ", ".join(
            f"t_stop {r['t_stop_s']:.2f} s: {1e3 * r['seconds']:.1f} ms, {r['steps']} steps, {r['us_per_step']:.2f} us/step"
            for r in lin["rows"]) + f"; exponent time {lin['time_exponent']:.2f}, steps {lin['steps_exponent']:.2f}",
        f"profile ({prof['scene']}, rtol {prof['rtol']:g}): {prof['us_per_step']:.2f} us/step, "
        f"{prof['rhs_evals_per_step']:.1f} RHS/step; motion {prof['share']['motion']:.0%} "
        f"({prof['motion_ns_per_eval']:.0f} ns/eval), lift-off check {prof['share']['liftoff_check']:.0%}, "
        f"loop {prof['share']['loop']:.0%}"
        + (f"; scipy DOP853 {prof['scipy_dop853_us_per_step']:.1f} us/step" if "scipy_dop853_us_per_step" in prof else ""),
    ]


def run_bench(*, scenes=None, out_dir="reports/bench", tolerances=None, repeats=5, quick=False, progress=None):
    """Run the work-precision benchmark; write ``work_precision.json`` and ``.png`` into ``out_dir``.

    Parameters
    ----------
    scenes : None, list or dict, optional
        Scenes to run (see :func:`bench_scenes`); default all of :data:`BENCH_SCENES`.
    out_dir : str or Path
        Output folder, created if missing.
    tolerances : None, list or dict, optional
        rtol grid for every method (a list) or per method (a dict keyed by ``"ours"`` and
        the scipy method names); default :data:`FULL_TOLERANCES` (:data:`QUICK_TOLERANCES`
        with ``quick``).
    repeats : int
        Timed runs per configuration (the median is reported; slow runs are
        repeated less, see :func:`run_repeats`).
    quick : bool
        A tiny version for tests: t_end cut to 0.5 s, 3 tolerances, at most 2 repeats,
        no cold-compile measurement.
    progress : callable, optional
        Called with one line of text per step of the benchmark and for the summary.

    Returns
    -------
    dict
        The JSON record.
    """
    say = progress or (lambda msg: None)
    started = time.perf_counter()
    if quick:
        repeats = min(repeats, 2)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    chosen = bench_scenes(scenes, quick=quick)
    grid = _tolerance_grid(tolerances, quick)

    first = simulate(dataclasses.replace(next(iter(chosen.values())), t_end=0.01))  # compile or load, untimed
    first_call_s = first.stats["compile_s"]
    say(f"kernel ready (compile or cache load) in {first_call_s:.2f} s")

    result = {
        "benchmark": "work-precision", "quick": bool(quick), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": machine_info(),
        "settings": {
            "repeats": repeats, "tolerances": grid, "error_signals": list(ERROR_SIGNALS),
            "targets": [target_key(t) for t in TARGETS], "reference_rtol": REF_RTOL,
            "scipy_cap_s": QUICK_SCIPY_CAP_S if quick else SCIPY_CAP_S,
            "scipy_run_cap_s": QUICK_SCIPY_RUN_CAP_S if quick else SCIPY_RUN_CAP_S, "min_span": MIN_SPAN,
            "error": "per signal max_k |x_k - x_ref,k| / max_k |x_ref,k| over the samples both runs hold; "
                     "the run's error is the max over the signals",
            "seconds": "ours: median of stats['run_s'] (kernel compiled/loaded before); scipy: median wall time "
                       "of the solve_ivp call (same compiled RHS, wrapped as f(t, y)); sampling the signals "
                       "is excluded for both",
            "rhs_evals": "ours: stats['rhs_evaluations'], including the rhs at each trial point while an "
                         "event is located (the events read the rates); scipy: calls of f(t, y), including "
                         "finite-difference Jacobians, its event calls not counted",
            "speedup": "fastest scipy method's cost at the error over ours, both interpolated log-log along "
                       "their Pareto fronts; null where a method does not reach the error",
            "scipy_events": "theta_min (terminal), as the project's stop, and with the exact friction law the "
                            "switch events of the active terms (one solve_ivp call per segment); the project's "
                            "lift-off check is not replicated (no benchmark scene lifts off: see each "
                            "reference's stop_reason)",
        },
        "scenes": {},
    }
    for name, scene in chosen.items():
        say(f"{name}: t_end {scene.t_end:g} s")
        result["scenes"][name] = bench_scene(scene, tolerances=grid, repeats=repeats, quick=quick, progress=progress)

    mem_scene = chosen.get("smooth") or next(iter(chosen.values()))  # scipy's explicit methods finish there
    say("memory check")
    result["memory"] = memory_check(mem_scene)
    lin_scene = chosen.get("smooth") or next(iter(chosen.values()))
    t_ends = (0.125, 0.25, 0.5) if quick else (4.0, 8.0, 16.0)
    say("linearity check")
    result["linearity"] = linearity_check(lin_scene, t_ends=t_ends, repeats=repeats)
    say("kernel profile")
    prof_scene = chosen.get("pseudosteady") or next(iter(chosen.values()))
    result["profile"] = kernel_profile(prof_scene, rounds=3 if quick else 7)
    dop = [r for r in result["scenes"][prof_scene.name]["methods"].get("DOP853", {}).get("rows", [])
           if r["tolerance"] == result["profile"]["rtol"]]
    if dop:  # same algorithm and tolerances: scipy takes (nearly) our steps, see the RHS counts
        prof = result["profile"]
        prof["scipy_dop853_rhs_evals"] = dop[0]["rhs_evals"]
        prof["scipy_dop853_us_per_step"] = 1e6 * dop[0]["seconds_min"] / max(1, prof["steps"])
        prof["scipy_dop853_ns_per_rhs_eval_total"] = 1e9 * dop[0]["seconds_min"] / max(1, dop[0]["rhs_evals"])
    say("compile times")
    result["compile_s"] = compile_times(first_call_s, cold=not quick)
    result["total_s"] = time.perf_counter() - started
    result["machine"]["load_average_end"] = _load_average()

    write_json(out_dir / "work_precision.json", result)
    plot(result, out_dir / "work_precision.png")
    for line in summary_lines(result) + side_lines(result):
        say(line)
    say(f"wrote {out_dir / 'work_precision.json'} and {out_dir / 'work_precision.png'} "
        f"in {result['total_s']:.0f} s")
    return result
