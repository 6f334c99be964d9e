"""Running a sweep: each scene simulated and measured in memory, on local cores or a Dask cluster."""
from __future__ import annotations

import concurrent.futures
import dataclasses
import json
import math
import os
import time
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ...io import write_json
from ...scene import SceneError, scene_from_dict
from .plan import plan_sweep
from .plots import plot_sweep
from .table import Table


def _lookup(record, section, parts):
    node = record.get(section)
    i = 0
    while i < len(parts):
        if not isinstance(node, Mapping):
            return None
        # keys may themselves contain dots (slip_onset_s's "0.3"): try the longest match first
        for j in range(len(parts), i, -1):
            key = ".".join(parts[i:j])
            if key in node:
                node = node[key]
                i = j
                break
        else:
            return None
    if isinstance(node, (Mapping, list)):
        return json.dumps(node)
    if isinstance(node, float) and not math.isfinite(node):
        return None
    if isinstance(node, np.generic):
        return node.item()
    return node


def run_scene(task):
    """Simulate and measure one scene of a sweep; the row of outputs (runs in a worker)."""
    index, name, scene_data, fs, outputs, analyses = task
    from ...analysis.measure import measure
    from ...simulation import simulate

    row = {"index": index, "error": None, "skipped": None}
    record = {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = scene_from_dict({**scene_data, "analysis": list(analyses)}, name=name)  # what auto reads
            traj = simulate(scene, fs=fs)
            record["run"] = {"stop_reason": traj.stop_reason, "t_stop": traj.t_stop, "fs": traj.fs,
                             "steps": traj.stats["steps"], "rhs_evaluations": traj.stats["rhs_evaluations"],
                             "run_s": traj.stats["run_s"], **traj.checks}
            if analyses:
                try:
                    ran = dataclasses.replace(scene, model=traj.model["used"])
                    record.update(measure(traj.signals, ran, traj.fs, analyses=analyses, solver=traj.stats,
                                          contact=traj.contact).summary)
                except Exception as exc:  # noqa: BLE001 -- one scene's failure must not end the sweep
                    row["error"] = f"analysis: {type(exc).__name__}: {exc}"
                skipped = record.get("skipped") or {}
                row["skipped"] = "; ".join(f"{k}: {v}" for k, v in skipped.items()) or None
    except Exception as exc:  # noqa: BLE001
        row["error"] = f"simulation: {type(exc).__name__}: {exc}"
    for out_name, section, parts, _ in outputs:
        row[out_name] = _lookup(record, section, parts)
    return row


def _tasks(plan):
    return [(i, name, data, plan.fs, plan.outputs, plan.analyses) for i, (name, data) in enumerate(plan.scenes)]


def _run_local(tasks, workers, say):
    results = [None] * len(tasks)
    if workers <= 1 or len(tasks) <= 1:
        for k, task in enumerate(tasks):
            results[task[0]] = run_scene(task)
            say(f"sweep: {k + 1}/{len(tasks)} scenes done")
        return results
    with concurrent.futures.ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool:
        futures = {pool.submit(run_scene, task): task[0] for task in tasks}
        for k, future in enumerate(concurrent.futures.as_completed(futures)):
            results[futures[future]] = future.result()
            say(f"sweep: {k + 1}/{len(tasks)} scenes done")
    return results


#: How long a Dask scheduler has to answer, s.
SCHEDULER_TIMEOUT_S = 3.0


def _run_dask(tasks, scheduler, say):
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise SceneError("--scheduler", "running on a Dask cluster needs dask.distributed, which is not installed",
                         'install it (pip install "dask[distributed]") or leave --scheduler out') from None
    own = isinstance(scheduler, (str, os.PathLike))
    if own:
        try:
            client = Client(str(scheduler), timeout=SCHEDULER_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SceneError("--scheduler", f"no Dask scheduler answers at {scheduler} within "
                             f"{SCHEDULER_TIMEOUT_S:g} s ({exc.__class__.__name__})",
                             "start one (dask scheduler) and give its address, or leave --scheduler out "
                             "to run on the local cores") from None
    else:
        client = scheduler
    try:
        futures = client.map(run_scene, tasks, pure=False)
        where = {f.key: task[0] for f, task in zip(futures, tasks)}
        results = [None] * len(tasks)
        for k, future in enumerate(as_completed(futures)):
            results[where[future.key]] = future.result()
            say(f"sweep: {k + 1}/{len(tasks)} scenes done (dask)")
        return results
    finally:
        if own:
            client.close()


def _table(plan, results, meta):
    columns = {"index": [r["index"] for r in results], "scene": [n for n, _ in plan.scenes]}
    for key in plan.axes:
        vals = [v[key] for v in plan.values]
        if all(isinstance(v, list) for v in vals) and len({len(v) for v in vals}) == 1:
            for j in range(len(vals[0])):
                columns[f"{key}[{j}]"] = [v[j] for v in vals]
        elif all(not isinstance(v, (list, dict)) for v in vals):
            columns[key] = vals
        else:
            columns[key] = [json.dumps(v) for v in vals]
    for name, *_ in plan.outputs:
        columns[name] = [r[name] for r in results]
    columns["error"] = [r["error"] for r in results]
    columns["skipped"] = [r["skipped"] for r in results]
    return Table(columns, meta)


def run_sweep(spec, *, out=None, scheduler=None, workers=None, progress=None):
    """Run a parameter sweep; return its :class:`Table` (and write it when ``out`` is given).

    Parameters
    ----------
    spec : str, Path or mapping
        The sweep SPEC (see the module docstring).
    out : str or Path, optional
        Output folder for ``sweep.csv``, ``sweep.parquet`` (if pyarrow is installed),
        ``sweep.json`` and ``sweep.png``; default the spec's ``out:`` key, else nothing is written.
    scheduler : str or dask.distributed.Client, optional
        A Dask scheduler address (``"tcp://host:8786"``) or client: run on that cluster.
        Default: local processes.
    workers : int, optional
        Local worker processes (default: the number of cores; 1 runs in this process).
    progress : callable, optional
        Called with one line of text as scenes finish.

    Returns
    -------
    Table
        One row per scene: ``index``, ``scene``, the swept values (list values as one column
        per entry, ``key[j]``), the outputs and ``error`` (None when the scene ran).

    Raises
    ------
    pipeline.scene.SceneError
        A bad SPEC, naming the field.
    """
    say = progress or (lambda msg: None)
    plan = plan_sweep(spec)
    tasks = _tasks(plan)
    started = time.perf_counter()
    if scheduler is not None:
        address = scheduler if isinstance(scheduler, (str, os.PathLike)) else getattr(scheduler, "scheduler_info",
                                                                                      dict)().get("address")
        say(f"sweep {plan.name}: {len(tasks)} scenes on the Dask cluster {address}")
        results = _run_dask(tasks, scheduler, say)
        executor = {"kind": "dask", "scheduler": str(address)}
    else:
        n_workers = max(1, int(workers or os.cpu_count() or 1))
        say(f"sweep {plan.name}: {len(tasks)} scenes on {n_workers} local worker(s)")
        results = _run_local(tasks, n_workers, say)
        executor = {"kind": "local", "workers": n_workers}
    wall = time.perf_counter() - started
    meta = {"name": plan.name, "kind": plan.kind, "scenes": len(tasks), "axes": plan.axes,
            "outputs": [o[0] for o in plan.outputs], "analyses": list(plan.analyses), "fs": plan.fs,
            "executor": executor, "wall_s": wall, "errors": sum(r["error"] is not None for r in results),
            "spec": plan.spec}
    table = _table(plan, results, meta)
    out = out if out is not None else plan.out
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        table.write_csv(out / "sweep.csv")
        meta["parquet"] = table.write_parquet(out / "sweep.parquet")
        meta["plot"] = plot_sweep(table, plan, out / "sweep.png")
        meta["files"] = sorted(p.name for p in out.glob("sweep.*"))
        meta["files"] = sorted(set(meta["files"]) | {"sweep.json"})
        write_json(out / "sweep.json", meta)
    say(f"sweep {plan.name}: {len(tasks)} scenes in {wall:.1f} s, {meta['errors']} with errors")
    return table
