"""The wnn_id parameters that act in flight: each running identifier's learning rates
(``identifiers.run.<name>.<field>`` for the fields in its ``LIVE_FIELDS``).

ROS-free: the wnn_id node applies a ``ros2 param set`` through :func:`apply`, and so does the
in-process flight for a phase's ``parameter_schedule``, so both change the same numbers at the
same step boundary.
"""
from __future__ import annotations

from tailsitter_sim.validation import with_value

from .factory import IdentifierBank

PREFIX = "identifiers.run."


def live_names(bank: IdentifierBank) -> list[str]:
    """Every parameter name of ``bank`` that may change in flight."""
    return [f"{PREFIX}{name}.{field}" for name, identifier in bank.identifiers.items()
            for field in identifier.LIVE_FIELDS]


def apply(bank: IdentifierBank, name: str, value) -> None:
    """Set parameter ``name`` to ``value`` from the next update on; ValueError naming it (and
    changing nothing) when it is not live or the value is refused by the identifier's model."""
    if name not in live_names(bank):
        raise ValueError(f"{name}: not a parameter wnn_id changes in flight (live: {', '.join(live_names(bank))})")
    identifier, _, field = name[len(PREFIX):].partition(".")
    try:
        config = with_value(bank.identifiers[identifier].config, field, value)
    except ValueError as err:
        raise ValueError(f"{PREFIX}{identifier}.{err}") from None
    bank.retune(identifier, config)
