"""The awpid parameters that act in flight: ``controller.<path>`` for every path the
controller's schema marks live (channel gains, learning rates and gain bounds, the guidance's
setpoints and limits, ...: ``Controller.update``). The open-loop excitation has none.

ROS-free: the awpid node applies a ``ros2 param set`` through :func:`apply`, and so does the
in-process flight for a phase's ``parameter_schedule``, so both change the same numbers at the
same step boundary.
"""
from __future__ import annotations

from tailsitter_sim.ros.params import flatten

from .config import is_live
from .controller import Controller
from .mission import MissionController

PREFIX = "controller."


def live_names(source) -> list[str]:
    """Every parameter name of the command source that may change in flight (none for the
    open-loop excitation and the mission)."""
    if not isinstance(source, Controller):
        return []
    return [name for name in flatten(source.config, PREFIX[:-1]) if is_live(source.config, name[len(PREFIX):])]


def apply(source, name: str, value) -> None:
    """Set parameter ``name`` of the command source to ``value`` from the next step on;
    ValueError naming it (and changing nothing) when it is not live or the value is refused
    by the controller's schema."""
    if not isinstance(source, Controller):
        what = ("mission (each mode's controller is built when the mode starts)"
                if isinstance(source, MissionController) else "open-loop excitation")
        raise ValueError(f"{name}: the {what} has no parameter that changes in flight")
    if not name.startswith(PREFIX):
        raise ValueError(f"{name}: not a parameter awpid changes in flight (only {PREFIX}*)")
    try:
        source.update({name[len(PREFIX):]: value})
    except ValueError as err:
        raise ValueError(f"{name} = {value!r} refused: {err}") from None
