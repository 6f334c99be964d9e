"""Stress tests of the simulator: convergence, long runs, end of motion, stiffness, fuzzing.

:func:`run_stress` (``run.py``) runs seven sections and writes ``summary.json``, one PNG per
section and ``index.html`` (the numbers and the figures, :mod:`pipeline.report.stress_page`)
into ``out_dir``. It prints nothing; each step is reported to the optional ``progress``
callback as one line of text.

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
  (flexible, quasistatic, rigid), 4 s at fs 500, with the paper's friction width (1e-7) and a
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

* **hostile** -- about thirty commands a hostile user would try (values beyond what can run,
  YAML bombs, outputs onto folders and devices, names that are paths, bad counts, an unreachable
  scheduler, a one-sample run through every stage, a completion mark pointing outside its run),
  each in a fresh process and a scratch folder, bounded in time: each case's outcome
  (``refused``: exit 2 with one error line; ``ran``; ``traceback``; ``hang``; ``other``)
  against the one a user should see (:mod:`.hostile`).

``quick=True`` runs a tiny version of every section (for tests, a few seconds).

One module per section (``friction_law``, ``tolerance``, ``long_run``, ``end_of_motion``,
``stiffness``, ``fuzz``, ``hostile``), beside ``scenes`` (the paper's variants, shared measures), ``plots``
and ``run`` (the entry point).
"""
from .end_of_motion import end_of_motion_section
from .friction_law import converged_widths, friction_law_section
from .fuzz import ENERGY_CLOSURE_TOL, fuzz_scene, fuzz_section, run_fuzz_scene, summarize_fuzz
from .hostile import hostile_section
from .long_run import long_run_section
from .run import run_stress
from .scenes import rel_distance, variant_scene
from .stiffness import handover, stiffness_section
from .tolerance import tolerance_section

__all__ = [
    "ENERGY_CLOSURE_TOL", "converged_widths", "end_of_motion_section",
    "friction_law_section", "fuzz_scene", "fuzz_section", "handover", "hostile_section", "long_run_section", "variant_scene",
    "rel_distance", "run_fuzz_scene", "run_stress", "stiffness_section", "summarize_fuzz", "tolerance_section",
]
