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
"""
from __future__ import annotations

import concurrent.futures
import copy
import csv
import difflib
import itertools
import json
import math
import numbers
import os
import re
import time
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import AfterValidator, BeforeValidator, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

from .io import atomic_path, write_json
from .scene import Scene, SceneError, load_scene, scene_from_dict
from .schema.errors import invalid, show
from .schema.paths import get_path, set_path
from .schema.types import Block, Positive, Whole, block, field, real_number, validate, vector
from .schema.walk import fields_of
from .schema.yamlio import read_yaml

__all__ = ["DEFAULT_OUTPUTS", "OUTPUTS", "SweepPlan", "Table", "plan_sweep", "run_sweep"]

DEFAULT_OUTPUTS = ("slip_onset_0.3", "forced_ratio_median", "natural_hz", "stop_reason", "t_stop")

#: Named outputs: (section, key path) in the per-scene record; section "run" is the simulation.
OUTPUTS = {
    "stop_reason": ("run", "stop_reason"),
    "t_stop": ("run", "t_stop"),
    "steps": ("run", "steps"),
    "rhs_evaluations": ("run", "rhs_evaluations"),
    "run_s": ("run", "run_s"),
    "fs": ("run", "fs"),
    "energy_budget_error": ("run", "energy_budget_error"),
    "holonomic_residual": ("run", "holonomic_residual"),
    "rolling_residual": ("run", "rolling_residual"),
    "forced_ratio_median": ("forced", "ratio_psidot_median"),
    "forced_ratio_p5": ("forced", "ratio_psidot_p5"),
    "forced_ratio_p95": ("forced", "ratio_psidot_p95"),
    "forced_correlation": ("forced", "correlation_psidot"),
    "forced_wobble_ratio": ("forced", "ratio_wobble_pred_median"),
    "forced_amplitude_m": ("forced", "amplitude_m"),
    "natural_hz": ("natural", "hz"),
    "natural_hz_err": ("natural", "hz_err"),
    "natural_predicted_hz": ("natural", "predicted_hz"),
    "natural_slip_hz": ("natural", "slip_hz"),
    "natural_stick_hz": ("natural", "stick_hz"),
    "natural_stick_fraction": ("natural", "stick_fraction"),
    "natural_rim_held_hz": ("natural", "rim_held_hz"),
    "natural_rolling_hz": ("natural", "rolling_hz"),
    "natural_free_hz": ("natural", "free_hz"),
    "natural_amplitude_m": ("natural", "amplitude_m"),
    "liftoff_s": ("contact", "liftoff_s"),
    "min_normal_N": ("contact", "min_normal_N"),
    "max_friction_ratio": ("contact", "max_friction_ratio"),
    "rise_n": ("rise_fit", "n"),
    "rise_n_err": ("rise_fit", "n_err"),
    "rise_t0": ("rise_fit", "t0"),
    "rise_t0_err": ("rise_fit", "t0_err"),
    "rise_psidot_n": ("rise_fit_psidot", "n"),
    "rise_psidot_t0": ("rise_fit_psidot", "t0"),
}
#: Sections of a dotted output path, and the analysis each needs (None: the simulation only).
SECTIONS = {"run": None, "forced": "forced", "natural": "natural", "contact": "contact",
            "rise_fit": "rise_fit", "rise_fit_psidot": "rise_fit"}
_SLIP = re.compile(r"^slip_onset_(.+)$")


# ----------------------------------------------------------------------------- table


class Table:
    """Columns of equal length (a dict of name -> list), with row access; no pandas needed.

    ``table["natural_hz"]`` is a numpy array (float when the column is numeric, None -> NaN;
    object otherwise); ``table.rows`` a list of dicts; ``len(table)`` the number of rows;
    ``table.meta`` the sweep's metadata.
    """

    def __init__(self, columns, meta=None):
        self.columns = {name: list(values) for name, values in columns.items()}
        lengths = {len(v) for v in self.columns.values()}
        if len(lengths) > 1:
            raise ValueError(f"columns of unequal length: {sorted(lengths)}")
        self.meta = dict(meta or {})

    @property
    def names(self):
        return list(self.columns)

    def __len__(self):
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def __contains__(self, name):
        return name in self.columns

    def __getitem__(self, name):
        values = self.columns[name]
        if _is_numeric(values):
            return np.array([np.nan if v is None else float(v) for v in values], dtype=float)
        return np.array(values, dtype=object)

    @property
    def rows(self):
        return [dict(zip(self.columns, row)) for row in zip(*self.columns.values())]

    def numeric(self, name):
        """True when every value of the column is a number or None."""
        return _is_numeric(self.columns[name])

    def write_csv(self, path):
        """CSV with a header row; None and NaN as empty cells, floats in full precision; atomic."""
        with atomic_path(path) as tmp:
            with open(tmp, "w", newline="") as fh:
                writer = csv.writer(fh)
                writer.writerow(self.names)
                for row in zip(*self.columns.values()):
                    writer.writerow([_cell(v) for v in row])

    def write_parquet(self, path):
        """Parquet via pyarrow; returns False (and writes nothing) when pyarrow is not installed."""
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            return False
        data = {}
        for name, values in self.columns.items():
            if _is_numeric(values) and any(isinstance(v, float) for v in values):
                data[name] = [None if v is None else float(v) for v in values]
            else:
                data[name] = values
        with atomic_path(path) as tmp:
            pq.write_table(pa.table(data), tmp)
        return True


def _is_numeric(values):
    return all(v is None or (isinstance(v, numbers.Real) and not isinstance(v, bool)) for v in values)


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else repr(v)
    return v


# ----------------------------------------------------------------------------- spec


def _output_spec(name):
    """(section, path parts, analysis needed, extra mu) of output ``name``; a pydantic error if unknown."""
    if name in OUTPUTS:
        section, key = OUTPUTS[name]
        return section, [key], SECTIONS[section], None
    m = _SLIP.match(name)
    if m:
        try:
            mu = float(m.group(1))
        except ValueError:
            mu = float("nan")
        if not (math.isfinite(mu) and mu > 0):
            raise invalid(f"{name!r}: the friction coefficient must be a number > 0", fix="e.g. slip_onset_0.3")
        return "contact", ["slip_onset_s", f"{mu:g}"], "contact", mu
    head, _, rest = name.partition(".")
    if head in SECTIONS and rest:
        return head, rest.split("."), SECTIONS[head], None
    guess = difflib.get_close_matches(name, list(OUTPUTS) + [s + "." for s in SECTIONS], n=1, cutoff=0.6)
    fix = f"did you mean '{guess[0]}'?" if guess else (
        f"choose from {', '.join(OUTPUTS)}, slip_onset_<mu>, or a dotted path into the analysis "
        f"({', '.join(s + '.' for s in SECTIONS)}...)")
    raise invalid(f"unknown output {name!r}", fix=fix)


def _known_output(name):
    _output_spec(name)
    return name


def _range(spec):
    """``[lo, hi, scale]`` (floats, scale linear, log or int) or ``{"choice": [...]}`` from a range."""
    fix = "give [lo, hi], [lo, hi, log], [lo, hi, int] or {choice: [...]}"
    if isinstance(spec, Mapping):
        if set(spec) != {"choice"} or not isinstance(spec["choice"], list) or not spec["choice"]:
            raise invalid("expected {choice: [non-empty list]}", fix=fix)
        return {"choice": list(spec["choice"])}
    if not isinstance(spec, list) or len(spec) not in (2, 3):
        raise invalid(f"expected a range, got {show(spec)}", fix=fix)
    bounds = []
    for j, v in enumerate(spec[:2]):
        try:
            bounds.append(real_number(v))
        except PydanticCustomError as err:
            raise invalid(err.context["problem"], fix=fix, path=f"[{j}]") from None
    lo, hi = bounds
    scale = spec[2] if len(spec) == 3 else "linear"
    if scale not in ("linear", "log", "int"):
        raise invalid(f"unknown scale {show(scale)}", fix="use linear, log or int", path="[2]")
    if not lo <= hi:
        raise invalid(f"lo must be <= hi, got [{lo!r}, {hi!r}]", fix="swap the bounds")
    if scale == "log" and not lo > 0:
        raise invalid(f"a log range needs lo > 0, got {lo!r}", fix="give positive bounds or drop 'log'")
    if scale == "int" and not (lo.is_integer() and hi.is_integer()):
        raise invalid("an int range needs whole-number bounds", fix="e.g. [1, 10, int]")
    return [lo, hi, scale]


def _scene_ref(base):
    if isinstance(base, Mapping):
        return dict(base)
    if not isinstance(base, str):
        raise invalid(f"expected a scene name or a scene mapping, got {show(base)}")
    return base


OutputName = Annotated[str, AfterValidator(_known_output)]
Range = Annotated[Any, BeforeValidator(_range)]


@block
class RandomDraws(Block):
    """``random:``: ``n`` scenes, every key drawn (seeded by ``seed``) from its range."""

    n: Whole = field("give the number of scenes, a whole number >= 1, e.g. n: 50", ge=1)
    seed: Whole = field("give the seed, a whole number >= 0, e.g. seed: 0", 0, ge=0)
    ranges: dict[str, Range] = field("give a mapping of key: range, e.g. ranges: {disk.E: [1e9, 1e11, log]}",
                                     min_length=1)


@block
class SweepSpec(Block):
    """A sweep SPEC (see the module docstring), validated; ``grid`` or ``random``, not both."""

    name: str | None = field("give the sweep's name, e.g. name: stiffness (default: the spec file's name)", None)
    base: Annotated[str | dict[str, Any], BeforeValidator(_scene_ref)] = field(
        "give a scene name of the params file, a scene file, or a scene mapping, e.g. base: pseudosteady")
    params: Path = field("give the params file holding the named scenes, e.g. params: params.yaml",
                         Path("params.yaml"))
    set: dict[str, Any] = field("give a mapping of key: value, e.g. set: {t_end: 9}", {})
    fs: Positive | None = field("give the output sample rate in Hz, e.g. fs: 500, or leave it out", None)
    grid: dict[str, Annotated[list[Any], Field(min_length=1)]] | None = field(
        "give a non-empty mapping of key: [values], e.g. grid: {disk.E: [96.5e9, 193e9]}", None, min_length=1)
    random: RandomDraws | None = field(
        "give a mapping with n, seed, ranges, e.g. random: {n: 50, seed: 0, ranges: {disk.E: [1e9, 1e11, log]}}",
        None)
    outputs: vector(None, OutputName) = field(f"give a list of output names, e.g. [{', '.join(DEFAULT_OUTPUTS)}]",
                                              DEFAULT_OUTPUTS)
    plot: str | None = field("give one of the outputs, or leave it out", None)
    out: Path | None = field("give the output folder, or leave it out", None)

    @field_validator("outputs")
    @classmethod
    def _once(cls, outputs):
        if len(set(outputs)) != len(outputs):
            raise invalid("lists an output twice", fix="list each output once")
        return outputs

    @model_validator(mode="after")
    def _one_kind_and_a_plot_of_an_output(self):
        if (self.grid is None) == (self.random is None):
            raise invalid("give exactly one of grid and random", path="grid",
                          fix="e.g. grid: {disk.E: [96.5e9, 193e9]} or random: {n: 50, seed: 0, ranges: {...}}")
        if self.plot is not None and self.plot not in self.outputs:
            raise invalid(f"{show(self.plot)} is not one of the outputs", path="plot",
                          fix=f"choose one of {', '.join(self.outputs)}")
        return self


def _load_spec(spec):
    """(mapping, source path or None) from a SPEC file or mapping."""
    if isinstance(spec, Mapping):
        return copy.deepcopy(dict(spec)), None
    if not isinstance(spec, (str, os.PathLike)):
        raise SceneError("spec", f"expected a YAML file or a mapping, got {type(spec).__name__}",
                         "pass the path of a sweep YAML file or a dict")
    path = Path(spec)
    if not path.is_file():
        raise SceneError(str(path), "sweep spec file not found", "check the path")
    data = read_yaml(path)
    if not isinstance(data, Mapping):
        raise SceneError(str(path), "top level must be a mapping",
                         "give a mapping with base, grid (or random) and outputs")
    return dict(data), path


def _set(data, key, value, where):
    """``set_path`` on a scene mapping, its error blamed on ``where`` in the spec."""
    try:
        set_path(data, key, value, schema=Scene)
    except SceneError as err:
        raise SceneError(where, f"{err.path}: {err.problem}", err.fix) from None


def _matches(err_path, key):
    """True when a scene error at ``err_path`` concerns the swept ``key``."""
    norm = re.sub(r"\[(\d+)\]", r".\1", key)
    path = re.sub(r"\[(\d+)\]", r".\1", err_path or "")
    return path == norm or path.startswith(norm + ".") or norm.startswith(path + ".") and path != ""


def _draw(rng, rule):
    if isinstance(rule, Mapping):
        return copy.deepcopy(rule["choice"][int(rng.integers(len(rule["choice"])))])
    lo, hi, scale = rule
    if scale == "log":
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    if scale == "int":
        return int(rng.integers(int(lo), int(hi) + 1))
    return float(rng.uniform(lo, hi))


class SweepPlan:
    """A validated sweep: the scenes (resolved dicts), the swept values and the outputs."""

    def __init__(self, *, name, scenes, axes, values, outputs, fs, plot, kind, spec, out):
        self.name = name
        self.scenes = scenes          # list of (scene name, resolved scene dict)
        self.axes = axes              # swept keys, in order
        self.values = values          # per scene: {key: value as the resolved scene holds it}
        self.outputs = outputs        # list of (name, section, parts, analysis)
        self.fs = fs
        self.plot = plot
        self.kind = kind              # "grid" or "random"
        self.spec = spec
        self.out = out

    @property
    def analyses(self):
        needed = {o[3] for o in self.outputs if o[3] is not None}
        from .analysis.measure import ANALYSES
        return tuple(a for a in ANALYSES if a in needed)


def plan_sweep(spec):
    """Validate a SPEC (file or mapping) into a :class:`SweepPlan`; SceneError names the bad field."""
    data, source = _load_spec(spec)
    try:
        return _plan(validate(SweepSpec, data), source)
    except SceneError as err:
        if source is not None and err.source is None:
            raise SceneError(str(err), source=str(source)) from None
        raise


def _base(spec, source):
    """(resolved or raw scene mapping without its name, the base's name) of ``spec.base``."""
    if isinstance(spec.base, dict):
        data = copy.deepcopy(spec.base)
        return data, str(data.pop("name", None) or "base")
    params_path = spec.params
    if not params_path.is_absolute() and not params_path.is_file() and source is not None:
        near = source.parent / params_path
        if near.is_file():
            params_path = near
    ref = spec.base
    if source is not None and not Path(ref).is_file() and (source.parent / ref).is_file():
        ref = str(source.parent / ref)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            scene = load_scene(ref, params=params_path)
    except SceneError as err:
        raise SceneError("base", str(err), None) from None
    data = scene.to_dict()
    del data["name"]
    return data, scene.name


def _plan(spec, source):
    name = spec.name or (source.stem if source is not None else "sweep")
    outputs, extra_mu = [], []
    for o in spec.outputs:
        section, parts, analysis, mu = _output_spec(o)
        outputs.append((o, section, parts, analysis))
        if mu is not None:
            extra_mu.append(mu)

    base_data, base_name = _base(spec, source)
    for key, value in spec.set.items():
        _set(base_data, key, value, f"set.{key}")
    if extra_mu:
        mu = list(base_data.get("mu") or fields_of(Scene)["mu"].default)
        mu += [m for m in extra_mu if not any(math.isclose(m, float(x)) for x in mu if isinstance(x, numbers.Real))]
        base_data["mu"] = mu

    combos = []   # list of list of (key, value, where)
    if spec.grid is not None:
        kind, axes = "grid", list(spec.grid)
        lists = [[(v, f"grid.{key}[{j}]") for j, v in enumerate(values)] for key, values in spec.grid.items()]
        for combo in itertools.product(*lists):
            combos.append([(k, v, w) for k, (v, w) in zip(axes, combo)])
    else:
        kind, axes = "random", list(spec.random.ranges)
        rng = np.random.default_rng(spec.random.seed)
        for _ in range(spec.random.n):
            combos.append([(k, _draw(rng, spec.random.ranges[k]), f"random.ranges.{k}") for k in axes])

    scenes, values = [], []
    width = len(str(len(combos) - 1))
    for i, combo in enumerate(combos):
        scene_data = copy.deepcopy(base_data)
        for key, value, where in combo:
            _set(scene_data, key, value, where)
        scene_name = f"{base_name}_{i:0{width}d}"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                resolved = scene_from_dict(scene_data, name=scene_name).to_dict()
        except SceneError as err:
            raise _blame(err, combo, i, spec.set) from None
        scenes.append((scene_name, resolved))
        values.append({key: get_path(resolved, key) for key, _, _ in combo})

    return SweepPlan(name=name, scenes=scenes, axes=axes, values=values, outputs=outputs, fs=spec.fs,
                     plot=spec.plot, kind=kind, spec=spec.to_dict(),
                     out=spec.out)


def _blame(err, combo, i, fixed):
    """The scene error, attributed to the swept value, the ``set`` entry or the base that caused it."""
    for key, value, where in combo:
        if err.problem is not None and _matches(err.path, key):
            return SceneError(where, f"{err.path}: {err.problem} (scene #{i}, {key} = {show(value)})", err.fix)
    for key, value in fixed.items():
        if err.problem is not None and _matches(err.path, str(key)):
            return SceneError(f"set.{key}", f"{err.path}: {err.problem} ({key} = {show(value)})", err.fix)
    setting = ", ".join(f"{k} = {show(v)}" for k, v, _ in combo)
    return SceneError("base", f"scene #{i} ({setting}) is invalid: {err}", None)


# ----------------------------------------------------------------------------- one scene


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
    from .analysis.measure import measure
    from .simulation import simulate

    row = {"index": index, "error": None, "skipped": None}
    record = {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = scene_from_dict(scene_data, name=name)
            traj = simulate(scene, fs=fs)
            record["run"] = {"stop_reason": traj.stop_reason, "t_stop": traj.t_stop, "fs": traj.fs,
                             "steps": traj.stats["steps"], "rhs_evaluations": traj.stats["rhs_evaluations"],
                             "run_s": traj.stats["run_s"], **traj.checks}
            if analyses:
                try:
                    record.update(measure(traj.signals, scene, traj.fs, analyses=analyses).summary)
                except Exception as exc:  # noqa: BLE001 -- one scene's failure must not end the sweep
                    row["error"] = f"analysis: {type(exc).__name__}: {exc}"
                skipped = record.get("skipped") or {}
                row["skipped"] = "; ".join(f"{k}: {v}" for k, v in skipped.items()) or None
    except Exception as exc:  # noqa: BLE001
        row["error"] = f"simulation: {type(exc).__name__}: {exc}"
    for out_name, section, parts, _ in outputs:
        row[out_name] = _lookup(record, section, parts)
    return row


# ----------------------------------------------------------------------------- execution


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


def _run_dask(tasks, scheduler, say):
    try:
        from dask.distributed import Client, as_completed
    except ImportError as err:
        raise RuntimeError('running on a Dask cluster needs dask.distributed: pip install "dask[distributed]"') from err
    own = isinstance(scheduler, (str, os.PathLike))
    client = Client(str(scheduler)) if own else scheduler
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


# ----------------------------------------------------------------------------- plot


def plot_sweep(table, plan, path):
    """One output over the first swept key (one line per setting of the other grid keys); the output name."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    numeric = [o[0] for o in plan.outputs if table.numeric(o[0]) and np.isfinite(table[o[0]]).any()]
    complete = [n for n in numeric if np.isfinite(table[n]).all()]
    name = plan.plot if plan.plot is not None else (complete or numeric or [None])[0]
    fig, ax = plt.subplots(figsize=(7, 4.6))
    first = plan.axes[0]
    xs = [v[first] for v in plan.values]
    scalar_x = all(isinstance(x, numbers.Real) and not isinstance(x, bool) for x in xs)
    if scalar_x:
        xnum = np.array(xs, dtype=float)
        labels = None
    else:
        uniq = []
        for x in xs:
            if x not in uniq:
                uniq.append(x)
        xnum = np.array([uniq.index(x) for x in xs], dtype=float)
        labels = [json.dumps(u) if not isinstance(u, str) else u for u in uniq]
    if name is None or not table.numeric(name):
        ax.text(0.5, 0.5, "no numeric output to plot", ha="center", transform=ax.transAxes)
    else:
        y = table[name]
        if plan.kind == "grid" and len(plan.axes) > 1:
            groups = {}
            for i, v in enumerate(plan.values):
                label = ", ".join(f"{k}={_short(v[k])}" for k in plan.axes[1:])
                groups.setdefault(label, []).append(i)
            for label, idx in list(groups.items())[:12]:
                idx = sorted(idx, key=lambda i: xnum[i])
                ax.plot(xnum[idx], y[idx], "o-", label=label)
            ax.legend(fontsize=7)
        else:
            order = np.argsort(xnum, kind="stable")
            ax.plot(xnum[order], y[order], "o" if plan.kind == "random" else "o-")
        ax.set_ylabel(name)
    if scalar_x and np.all(xnum > 0) and xnum.max() / xnum.min() > 100:
        ax.set_xscale("log")
    if labels is not None:
        ax.set_xticks(range(len(labels)), labels, fontsize=8)
    ax.set_xlabel(first)
    ax.set_title(f"sweep '{plan.name}': {name} over {first} ({len(table)} scenes)", fontsize=10)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)
    return name


def _short(v):
    if isinstance(v, float):
        return f"{v:g}"
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v)
