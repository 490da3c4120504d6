"""How every configuration error names its input: ``dotted.key: message`` per pydantic error."""
from __future__ import annotations

from pydantic import ValidationError


def error_lines(err: ValidationError, prefix: tuple[str, ...] = ()) -> list[str]:
    """``a.b.c: message`` for each error of ``err``, the key after ``prefix`` (``<root>`` for a
    model-level error with no key)."""
    return [f"{'.'.join([*prefix, *map(str, e['loc'])]) or '<root>'}: {e['msg']}"
            for e in err.errors()]
