"""One-line errors: :class:`SceneError`, and the adapter from pydantic's ``ValidationError``.

Every problem with a user's input is reported as one line,
``<file>: <field path>: <what is wrong>; <how to fix>``. The validators of the schema
raise pydantic errors; :func:`from_validation_error` turns the first of them into that
line, with the field path dotted (``initial.theta_deg``, ``dissipation.d[1]``), the fix
taken from the field's description and a did-you-mean for a misspelt key.
"""
from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from typing import Any

from pydantic import ValidationError
from pydantic.fields import FieldInfo
from pydantic_core import PydanticCustomError

from .walk import Place, choices, constraints, fields_of, models_of, strip_optional, tag

__all__ = ["SceneError", "did_you_mean", "from_validation_error", "invalid", "kind_of", "show", "suggest"]


class SceneError(ValueError):
    """One line: '<field path>: <what is wrong>; <how to fix>'.

    ``SceneError(path, problem, fix)`` builds that line; ``SceneError(message)`` takes
    a ready one. ``path``, ``problem``, ``fix`` and ``source`` (the file, if any) are
    kept as attributes.
    """

    def __init__(self, path: str, problem: str | None = None, fix: str | None = None,
                 *, source: str | None = None):
        self.path = path
        self.problem = problem
        self.fix = fix
        self.source = source
        if problem is None:
            message = path
        else:
            message = f"{path}: {problem}" if path else problem
            if fix:
                message += f"; {fix}"
        if source:
            message = f"{source}: {message}"
        super().__init__(" ".join(str(message).split()))

    def within(self, source: str | None, path_prefix: str = "", note: str = "") -> SceneError:
        """The same error seen from the file ``source``, at ``path_prefix`` inside it, ``note`` added."""
        if self.problem is None:
            return SceneError(str(self), source=source)
        path = path_prefix + self.path if self.path else path_prefix.rstrip(".")
        return SceneError(path, self.problem + note, self.fix, source=source)


# ------------------------------------------------------------------ wording of values


def show(value: Any) -> str:
    """A short, one-line rendering of a user's value for a message."""
    text = "a mapping" if isinstance(value, Mapping) else repr(value)
    text = " ".join(text.split())
    return text if len(text) <= 40 else text[:37] + "..."


def kind_of(value: Any) -> str:
    """What ``value`` is, in words: 'null', 'a list', "the string '1, 1'", '3 (int)'."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, str):
        return f"the string {show(value)}"
    return f"{show(value)} ({type(value).__name__})"


def suggest(key: Any, candidates: Sequence[str]) -> str | None:
    """The candidate ``key`` was probably meant to be (same letters in another case, or close)."""
    key = str(key)
    for cand in candidates:
        if cand.lower() == key.lower():
            return cand
    close = difflib.get_close_matches(key, list(candidates), n=1, cutoff=0.6)
    return close[0] if close else None


def did_you_mean(key: Any, candidates: Sequence[str], noun: str = "allowed") -> str:
    """``did you mean 'X'?``, or the list of ``candidates`` when none is close."""
    guess = suggest(key, candidates)
    if guess is not None:
        return f"did you mean '{guess}'?"
    return f"{noun}: {', '.join(candidates) if candidates else '(none)'}"


# --------------------------------------------------------------- raising in a validator


def invalid(problem: str, *, fix: str | None = None, path: str | None = None) -> PydanticCustomError:
    """A validation error with our wording, for a validator to raise.

    Parameters
    ----------
    problem : str
        What is wrong, e.g. ``"must be non-zero, got 0.0"``.
    fix : str, optional
        How to fix it; default the description of the field the error is found at.
    path : str, optional
        Where, relative to the field (or model) whose validator raises: ``"b"``,
        ``"q[2]"``, ``"[1]"``; a model validator uses it to name the field it blames.
    """
    ctx = {"problem": problem}
    if fix is not None:
        ctx["fix"] = fix
    if path is not None:
        ctx["path"] = path
    return PydanticCustomError("scene", "{problem}", ctx)


# ------------------------------------------------------------------------ the adapter


def _bounds(field: FieldInfo) -> str | None:
    """The field's numeric bounds in words: '> 0', '>= 0', 'in (-1, 0.5)', 'in [0, 90)'."""
    extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
    if "rule" in extra:
        return extra["rule"]
    lo = hi = None
    for m in constraints(field):
        for name, bracket in (("gt", "("), ("ge", "[")):
            if getattr(m, name, None) is not None:
                lo = (getattr(m, name), bracket)
        for name, bracket in (("lt", ")"), ("le", "]")):
            if getattr(m, name, None) is not None:
                hi = (getattr(m, name), bracket)
    if lo and hi:
        return f"in {lo[1]}{lo[0]:g}, {hi[0]:g}{hi[1]}"
    if lo:
        return f"{'>' if lo[1] == '(' else '>='} {lo[0]:g}"
    if hi:
        return f"{'<' if hi[1] == ')' else '<='} {hi[0]:g}"
    return None


def _as_read(value: Any, field: FieldInfo) -> Any:
    """A number as the field reads it (-8 or "-8" as -8.0 in a float field), to show it."""
    kind = FieldInfo.from_annotation(strip_optional(field.annotation)).annotation
    try:
        return kind(value) if kind in (int, float) else value
    except (TypeError, ValueError):
        return value


def _unknown_key(place: Place) -> tuple[str, str]:
    """An unknown key, or (in a discriminated union) one that another member takes."""
    key = place.path.rsplit(".", 1)[-1]
    union = place.union
    members = models_of(union.annotation) if union is not None else []
    if len(place.owner) == 1 and place.owner[0] in members:
        kind, keys = tag(place.owner[0], union.discriminator), list(fields_of(place.owner[0]))
        every = list(dict.fromkeys(k for m in members for k in fields_of(m)))
        if key in every:
            used = ", ".join(k for k in keys if k != union.discriminator)
            return f"not used by {union.discriminator} '{kind}'", f"remove it ({kind} takes {used})"
        return "unknown key", did_you_mean(key, every)
    return "unknown key", did_you_mean(key, list(dict.fromkeys(k for m in place.owner for k in fields_of(m))))


def _describe(error: dict, place: Place) -> tuple[str, str | None]:
    """``(problem, fix)`` of one pydantic error found at ``place`` (which it may move on)."""
    kind, value, ctx = error["type"], error["input"], error.get("ctx") or {}
    fix = place.fix
    if kind == "scene":
        place.follow(ctx.get("path", ""))
        return ctx["problem"], ctx.get("fix", place.fix)
    if kind == "missing":
        return "missing", fix
    if kind in ("extra_forbidden", "unexpected_keyword_argument"):
        return _unknown_key(place)
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        discriminator = place.field.discriminator
        tags = [tag(m, discriminator) for m in models_of(place.field.annotation)]
        place.follow(discriminator)
        given = value.get(discriminator) if isinstance(value, Mapping) else None
        fix = f"give one of {', '.join(repr(t) for t in tags)}"
        return ("missing", fix) if given is None else _unknown_value(given, tags, fix)
    if kind in ("model_type", "model_attributes_type", "dataclass_type", "dataclass_args_type", "dict_type"):
        return f"expected a mapping, got {kind_of(value)}", fix
    if kind in ("list_type", "tuple_type"):
        return f"expected a list, got {kind_of(value)}", fix
    if kind == "too_short":
        n = ctx.get("min_length", 1)
        what = "an empty mapping" if isinstance(value, Mapping) else "an empty list"
        return f"expected at least {'one value' if n == 1 else f'{n} values'}, got {what}", fix
    if kind == "string_type":
        return f"expected a string, got {kind_of(value)}", fix
    if kind == "string_too_short":
        return "expected a non-empty string", fix
    if kind == "literal_error":
        return _unknown_value(value, choices(place.field), fix)
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        return f"must be {_bounds(place.field)}, got {show(_as_read(value, place.field))}", fix
    return error["msg"], fix


def _unknown_value(value: Any, allowed: Sequence[Any], fix: str | None) -> tuple[str, str | None]:
    """A value not among ``allowed`` (or not even a string, when they all are)."""
    if not isinstance(value, str) and all(isinstance(c, str) for c in allowed):
        return f"expected a string, got {kind_of(value)}", fix
    guess = suggest(value, [str(c) for c in allowed]) if isinstance(value, str) else None
    return f"unknown value {show(value)}", f"did you mean '{guess}'? ({fix})" if guess else fix


def from_validation_error(err: ValidationError, model: type) -> SceneError:
    """The :class:`SceneError` line of the first problem in ``err`` (raised validating ``model``).

    An unknown key is reported before anything else: a misspelt key is usually also the
    reason why another one is missing.
    """
    errors = err.errors(include_url=False)
    unknown = ("extra_forbidden", "unexpected_keyword_argument")
    first = next((e for e in errors if e["type"] in unknown), errors[0])
    place = Place(model).walk(first["loc"])
    problem, fix = _describe(first, place)
    return SceneError(place.path, problem, fix)
