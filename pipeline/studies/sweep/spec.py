"""A sweep's SPEC: the pydantic model, its outputs and ranges, and reading it from YAML."""
from __future__ import annotations

import copy
import difflib
import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any

from pydantic import AfterValidator, BeforeValidator, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

from ...scene import SceneError
from ...schema.errors import invalid, show
from ...schema.types import Block, Positive, Whole, block, field, real_number, vector
from ...schema.yamlio import read_yaml


DEFAULT_OUTPUTS = ("slip_onset_0.3", "forced_ratio_median", "natural_hz", "stop_reason", "t_stop")

#: Named outputs: (section, dotted key path) in the per-scene record; section "run" is the simulation
#: (``contact``'s ``sliding`` keys are null for a rolling contact).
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
    "first_slide_s": ("contact", "sliding.first_slide_s"),
    "first_slide_theta_deg": ("contact", "sliding.first_slide_theta_deg"),
    "sliding_fraction": ("contact", "sliding.sliding_fraction"),
    "sliding_work_J": ("contact", "sliding.sliding_work_J"),
    "spin_time_s": ("end_of_rolling", "spin_time_s"),
    "final_precession_hz": ("end_of_rolling", "final_precession_hz"),
}


#: Sections of a dotted output path, and the analysis each needs (None: the simulation only).
SECTIONS = {"run": None, "forced": "forced", "natural": "natural", "contact": "contact",
            "rise_fit": "rise_fit", "rise_fit_psidot": "rise_fit", "end_of_rolling": "rise_fit"}


_SLIP = re.compile(r"^slip_onset_(.+)$")


def output_spec(name):
    """(section, path parts, analysis needed, extra mu) of output ``name``; a pydantic error if unknown."""
    if name in OUTPUTS:
        section, key = OUTPUTS[name]
        return section, key.split("."), SECTIONS[section], None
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
    output_spec(name)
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


#: Most scenes a sweep plans (every variant is validated before anything runs).
MAX_SCENES = 100_000


@block
class RandomDraws(Block):
    """``random:``: ``n`` scenes, every key drawn (seeded by ``seed``) from its range."""

    n: Whole = field(f"give the number of scenes, a whole number from 1 to {MAX_SCENES:,}, e.g. n: 50", ge=1,
                     le=MAX_SCENES)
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
        if self.grid is not None and math.prod(len(values) for values in self.grid.values()) > MAX_SCENES:
            raise invalid(f"has {math.prod(len(v) for v in self.grid.values()):,} combinations, more than "
                          f"{MAX_SCENES:,}", path="grid", fix="sweep fewer values, or draw a random sample")
        if self.plot is not None and self.plot not in self.outputs:
            raise invalid(f"{show(self.plot)} is not one of the outputs", path="plot",
                          fix=f"choose one of {', '.join(self.outputs)}")
        return self


def load_spec(spec):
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
