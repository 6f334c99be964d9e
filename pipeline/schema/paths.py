"""Setting one value at a dotted path of a raw scene mapping (``--set`` and the sweeps).

A path is dotted keys with list positions as ``[i]`` or ``.i``: ``disk.E``,
``dissipation.d[0]``, ``dissipation.d.0``, ``audio.kinds``. :func:`set_path` checks the
path against the schema before it sets anything, so a misspelt key is reported with a
did-you-mean, and creates the sections (mappings) the path passes through.
"""
from __future__ import annotations

import copy
import re
from typing import Any

from .errors import SceneError, did_you_mean, kind_of
from .walk import Place, fields_of, shape

__all__ = ["get_path", "set_path", "split_path"]

_INDEXED = re.compile(r"^(.*?)\[(-?\d+)\]$")
_EXAMPLE = "e.g. disk.E or dissipation.d[0]"


def split_path(key: Any) -> list[tuple[str | int, str]]:
    """The steps of a dotted path, each with the path spelt up to it.

    ``"dissipation.d[0]"`` -> ``[("dissipation", "dissipation"), ("d", "dissipation.d"),
    (0, "dissipation.d[0]")]``; a part of digits after the first is a list position.
    Raises :class:`SceneError` for an empty path or an empty part.
    """
    if not isinstance(key, str) or not key.strip():
        raise SceneError(str(key), "expected a dotted scene key such as 'disk.E'", _EXAMPLE)
    key = key.strip()
    steps: list[tuple[str | int, str]] = []
    spelt = ""
    for raw in key.split("."):
        spelt = f"{spelt}.{raw}" if steps else raw
        m = _INDEXED.match(raw)
        if m and m.group(1):
            steps.append((m.group(1), spelt[: len(spelt) - len(raw) + len(m.group(1))]))
            steps.append((int(m.group(2)), spelt))
        elif m and steps:
            steps.append((int(m.group(2)), spelt))
        elif raw.lstrip("-").isdigit() and steps:
            steps.append((int(raw), spelt))
        elif raw and not m:
            steps.append((raw, spelt))
        else:
            raise SceneError(key, "empty part in the key", _EXAMPLE)
    return steps


def set_path(data: dict, key: str, value: Any, *, schema: type) -> None:
    """Set ``data[key]`` (a deep copy of ``value``) in place, ``key`` a dotted path.

    Parameters
    ----------
    data : dict
        A raw scene mapping (as loaded from YAML).
    key : str
        The dotted path, ``disk.E`` or ``dissipation.d[0]``.
    value
        The new value (not validated here).
    schema : pydantic model class
        The model ``data`` is for: the path must name its keys (anything goes inside a
        free-form field such as ``audio``).

    Raises
    ------
    SceneError
        At the path spelt up to the bad step: an unknown key (with did-you-mean), a key
        into a value, a position into something that is not a list or out of its range.
    """
    steps = split_path(key)
    place, node, before = Place(schema), data, ""
    for i, (part, spelt) in enumerate(steps):
        held = shape(place.field)
        if held == "value":
            where = "is a value, not a section" if i == 1 else "has no sub-keys"
            raise SceneError(spelt, f"'{before}' {where}", f"set the whole value: {before}=...")
        if isinstance(part, int) and held in ("model", "mapping"):
            raise SceneError(spelt, f"'{before}' is a mapping, not a list", f"name a key of {before}")
        if isinstance(part, str) and held == "list":
            raise SceneError(spelt, f"'{before}' is a list, not a mapping", f"give a position, e.g. {before}[0]")
        place.step(part)
        if place.lost and held == "model":
            raise SceneError(spelt, "unknown key", did_you_mean(part, _keys(place)))
        last = i == len(steps) - 1
        if isinstance(node, list):
            if not isinstance(part, int) or not -len(node) <= part < len(node):
                raise SceneError(spelt, f"index {part} out of range for a list of {len(node)}",
                                 f"use 0..{len(node) - 1}, or set the whole list")
        elif isinstance(node, dict):
            part = part if isinstance(part, str) else str(part)
        else:
            raise SceneError(before, f"is {kind_of(node)} in the scene, not a mapping or a list",
                             f"set the whole value: {before}=...")
        if last:
            node[part] = copy.deepcopy(value)
            return
        child = node[part] if isinstance(node, list) else node.get(part)
        if child is None:
            if isinstance(steps[i + 1][0], int):
                raise SceneError(steps[i + 1][1], f"'{spelt}' is not set, so it has no position to set",
                                 f"set the whole list: {spelt}=[...]")
            child = node[part] = {}
        node, before = child, spelt


def _keys(place: Place) -> list[str]:
    """The keys the model(s) at ``place`` take."""
    return list(dict.fromkeys(k for m in place.owner for k in fields_of(m)))


def get_path(data: Any, key: str) -> Any:
    """The value at the dotted path ``key`` of plain data (None where the path is absent)."""
    node = data
    for part, _ in split_path(key):
        if isinstance(node, dict):
            node = node.get(part if isinstance(part, str) else str(part))
        elif isinstance(node, list) and isinstance(part, int) and -len(node) <= part < len(node):
            node = node[part]
        else:
            return None
    return node
