"""The render settings: a scene's ``audio:`` mapping, validated into :class:`Audio`."""
from __future__ import annotations

import dataclasses
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, field_validator

from ..schema.errors import SceneError, invalid, kind_of
from ..schema.signals import DEFAULT_KINDS, KINDS
from ..schema.types import Block, Positive, Real, Whole, block, field, validate, whole_number
from .wav import SAMPLE_RATES, SUBTYPES

__all__ = ["KINDS", "SETTLE_S", "Audio", "audio_settings", "settled"]


#: The excitation's fade-in when ``settle_s`` is not given, s (at most a quarter of the run).
SETTLE_S = 1.0


@block
class Audio(Block):
    """The scene's ``audio:`` settings, with the defaults filled in.

    ``kinds`` (renders, in :data:`KINDS` order), ``sample_rate`` (Hz), ``format`` (WAV
    sample format), ``transpose`` (pitch factor; None: the default rule), ``speed``
    (audification speed-up), ``loss_factor`` (modal loss factor eta), ``modes`` (plate
    modes), ``loudness`` of the pitch render, ``settle_s`` (fade-in of the excitation, s;
    None: :data:`SETTLE_S`, at most a quarter of the run: :func:`settled`).
    """

    kinds: tuple[str, ...] = field(f"give a list from {list(KINDS)}, e.g. [physical, pitch]", DEFAULT_KINDS)
    sample_rate: Annotated[Literal[SAMPLE_RATES], BeforeValidator(whole_number)] = field("give 44100 or 48000", 48000)
    format: Literal[tuple(SUBTYPES)] = field("give pcm24 or float", "pcm24")
    transpose: Positive | None = field("give a factor > 0 (e.g. 128), or leave it out for the default rule", None)
    speed: Real = field("give a factor >= 1 (e.g. 16)", 16.0, ge=1)
    loss_factor: Real = field("give a loss factor eta with 0 < eta <= 0.5 (e.g. 0.002)", 0.002, gt=0, le=0.5)
    modes: Whole = field("give a whole number of plate modes from 2 to 40 (e.g. 12)", 12, ge=2, le=40)
    loudness: Literal["amplitude", "constant"] = field("give amplitude or constant", "amplitude")
    settle_s: Real | None = field("give a fade-in time of the excitation in s, >= 0 (e.g. 1), or leave it out",
                                  None, ge=0)

    @field_validator("kinds", mode="before")
    @classmethod
    def _listed(cls, kinds: Any) -> Any:
        return [kinds] if isinstance(kinds, str) else kinds

    @field_validator("kinds")
    @classmethod
    def _known_once_in_order(cls, kinds: tuple[str, ...]) -> tuple[str, ...]:
        for kind in kinds:
            if kind not in KINDS:
                raise invalid(f"unknown kind {kind!r}")
        if len(set(kinds)) != len(kinds):
            raise invalid(f"a kind is listed twice in {list(kinds)}")
        return tuple(k for k in KINDS if k in kinds)


def audio_settings(audio: Any) -> Audio:
    """Validate the scene's free-form ``audio:`` value (None: the defaults).

    Raises
    ------
    SceneError
        Naming ``audio.<key>``, e.g. ``audio.sample_rate: unknown value 22050; give 44100 or 48000``.
    """
    if audio is None:
        return Audio()
    if not isinstance(audio, dict):
        raise SceneError("audio", f"expected a mapping of settings, got {kind_of(audio)}",
                         "write audio: {kinds: [physical, pitch], sample_rate: 48000, ...}")
    try:
        return validate(Audio, audio)
    except SceneError as err:
        raise err.within(None, "audio.") from None


def settled(settings: Audio, duration_s: float) -> Audio:
    """``settings`` with ``settle_s`` resolved for a run of ``duration_s`` seconds.

    The given fade-in, which must be shorter than the run, or :data:`SETTLE_S` capped at a
    quarter of the run.

    Raises
    ------
    SceneError
        ``audio.settle_s`` when the given fade-in is not shorter than the run.
    """
    if settings.settle_s is None:
        return dataclasses.replace(settings, settle_s=min(SETTLE_S, 0.25 * duration_s))
    if settings.settle_s >= duration_s:
        raise SceneError("audio.settle_s", f"a fade-in of {settings.settle_s:g} s is not shorter than the run "
                         f"({duration_s:.3g} s)", f"give a settle time below {duration_s:.3g} s, or leave it out")
    return settings
