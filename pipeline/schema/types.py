"""The building blocks of the schema: the base model and the value types.

* :func:`block` and :class:`Block` -- every model is a frozen, keyword-only pydantic
  dataclass (so ``dataclasses.replace`` gives a validated copy) deriving from ``Block``:
  unknown keys refused, no nan/inf, and a key whose value is ``null`` counts as absent (so
  its default applies); :func:`validate` turns a mapping into one, or raises the
  :class:`~.errors.SceneError` line;
* :data:`Real` -- a finite float, also from a string ``float()`` reads (YAML 1.1 loads
  ``193e9`` and ``1.5e3`` as strings);
* :data:`Whole` -- a whole number, also from ``2e7`` or ``"2e7"``;
* :data:`Positive`, :data:`NonNegative` -- a :data:`Real` > 0, >= 0;
* :func:`vector` -- a list of a fixed (or at least one) number of values;
* :data:`Free` -- free-form plain JSON data (str keys, finite numbers), deep-copied.
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Annotated, Any

from pydantic import BeforeValidator, ConfigDict, Field, ValidationError, model_validator
from pydantic.dataclasses import dataclass
from pydantic_core import ArgsKwargs, PydanticCustomError

from .errors import SceneError, from_validation_error, invalid, kind_of, show

__all__ = [
    "Block", "Free", "NonNegative", "Positive", "Real", "Whole", "as_number", "block", "field", "real_number",
    "validate", "vector", "whole_number",
]


def block(cls: type) -> type:
    """Make ``cls`` a schema model: a frozen, keyword-only pydantic dataclass that refuses
    unknown keys and nan/inf (every model of the schema is decorated so, deriving from Block)."""
    return dataclass(cls, config=ConfigDict(extra="forbid", allow_inf_nan=False), frozen=True, kw_only=True)


@block
class Block:
    """Base of every schema model: a key whose value is null counts as absent."""

    @model_validator(mode="before")
    @classmethod
    def _null_is_absent(cls, data: Any) -> Any:
        if isinstance(data, ArgsKwargs):        # called as cls(...)
            return ArgsKwargs(data.args, {k: v for k, v in (data.kwargs or {}).items() if v is not None})
        if isinstance(data, Mapping):
            return {key: value for key, value in data.items() if value is not None}
        return data

    def to_dict(self) -> dict:
        """The block as plain JSON-serialisable data (lists, not tuples); it validates back to itself."""
        return self.__pydantic_serializer__.to_python(self, mode="json")


def validate(cls: type, data: Any) -> Any:
    """``data`` (a mapping) validated into the schema model ``cls``.

    Raises
    ------
    SceneError
        The first problem, as its one line (:func:`~.errors.from_validation_error`).
    """
    try:
        return cls.__pydantic_validator__.validate_python(data)
    except ValidationError as err:
        raise from_validation_error(err, cls) from None


def field(fix: str, default: Any = ..., *, rule: str | None = None, **constraints: Any) -> Any:
    """A model field whose description is the fix shown when its value is wrong.

    Parameters
    ----------
    fix : str
        How to give the value, e.g. ``"give the disk radius in m, e.g. 0.5"``.
    default : optional
        The default (none: the field is required).
    rule : str, optional
        The bounds in words when the default wording of ``constraints`` (``> 0``,
        ``in (-1, 0.5)``) is not the one to show, e.g. ``"strictly between 0 and 90"``.
    **constraints
        pydantic's ``gt``, ``ge``, ``lt``, ``le``, ``min_length``, ...
    """
    extra = {"rule": rule} if rule is not None else None
    return Field(default, description=fix, json_schema_extra=extra, **constraints)


def real_number(value: Any) -> float:
    """A finite float from a number or a numeric string; a pydantic error otherwise."""
    if isinstance(value, bool) or value is None:
        raise invalid(f"expected a number, got {kind_of(value)}")
    if isinstance(value, numbers.Real):
        x = float(value)
    elif isinstance(value, str):
        try:
            x = float(value.strip())
        except ValueError:
            raise invalid(f"expected a number in SI units, got {show(value)}") from None
    else:
        raise invalid(f"expected a number, got {kind_of(value)}")
    if not math.isfinite(x):
        raise invalid(f"must be a finite number, got {show(value)}")
    return x


def whole_number(value: Any) -> int:
    """A whole number from 20000000, 2e7 or "2e7"; a pydantic error otherwise."""
    x = real_number(value)
    if not x.is_integer():
        raise invalid(f"must be a whole number, got {show(value)}")
    return int(x)


#: A finite float (from a number or a numeric string), SI.
Real = Annotated[float, BeforeValidator(real_number)]
#: A whole number (from 20000000, 2e7 or "2e7").
Whole = Annotated[int, BeforeValidator(whole_number)]
Positive = Annotated[Real, Field(gt=0)]
NonNegative = Annotated[Real, Field(ge=0)]


def as_number(value: Any, path: str, fix: str) -> float:
    """A finite float from a number or a numeric string; :class:`SceneError` at ``path`` otherwise."""
    try:
        return real_number(value)
    except PydanticCustomError as err:
        raise SceneError(path, err.context["problem"], fix) from None


def vector(n: int | None = None, item: Any = Real) -> Any:
    """A list of ``n`` values (at least one when ``n`` is None) of type ``item``, held as a tuple."""

    def check(value: Any) -> Any:
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence):
            raise invalid(f"expected a list, got {kind_of(value)}")
        if n is not None and len(value) != n:
            raise invalid(f"expected {n} values, got {len(value)}")
        if not value:
            raise invalid("expected at least one value, got an empty list")
        return value

    return Annotated[tuple[item, ...], BeforeValidator(check)]


def _plain(value: Any, path: str = "") -> Any:
    """A deep copy of free-form data, checked to be plain JSON (str keys, finite numbers)."""
    fix = "use only strings, numbers, booleans, null, lists and mappings with string keys"
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        if not math.isfinite(value):
            raise invalid(f"must be a finite number, got {show(value)}", fix=fix, path=path)
        return float(value)
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            where = f"{path}.{k}" if path else str(k)
            if not isinstance(k, str):
                raise invalid(f"key {show(k)} is not a string", fix="quote the key", path=where)
            out[k] = _plain(v, where)
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{path}[{i}]") for i, v in enumerate(value)]
    raise invalid(f"unsupported value {kind_of(value)}", fix="quote it, or " + fix, path=path)


def _free(value: Any) -> Any:
    if not isinstance(value, (Mapping, list, tuple)):
        raise invalid(f"expected a mapping or a list, got {kind_of(value)}")
    return _plain(value)


#: Free-form plain data: a mapping or a list of strings, finite numbers, booleans, null.
Free = Annotated[Any, BeforeValidator(_free)]
