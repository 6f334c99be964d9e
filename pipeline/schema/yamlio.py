"""Reading YAML the way the schema wants it: safe, duplicate keys refused, one-line errors."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from .errors import SceneError

__all__ = ["parse_yaml", "read_yaml"]


class _Loader(yaml.SafeLoader):
    """Safe loader that refuses duplicate keys (PyYAML silently keeps the last one)."""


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
    """The data of YAML ``text``; :class:`SceneError` at ``where:<line>`` when it is malformed."""
    try:
        return yaml.load(text, Loader=_Loader)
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
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or str(err)
        raise SceneError(str(path), f"cannot read the file ({reason})",
                         "check the path and its permissions") from None
    return parse_yaml(text, str(path))
