"""Reading YAML the way the schema wants it: safe, bounded, duplicate keys refused, one-line errors.

Bounded: a file of at most :data:`MAX_BYTES`, nested at most :data:`MAX_DEPTH` levels, and
at most :data:`MAX_NODES` values once its aliases are expanded (a few hundred bytes of nested
aliases expand to billions of values, which the validation and every writer would expand).
"""
from __future__ import annotations

import copy
import functools
from pathlib import Path
from typing import Any

import yaml

from .errors import SceneError

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_NODES", "parse_yaml", "read_yaml"]

#: Largest YAML text read, bytes (the project's params.yaml is a few kB).
MAX_BYTES = 1_000_000
#: Deepest nesting of mappings and lists.
MAX_DEPTH = 32
#: Most values (scalars, lists, mappings) in a document, its aliases expanded.
MAX_NODES = 100_000


_SMALL = "give a scene or spec file of a few kB; large data does not belong in it"


class _TooLarge(Exception):
    """A document beyond one of the bounds; the message says which."""


def _expanded_size(node, sizes):
    """Values in ``node`` with every alias expanded (memoised by node: linear in the document)."""
    key = id(node)
    if key in sizes:
        if sizes[key] is None:
            raise _TooLarge("YAML with a recursive alias (a value that contains itself)")
        return sizes[key]
    sizes[key] = None
    if isinstance(node, yaml.MappingNode):
        size = 1 + sum(_expanded_size(k, sizes) + _expanded_size(v, sizes) for k, v in node.value)
    elif isinstance(node, yaml.SequenceNode):
        size = 1 + sum(_expanded_size(v, sizes) for v in node.value)
    else:
        size = 1
    sizes[key] = size
    return size


class _Loader(yaml.SafeLoader):
    """Safe loader that refuses duplicate keys (PyYAML silently keeps the last one) and documents
    beyond :data:`MAX_DEPTH` or :data:`MAX_NODES`."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _TooLarge(f"YAML nested deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None and _expanded_size(node, {}) > MAX_NODES:
            raise _TooLarge(f"YAML of more than {MAX_NODES:,} values once its aliases are expanded")
        return node


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False):
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in seen
            seen.add(key)
        except TypeError:       # unhashable key: let PyYAML report it
            break
        if duplicate:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping", node.start_mark,
                f"found duplicate key {key!r}", key_node.start_mark)
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def parse_yaml(text: str, where: str) -> Any:
    """The data of YAML ``text``; :class:`SceneError` at ``where:<line>`` when it is malformed,
    and at ``where`` when it is beyond the bounds of this module.

    A text parsed before is not parsed again (``euler-disk run`` loads each scene from the same
    params file: 0.1 s a time); the caller gets its own copy."""
    return copy.deepcopy(_parsed(text, where))


@functools.lru_cache(maxsize=8)
def _parsed(text: str, where: str) -> Any:
    if len(text) > MAX_BYTES:
        raise SceneError(where, f"{len(text):,} characters of YAML (at most {MAX_BYTES:,})", _SMALL)
    try:
        return yaml.load(text, Loader=_Loader)
    except _TooLarge as err:
        raise SceneError(where, str(err), "write the values out plainly: no deep nesting, "
                         "no aliases that multiply") from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        what = err.problem or err.context or "syntax error"
        if mark is None:
            raise SceneError(where, f"malformed YAML ({what})", "fix the YAML syntax") from None
        line, col = mark.line + 1, mark.column + 1
        raise SceneError(f"{where}:{line}", f"malformed YAML at line {line}, column {col} ({what})",
                         "fix the YAML there (indentation, ':' after keys, quoting)") from None
    except yaml.YAMLError as err:
        raise SceneError(where, f"malformed YAML ({err})", "fix the YAML syntax") from None


def read_yaml(path: Path) -> Any:
    """The data of the YAML file ``path``; :class:`SceneError` naming the file otherwise."""
    try:
        with path.open("rb") as stream:  # no more than the bound is read, whatever the file's size
            raw = stream.read(MAX_BYTES + 1)
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or str(err)
        raise SceneError(str(path), f"cannot read the file ({reason})",
                         "check the path and its permissions") from None
    if len(raw) > MAX_BYTES:
        raise SceneError(str(path), f"a YAML file of more than {MAX_BYTES:,} bytes", _SMALL)
    return parse_yaml(text, str(path))
