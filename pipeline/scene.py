"""Scenes: YAML loading (numbers as people write them), ``--set`` overrides and validation.

A scene is a YAML mapping. The project's scenes live in ``params.yaml`` under a
top-level ``scenes:`` mapping (name -> scene); a single scene can also be a file of
its own. :func:`load_scene` takes either, applies ``key.path=value`` overrides (the
CLI's ``--set``) to the raw mapping, and validates it into a frozen :class:`Scene`
whose floats are all SI. The schema itself is :mod:`pipeline.schema.models`.

Every problem is reported as one :class:`SceneError` whose message is a single line,
``<field path>: <what is wrong>; <how to fix>`` (prefixed by the file it came from
when there is one).

Conventions of the schema:

* a key whose value is ``null`` counts as absent (so ``--set initial.b=null``
  removes ``b``, and ``solver.fs: null`` means "choose it later");
* numbers may be written as strings that ``float()`` parses, because YAML 1.1 loads
  ``193e9`` and ``1.5e3`` as strings; ``nan``/``inf`` are refused everywhere;
* duplicate keys in a YAML mapping are refused;
* ``analysis`` and ``audio`` are free-form (checked only to be a mapping or a list of
  plain JSON data) and are kept for the later stages.

The paper's scene (Villanueva & Epstein 2005, Sec. III A, Figs. 3-7) is the project's
``params.yaml`` ``scenes.pseudosteady``: :func:`paper_scene` reads it (with changes) as a
plain mapping, and ``PAPER_SCENE`` is that mapping unchanged.
"""
from __future__ import annotations

import copy
import functools
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .schema.errors import SceneError, kind_of, show, suggest
from .schema.models import (
    DEFAULT_SIGN_WIDTH, INITIAL_KINDS, MODELS, SCENE_MODELS, SIGN_LAWS, THICK_DISK_RATIO, Contact, Disk,
    Dissipation, Friction, Initial, Scene, Solver,
)
from .schema.paths import set_path, split_path
from .schema.types import as_number, validate
from .schema.yamlio import parse_yaml, read_yaml

__all__ = [
    "DEFAULT_SIGN_WIDTH",
    "INITIAL_KINDS",
    "MODELS",
    "SCENE_MODELS",
    "PAPER_SCENE",
    "PROJECT_PARAMS",
    "SIGN_LAWS",
    "THICK_DISK_RATIO",
    "Contact",
    "Disk",
    "Dissipation",
    "Friction",
    "Initial",
    "Scene",
    "SceneError",
    "Solver",
    "as_number",
    "load_scene",
    "paper_scene",
    "project_scene",
    "scene_from_dict",
    "scene_names",
]

#: The project's params file, beside the package in a source checkout (or an editable install).
PROJECT_PARAMS = Path(__file__).resolve().parents[1] / "params.yaml"
#: The scene of ``PROJECT_PARAMS`` that is the paper's (Sec. III A, Figs. 3-7).
PAPER_SCENE_NAME = "pseudosteady"


def scene_from_dict(data: Mapping, *, name: str) -> Scene:
    """Validate one raw scene mapping (as loaded from YAML) into a :class:`Scene`.

    Parameters
    ----------
    data : mapping
        The scene; a ``name:`` key in it must agree with ``name``.
    name : str
        The scene's name.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        The first problem, as one line naming the field. A thick disk (c/R > 0.1) is a
        UserWarning, not an error.
    """
    if not isinstance(data, Mapping):
        raise SceneError("", f"a scene must be a mapping, got {kind_of(data)}",
                         "give a mapping with disk, dissipation, initial, t_end, ...")
    if isinstance(data.get("scenes"), Mapping):
        raise SceneError("scenes", "unknown key (this looks like a params file, not one scene)",
                         "pass a scene's name (and params=) or a file holding one scene")
    given = data.get("name")
    if given is not None and given != name:
        raise SceneError("name", f"{show(given)} does not match the scene's name {name!r}",
                         "remove the key or make the two agree")
    return validate(Scene, {**data, "name": name})


# ------------------------------------------------------------------------- files


def _yaml_files_near(path: Path) -> str:
    folder = path.parent if str(path.parent) else Path(".")
    try:
        found = sorted(p.name for p in folder.iterdir()
                       if p.suffix in (".yaml", ".yml") and p.is_file())
    except OSError:
        found = []
    if not found:
        return f"no YAML files in {folder}"
    shown = ", ".join(found[:10]) + (", ..." if len(found) > 10 else "")
    return f"YAML files in {folder}: {shown}"


def _params_scenes(params: Path) -> Mapping:
    if not params.is_file():
        raise SceneError(str(params), "params file not found",
                         f"run from the project root or pass params=; {_yaml_files_near(params)}")
    data = read_yaml(params)
    if not isinstance(data, Mapping):
        raise SceneError(str(params), f"top level must be a mapping, got {kind_of(data)}",
                         "give a mapping with a 'scenes:' mapping of name -> scene")
    scenes = data.get("scenes")
    if scenes is None:
        raise SceneError("scenes", "missing", "add a top-level 'scenes:' mapping of name -> scene",
                         source=str(params))
    if not isinstance(scenes, Mapping):
        raise SceneError("scenes", f"expected a mapping of name -> scene, got {kind_of(scenes)}",
                         "give a mapping of name -> scene", source=str(params))
    for key in scenes:
        if not isinstance(key, str):
            raise SceneError(f"scenes.{key}", "scene names must be strings", "quote the name",
                             source=str(params))
    return scenes


def scene_names(params: str | os.PathLike = "params.yaml") -> list[str]:
    """The names of the scenes in ``params`` (file order)."""
    return list(_params_scenes(Path(params)))


# ---------------------------------------------------------------------- overrides


def _apply_override(data: dict, text: str) -> str:
    """Apply one ``key.path=value`` (value parsed as YAML) to ``data`` in place; return the key path."""
    if not isinstance(text, str) or "=" not in text:
        raise SceneError(f"--set {show(text)}", "expected key.path=value", "e.g. --set disk.E=96.5e9")
    key, _, raw_value = text.partition("=")
    key = key.strip()
    where = f"--set {key}"
    try:
        split_path(key)
    except SceneError:
        raise SceneError(f"--set {show(text)}", "empty key in the path", "e.g. --set disk.E=96.5e9") from None
    value = parse_yaml(raw_value, where)
    try:
        set_path(data, key, value, schema=Scene)
    except SceneError as err:
        raise SceneError(err.path, f"{err.problem} in {where}", err.fix) from None
    return key


def _override_note(err_path: str, applied: list[tuple[str, str]]) -> str:
    """' (from --set ...)' when the failing field was set on the command line."""
    for key, text in applied:
        norm = ".".join(key.split(".")[:2])
        if err_path == norm or err_path.startswith(norm + ".") or err_path.startswith(norm + "["):
            return f" (from --set {text.strip()})"
    return ""


# --------------------------------------------------------------------------- load


def _looks_like_path(ref: str) -> bool:
    return ref.endswith((".yaml", ".yml", ".json")) or "/" in ref or os.sep in ref


def load_scene(ref: str | os.PathLike, *, params: str | os.PathLike = "params.yaml",
               overrides: Sequence[str] = ()) -> Scene:
    """Load and validate one scene.

    Parameters
    ----------
    ref : str or path-like
        A YAML file holding one scene (its name is its ``name:`` key, else the file's
        stem), or the name of a scene in ``params``.
    params : str or path-like
        The params file whose ``scenes:`` hold the named scenes.
    overrides : sequence of str
        ``key.path=value`` strings (the CLI's ``--set``; value parsed as YAML) applied to
        the raw mapping before validation.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        One line naming the file (or the ``--set`` that caused it) and the field.
    """
    if isinstance(overrides, str):
        overrides = (overrides,)
    text = os.fspath(ref)
    path = Path(text)
    if path.is_file():
        source, prefix = str(path), ""
        data = read_yaml(path)
        if not isinstance(data, Mapping):
            got = "an empty file" if data is None else kind_of(data)
            raise SceneError(source, f"top level must be a mapping, got {got}",
                             "write the scene as a mapping with disk, dissipation, initial, t_end")
        given = data.get("name")
        name = given if isinstance(given, str) and given else path.stem
    elif path.is_dir():
        raise SceneError(text, "is a directory, not a scene file",
                         "pass a scene YAML file or a scene name")
    elif _looks_like_path(text):
        raise SceneError(text, "scene file not found", _yaml_files_near(path))
    else:
        params_path = Path(params)
        scenes = _params_scenes(params_path)
        if text not in scenes:
            names = list(scenes)
            guess = suggest(text, names)
            fix = f"available scenes: {', '.join(names) if names else '(none)'}"
            if guess is not None:
                fix = f"did you mean '{guess}'? ({fix})"
            raise SceneError(f"scene {text!r}", f"not a file and not a scene in {params_path}", fix)
        source, prefix, name = str(params_path), f"scenes.{text}.", text
        data = scenes[text]
        if not isinstance(data, Mapping):
            raise SceneError(f"scenes.{text}", f"expected a mapping, got {kind_of(data)}",
                             "give the scene as a mapping with disk, dissipation, initial, t_end",
                             source=source)

    data = copy.deepcopy(dict(data))
    applied = []
    for item in overrides:
        applied.append((_apply_override(data, item), item))
    try:
        return scene_from_dict(data, name=name)
    except SceneError as err:
        note = _override_note(err.path, applied) if err.problem is not None else ""
        if note:        # the culprit came from the command line, not from the file
            raise err.within(None, "", note) from None
        raise err.within(source, prefix) from None


# ------------------------------------------------------------------ the paper's scene


@functools.cache
def _project_scene(name: str) -> dict:
    if not PROJECT_PARAMS.is_file():
        raise SceneError(str(PROJECT_PARAMS), f"params file not found (the project's scenes, {name} among "
                         f"them, are its scenes: the paper's is scenes.{PAPER_SCENE_NAME})",
                         "use a source checkout of euler-disk (or an editable install: pip install -e .)")
    scene = load_scene(name, params=PROJECT_PARAMS).to_dict()
    del scene["name"]
    return scene


def paper_scene(**changes: Any) -> dict:
    """The paper's pseudosteady scene as a plain resolved mapping (no ``name``), with ``changes``.

    :func:`project_scene` of ``scenes.pseudosteady``.
    """
    return project_scene(PAPER_SCENE_NAME, **changes)


def project_scene(name: str, /, **changes: Any) -> dict:
    """One of the project's scenes (``PROJECT_PARAMS``) as a plain resolved mapping, with ``changes``.

    Parameters
    ----------
    name : str
        The scene's name in ``PROJECT_PARAMS`` (``pseudosteady``, ``soft``, ``nonsteady``,
        ``conservative``).
    **changes
        Top-level keys of the scene to change. A mapping value is merged into the
        section key by key (``disk={"E": 96.5e9}``), except ``initial``, which is
        replaced whole (a start of another kind has other keys).

    Returns
    -------
    dict
        A fresh copy of ``PROJECT_PARAMS`` ``scenes.<name>``, resolved (every key
        spelled out, SI floats), with the changes; not validated after them.

    Raises
    ------
    SceneError
        When ``PROJECT_PARAMS`` is not there (an installed, non-editable package).
    """
    data = copy.deepcopy(_project_scene(name))
    for key, value in changes.items():
        if isinstance(value, Mapping) and isinstance(data.get(key), dict) and key != "initial":
            data[key] = {**data[key], **copy.deepcopy(dict(value))}
        else:
            data[key] = copy.deepcopy(value)
    return data


def __getattr__(name: str) -> Any:
    # PAPER_SCENE is read from params.yaml when first asked for, not when the module is imported.
    if name == "PAPER_SCENE":
        return paper_scene()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
