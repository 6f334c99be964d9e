"""Work-precision benchmark: the project's compiled loop against scipy's ``solve_ivp`` and
compiled peers.

For each benchmark scene, every method is run over a sweep of relative tolerances; each
run is scored by its **error** against a reference solution and its **cost** (median wall
time of several runs, and right-hand-side evaluations). The curves error-vs-time and
error-vs-evaluations are the SciML-style work-precision diagram.

* **Scenes** (:data:`BENCH_SCENES`): the paper's pseudosteady scene (16 s requested; it
  stops at theta = 1 deg), the paper's nonsteady scene (axis spin omega = -1.5,
  d = [15, 1.5, 0], 16 s), a smooth-friction scene (pseudosteady start, friction width
  0.1 rad/s, 8 s) and the paper's pseudosteady scene under the exact friction law (scipy
  then runs the same chain of friction segments: both go through
  :func:`pipeline.integrate.driver.run`, with another stepper).
* **Reference**: the project's integrator at rtol :data:`REF_RTOL` (1e-13), checked against
  its own run at rtol 3e-14 (self-convergence) and, where the reference run took no implicit
  step, against scipy's DOP853 at 1e-13 (same tableau, independent code), where it took some,
  against scipy's Radau (an independent, implicit method) at 1e-10 (:func:`check_methods`);
  the largest difference over the finished checks is the reference's error estimate. A
  method's tolerances tighter than one whose error is below that estimate are not run: the
  reference cannot score them; nor are a peer's after :data:`FAILED_IN_A_ROW` failed runs.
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
* **Compiled peers** (where numbalsoda is installed: the ``bench`` extra): numbalsoda's LSODA
  (the Fortran code scipy's LSODA wraps) and DOP853 (C++), calling the same compiled
  right-hand side as a numba ``cfunc``, no Python per step
  (:class:`pipeline.integrate.steppers.NumbalsodaStepper`); the states are scaled by
  atol / rtol so that their scalar atol is the same per-component error test. numbalsoda locates
  no events: it integrates 4096 samples per call and stops at the first sample past theta_min,
  and it cannot run the exact friction law (the scene's record says so). ``speedup_vs_compiled``
  is the speed-up over the fastest of them.
* **Timing order**: each point is run once (and scored), then timed again round-robin over
  the method's tolerances (:func:`time_rounds`), so its runs are spread over the sweep; and
  ours (``solver.method`` as the scene asks) runs one more round after each peer's sweep, so
  its median spans the minutes in which the peers were timed (the machine's speed drifts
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
  check vs loop, :func:`kernel_profile`) and ``main_job`` and ``compile_s`` (:func:`main_job_times`).

:func:`run_bench` (``run.py``) writes ``work_precision.json`` and ``work_precision.png``; it prints
nothing itself, messages go to the ``progress`` callback.

The package, one job per file: ``plan`` (scenes, methods, tolerance grids, caps), ``runs``
(the scored runs and the reference), ``scoring`` (errors, Pareto fronts, speed-ups),
``timing`` (repeats round-robin, medians), ``work_precision`` (one scene's sweep),
``checks`` (memory, linearity, profile, the main job), ``plots`` and ``run`` (the entry
point).
"""
from .checks import kernel_profile, linearity_check, machine_info, main_job_times, memory_check
from .plan import (BENCH_SCENES, COMPILED_METHODS, FAILED_IN_A_ROW, FULL_TOLERANCES, METHODS, PEER_METHODS, OURS, OURS_EXPLICIT,
                   PROJECT_METHODS, QUICK_METHODS, QUICK_SCENES, QUICK_T_END, QUICK_TOLERANCES,
                   REF_RTOL, SCIPY_METHODS, bench_scenes, with_rtol)
from .plots import plot
from .run import run_bench, side_lines, summary_lines
from .runs import check_methods, first_run_ours, first_run_peer, peer_stepper, peer_unavailable, reference, run_peer
from .scoring import (ERROR_SIGNALS, MIN_SPAN, TARGETS, cost_at_error, pareto_front, score, signal_errors, speedups,
                      target_key)
from .timing import Point, run_repeats, set_medians, time_rounds
from .work_precision import bench_scene

__all__ = [
    "BENCH_SCENES", "COMPILED_METHODS", "ERROR_SIGNALS", "FAILED_IN_A_ROW", "FULL_TOLERANCES", "METHODS", "MIN_SPAN", "OURS",
    "OURS_EXPLICIT", "PEER_METHODS", "PROJECT_METHODS", "QUICK_METHODS", "QUICK_SCENES", "QUICK_TOLERANCES",
    "QUICK_T_END", "REF_RTOL", "SCIPY_METHODS", "TARGETS", "Point", "bench_scene", "bench_scenes",
    "check_methods", "cost_at_error", "first_run_ours", "first_run_peer", "kernel_profile", "linearity_check",
    "machine_info", "main_job_times", "memory_check",
    "pareto_front", "peer_stepper", "peer_unavailable", "plot", "reference", "run_bench", "run_peer",
    "run_repeats", "score", "set_medians", "side_lines", "signal_errors", "speedups", "summary_lines",
    "target_key", "time_rounds", "with_rtol",
]
