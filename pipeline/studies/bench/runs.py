"""The runs that are scored: the project's integrator, its peers (scipy's ``solve_ivp`` and
numbalsoda's compiled integrators) through the same driver, the reference.
"""
import dataclasses
import importlib
import math

from ...integrate import driver
from ...integrate.steppers import NumbalsodaStepper, ScipyStepper
from ...simulation import disk_problem, simulate, trajectory
from .plan import (CHECK_RUN_CAP_S, COMPILED_METHODS, DOP853_CHECK_RTOL, RADAU_CHECK_RTOL, REF_RTOL, SELF_CHECK_RTOL,
                   with_rtol)
from .scoring import MIN_SPAN, signal_errors
from .timing import Point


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


def peer_stepper(method, *, wall_cap=math.inf):
    """The stepper of a peer method: :class:`pipeline.integrate.steppers.NumbalsodaStepper` for
    :data:`COMPILED_METHODS`, :class:`pipeline.integrate.steppers.ScipyStepper` for the scipy ones."""
    if method in COMPILED_METHODS:
        return NumbalsodaStepper(method.split("_", 1)[1].lower(), wall_cap=wall_cap)
    return ScipyStepper(method, wall_cap=wall_cap)


def peer_unavailable(scene, method):
    """Why ``method`` cannot run ``scene`` (a sentence), or None when it can."""
    if method not in COMPILED_METHODS:
        return None
    try:
        importlib.import_module("numbalsoda")
    except Exception as exc:  # noqa: BLE001 -- not installed, or its build does not load
        return f"numbalsoda does not load ({type(exc).__name__}: pip install -e '.[bench]'; it builds with gfortran)"
    if scene.friction.sign == "exact" and any(d > 0.0 for d in scene.dissipation.d):
        return "numbalsoda locates no events, so it cannot run the exact friction law's segments"
    return None


def run_peer(scene, method, rtol, *, wall_cap=math.inf):
    """A peer ``method`` (:data:`pipeline.studies.bench.plan.PEER_METHODS`) on ``scene`` at ``rtol``,
    through the project's driver (the same segments, events and stops as :func:`simulate`): a
    :class:`pipeline.simulation.Trajectory`.

    A run still going after ``wall_cap`` seconds stops as ``failed: over the wall cap``, the
    samples it finished kept. ``stats`` holds the stepper's counters and ``run_s``.
    """
    problem = disk_problem(with_rtol(scene, rtol))
    return trajectory(problem, driver.run(problem, peer_stepper(method, wall_cap=wall_cap)))


def first_run_peer(scene, method, rtol, *, wall_cap=math.inf):
    """:func:`run_peer`, run once: a :class:`Point` (row as :func:`first_run_ours`, with
    ``rhs_evals`` counting every call of the right-hand side, finite-difference Jacobians
    included; for scipy also ``nfev``, ``njev``, ``nlu``, and ``warnings`` when there were any)."""
    traj = run_peer(scene, method, rtol, wall_cap=wall_cap)
    st = traj.stats
    row = {"tolerance": float(rtol), "seconds_all": [st["run_s"]], "rhs_evals": st["rhs_calls"],
           **{key: st[key] for key in ("nfev", "njev", "nlu") if key in st},
           "t_stop_s": traj.t_stop, "stop_reason": traj.stop_reason}
    if scene.friction.sign == "exact":
        row["segments"] = 1 + sum(st["friction_segments"].values())
    if st.get("warnings"):
        row["warnings"] = st["warnings"]
    return Point(row, traj.signals, lambda: run_peer(scene, method, rtol, wall_cap=wall_cap).stats["run_s"],
                 project=False)


def check_methods(implicit_steps, *, quick=False):
    """The independent runs a reference is checked against: ``[(method, rtol)]``.

    ``implicit_steps`` are the reference run's: where it needed none, the motion is not stiff
    and scipy's DOP853 (our tableau, another code) checks it; where it did, an explicit method
    is held by stability on the stiff stretches (minutes through Python at any tolerance), and
    scipy's Radau (another method, implicit) checks it, except with ``quick``.
    """
    if implicit_steps == 0:
        return [("DOP853", DOP853_CHECK_RTOL)]
    return [] if quick else [("Radau", RADAU_CHECK_RTOL)]


def reference(scene, *, quick=False, progress=None):
    """The scene's reference signals and a record of how far they can be trusted.

    ``error_estimate`` is the largest difference from the reference over the finished checks
    (:func:`check_methods`, and ours at a tighter tolerance): the spread of the methods, each
    check's own error included.
    """
    say = progress or (lambda msg: None)
    traj = simulate(with_rtol(scene, REF_RTOL))
    ref = traj.signals
    info = {
        "method": "ours", "rtol": REF_RTOL, "seconds": traj.stats["run_s"], "steps": traj.stats["steps"],
        "rhs_evals": traj.stats["rhs_evaluations"], "t_stop_s": traj.t_stop, "stop_reason": traj.stop_reason,
        "n_samples": len(ref["t"]), "implicit_steps": traj.stats["implicit_steps"],
    }
    checks = {}
    tight = simulate(with_rtol(scene, SELF_CHECK_RTOL)).signals
    errors, n = signal_errors(tight, ref)
    checks["self_convergence"] = {"method": "ours", "rtol": SELF_CHECK_RTOL, "errors": errors,
                                  "error": max(errors.values()), "n_compared": n, "finished": True}
    for method, rtol in check_methods(traj.stats["implicit_steps"], quick=quick):
        check = run_peer(scene, method, rtol, wall_cap=CHECK_RUN_CAP_S[method])
        seconds = check.stats["run_s"]
        errors, n = signal_errors(check.signals, ref)
        finished = n >= MIN_SPAN * len(ref["t"])  # a run stopped by its cap compares nothing it did not reach
        name = f"scipy {method}"
        checks[method] = {"method": name, "rtol": rtol, "errors": errors if finished else None,
                          "error": max(errors.values()) if finished else None, "finished": finished,
                          "n_compared": n, "seconds": seconds, "rhs_evals": check.stats["rhs_calls"],
                          "stop_reason": check.stop_reason, "t_stop_s": check.t_stop}
        say(f"{scene.name}: reference vs {name} (rtol {rtol:g}): "
            + (f"{max(errors.values()):.2g}" if finished else f"not finished ({check.stop_reason})")
            + f" ({seconds:.1f} s)")
    info["checks"] = checks
    done = {key: c for key, c in checks.items() if c["finished"]}
    worst = max(done, key=lambda key: done[key]["error"])
    info["error_estimate"] = done[worst]["error"]
    info["error_estimate_signals"] = done[worst]["errors"]
    info["error_estimate_method"] = (
        "largest relative difference from the reference over " + ", ".join(
            f"{c['method']} at rtol {c['rtol']:g}" for c in done.values())
        + f" (the largest: {done[worst]['method']}; an upper bound, each check's own error included)"
        + "".join(f"; {c['method']} at rtol {c['rtol']:g} did not finish ({c['stop_reason']})"
                  for c in checks.values() if not c["finished"]))
    return ref, info
