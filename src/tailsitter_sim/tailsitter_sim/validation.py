"""Configuration models and how every configuration error names its input.

``FrozenConfig`` is the base of the sim's configuration sections; ``error_lines`` gives one
``dotted.key: message`` line per pydantic error; ``with_value`` is a model with one dotted key
changed, validated by the same model (how a change in flight is checked).
"""
from __future__ import annotations

from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

Model = TypeVar("Model", bound=BaseModel)


class FrozenConfig(BaseModel):
    """A configuration section: unknown keys, NaN and infinities are errors; immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def error_lines(err: ValidationError, prefix: tuple[str, ...] = ()) -> list[str]:
    """``a.b.c: message`` for each error of ``err``, the key after ``prefix`` (``<root>`` for a
    model-level error with no key)."""
    return [f"{'.'.join([*prefix, *map(str, e['loc'])]) or '<root>'}: {e['msg']}"
            for e in err.errors()]


def with_value(model: Model, dotted: str, value: Any) -> Model:
    """A copy of ``model`` with the field at ``dotted`` (``channels.delta_e.gains.kp``) set to
    ``value`` and the whole model validated again (its validators see the change). ValueError
    naming the key for an unknown key or a value the model rejects; ``model`` is untouched."""
    data = model.model_dump(mode="python")
    node, parts = data, dotted.split(".")
    for depth, part in enumerate(parts):
        key: Any = int(part) if isinstance(node, (list, tuple)) and part.isdigit() else part
        try:
            inner = node[key]
        except (KeyError, IndexError, TypeError):
            raise ValueError(f"{dotted}: no such key ({'.'.join(parts[:depth + 1])})") from None
        if depth == len(parts) - 1:
            if isinstance(inner, (dict, list, tuple)):
                raise ValueError(f"{dotted}: is a section, not a value")
            if isinstance(node, tuple):
                raise ValueError(f"{dotted}: part of a fixed tuple; set the whole {'.'.join(parts[:-1])}")
            node[key] = value
        else:
            node = inner
    try:
        return type(model).model_validate(data)
    except ValidationError as err:
        raise ValueError("; ".join(error_lines(err))) from None
