"""Parameter sweeps: many variants of one scene, simulated and measured in parallel, one table out.

A sweep SPEC is a YAML file or a mapping::

    base: pseudosteady            # a scene name in `params` (or a scene file), or a scene mapping
    params: params.yaml           # where named scenes live (default params.yaml; a relative path is
                                  # looked up in the working folder, then beside the spec file)
    set: {t_end: 9}               # optional: overrides applied to every scene
    fs: 500                       # optional: output sample rate, Hz (default: the scene's / the disk's)
    grid:                         # the Cartesian product of the listed values (first axis slowest) ...
      disk.E: [96.5e9, 193e9]
      initial.theta_deg: [15, 20]
      dissipation.d: [[30, 3, 0], [15, 1.5, 0]]
    # ... or random draws instead of a grid:
    # random: {n: 50, seed: 0, ranges: {disk.E: [1e9, 1e11, log], initial.theta_deg: [10, 30],
    #                                   model: {choice: [flexible, rigid]}}}
    outputs: [slip_onset_0.3, forced_ratio_median, natural_hz, stop_reason, t_stop]
    plot: natural_hz              # optional: the output plotted over the first axis

Keys are dotted scene paths (``disk.E``, ``solver.rtol``, ``dissipation.d[0]``). A range is
``[lo, hi]`` (uniform), ``[lo, hi, log]`` (log-uniform), ``[lo, hi, int]`` (whole numbers) or
``{choice: [...]}``. Outputs are the names of :data:`OUTPUTS`, ``slip_onset_<mu>`` for any
mu > 0, or a dotted path into the analysis summary (``forced.ratio_phidot_median``,
``run.steps``); each scene is simulated and measured in memory
(:func:`pipeline.analysis.measure.measure`), nothing is written per scene.

Every variant is validated before anything runs; a bad SPEC raises
:class:`pipeline.scene.SceneError` naming the field (``grid.disk.E[1]: must be > 0 ...``).
A scene that fails while running does not stop the sweep: its row holds the message in the
``error`` column.

:func:`run_sweep` runs the scenes on local cores (``concurrent.futures.ProcessPoolExecutor``)
or, given a scheduler address, on a Dask cluster (``dask.distributed.Client``), and returns a
:class:`Table`; with ``out`` it writes ``sweep.csv`` (and ``sweep.parquet`` when pyarrow is
installed), ``sweep.json`` (the spec and the run's metadata) and ``sweep.png``.

One job per module: ``spec`` (the SPEC model, outputs, ranges), ``plan`` (the validated
variants), ``run`` (the runs, local or on Dask), ``table`` and ``plots``.
"""
from .plan import SweepPlan, plan_sweep
from .run import run_scene, run_sweep
from .spec import DEFAULT_OUTPUTS, OUTPUTS, RandomDraws, SweepSpec
from .table import Table

__all__ = ["DEFAULT_OUTPUTS", "OUTPUTS", "RandomDraws", "SweepPlan", "SweepSpec", "Table", "plan_sweep", "run_scene",
           "run_sweep"]
