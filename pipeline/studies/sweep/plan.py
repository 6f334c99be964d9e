"""A sweep's plan: every variant of the base scene, validated before anything runs."""
from __future__ import annotations

import copy
import itertools
import math
import numbers
import re
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ...scene import Scene, SceneError, load_scene, scene_from_dict
from ...schema.errors import show
from ...schema.paths import get_path, set_path
from ...schema.types import validate
from ...schema.walk import fields_of
from .spec import SweepSpec, load_spec, output_spec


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
        from ...schema.analyses import ANALYSES
        return tuple(a for a in ANALYSES if a in needed)


def plan_sweep(spec):
    """Validate a SPEC (file or mapping) into a :class:`SweepPlan`; SceneError names the bad field."""
    data, source = load_spec(spec)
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
        section, parts, analysis, mu = output_spec(o)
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
