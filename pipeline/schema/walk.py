"""Walking the schema along a path: what a dotted path (or a pydantic error location) names.

:class:`Place` steps from a model through its fields, a discriminated union's members,
list positions and mapping keys, keeping the dotted path, the field it ends at, the
model(s) holding that field and the nearest field description (the fix of an error
there). The error adapter (:mod:`.errors`) and the dotted-path setter (:mod:`.paths`)
both use it.
"""
from __future__ import annotations

import re
import types
import typing
from collections.abc import Sequence
from typing import Any

from pydantic.dataclasses import is_pydantic_dataclass
from pydantic.fields import FieldInfo

__all__ = ["Place", "choices", "constraints", "fields_of", "models_of", "shape", "strip_optional", "tag"]

_PART = re.compile(r"\[([^\]]*)\]|([^.\[\]]+)")


def strip_optional(annotation: Any) -> Any:
    """``X`` of ``X | None``; anything else unchanged."""
    args = typing.get_args(annotation)
    if _is_union(annotation) and type(None) in args:
        rest = tuple(a for a in args if a is not type(None))
        return rest[0] if len(rest) == 1 else typing.Union[rest]
    return annotation


def _is_union(annotation: Any) -> bool:
    return typing.get_origin(annotation) in (typing.Union, types.UnionType)


def _is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and is_pydantic_dataclass(annotation)


def fields_of(model: type) -> dict[str, FieldInfo]:
    """The fields of a schema model, name -> FieldInfo, in order."""
    return model.__pydantic_fields__


def models_of(annotation: Any) -> list[type]:
    """The models an annotation stands for: one, the members of a union of models, or none."""
    annotation = strip_optional(annotation)
    if _is_model(annotation):
        return [annotation]
    members = typing.get_args(annotation) if _is_union(annotation) else ()
    if members and all(_is_model(m) for m in members):
        return list(members)
    return []


def tag(model: type, discriminator: str) -> str:
    """The discriminator value of a union member (its ``Literal`` field)."""
    return typing.get_args(fields_of(model)[discriminator].annotation)[0]


def choices(field: FieldInfo | None) -> list[Any]:
    """The values a ``Literal`` field allows (empty for any other field)."""
    annotation = strip_optional(field.annotation) if field is not None else None
    return list(typing.get_args(annotation)) if typing.get_origin(annotation) is typing.Literal else []


def constraints(field: FieldInfo) -> list[Any]:
    """The constraints (``Gt(0)``, ...) of a field, also those inside an optional's type."""
    return [*field.metadata, *FieldInfo.from_annotation(strip_optional(field.annotation)).metadata]


def shape(field: FieldInfo | None) -> str:
    """What a field holds: 'model', 'list', 'mapping', 'free' (any plain data) or 'value'."""
    if field is None:
        return "model"
    annotation = strip_optional(field.annotation)
    if models_of(annotation):
        return "model"
    origin = typing.get_origin(annotation)
    if origin in (tuple, list):
        return "list"
    if origin is dict:
        return "mapping"
    return "free" if annotation is Any else "value"


def _element(field: FieldInfo) -> FieldInfo:
    """The field of one element (or mapping value) of a list, tuple or dict field."""
    args = [a for a in typing.get_args(strip_optional(field.annotation)) if a is not Ellipsis]
    return FieldInfo.from_annotation(args[-1] if args else Any)


class Place:
    """A walk through the schema from ``root``: the dotted path so far and what is there.

    Attributes
    ----------
    path : str
        The dotted path walked, ``initial.theta_deg`` or ``dissipation.d[1]``.
    field : FieldInfo or None
        The field (or list element) the path ends at; None at the root.
    owner : list of model classes
        The model(s) whose key the last step named (several in a union not yet narrowed).
    union : FieldInfo or None
        The discriminated-union field passed through, if any.
    fix : str or None
        The nearest field description on the way.
    lost : bool
        True once a step named a key the schema does not have.
    """

    def __init__(self, root: type):
        self.path = ""
        self.models = [root]
        self.owner = [root]
        self.field: FieldInfo | None = None
        self.union: FieldInfo | None = None
        self.fix: str | None = None
        self.lost = False

    def step(self, part: Any, *, index: bool = False) -> None:
        """One step: a key, a union member's tag, or (``index``, or an int) a list position."""
        position = index or isinstance(part, int)
        if not self.lost and len(self.models) > 1 and not position \
                and part in {tag(m, self.union.discriminator) for m in self.models}:
            self.models = [m for m in self.models if tag(m, self.union.discriminator) == part]
            return
        if self.lost or position or not self.models:
            self.path += f"[{part}]" if position else f".{part}"
            if not self.lost and self.field is not None and not index:
                self.field = _element(self.field)
                self.models = models_of(self.field.annotation)
            return
        self.path = f"{self.path}.{part}" if self.path else str(part)
        self.owner = self.models
        self.field = next((fields_of(m)[part] for m in self.models if part in fields_of(m)), None)
        if self.field is None:
            self.lost = True
            return
        self.models = models_of(self.field.annotation)
        if len(self.models) > 1:
            self.union = self.field
        self.fix = self.field.description or self.fix

    def walk(self, loc: Sequence[Any]) -> Place:
        """Steps along a pydantic error location; returns self."""
        for part in loc:
            self.step(part)
        return self

    def follow(self, sub: str) -> None:
        """Steps along ``sub``, a path relative to here: ``"b"``, ``"q[2]"``, ``"[1]"``."""
        for m in _PART.finditer(sub):
            if m.group(1) is not None:
                self.step(m.group(1), index=True)
            else:
                self.step(m.group(2))
