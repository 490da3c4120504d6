"""Parameter changes at step boundaries: a phase's ``parameter_schedule`` (ROS-free).

Each change (config.ParameterChange) names a node (``awpid``, ``wnn_id``), one of its parameters as ``ros2 param``
shows it and a value; it acts from the first step boundary at or after its ``t``
(tailsitter_sim.clock.step_at), through the same function the node uses for a live
``ros2 param set`` (tailsitter_awpid.live / tailsitter_wnn_id.live), and is announced as the
event ``parameter:<node>/<name>=<value>``. The awpid and wnn_id nodes apply the same schedule
at the same steps, so a lockstep graph run with changes equals the in-process run.
"""
from __future__ import annotations

from typing import Callable

from tailsitter_sim.clock import StepSchedule
from tailsitter_sim.ros.topics import AWPID, CONTROLLER_ORIGIN, IDENTIFIER_ORIGIN, WNN_ID

from .config import LIVE_APPLY
from .flight import Flight, Hook


# node -> (the object of a Flight its parameters act on, the origin of its events)
TARGETS: dict[str, tuple[Callable[[Flight], object], str]] = {
    AWPID: (lambda flight: flight.source, CONTROLLER_ORIGIN),
    WNN_ID: (lambda flight: flight.identifiers, IDENTIFIER_ORIGIN),
}


class ParameterSchedule(Hook):
    """Applies the changes due before each step (time order; same step: list order)."""

    def __init__(self, changes, rate_hz: float) -> None:
        self._schedule = StepSchedule(((c.t, c) for c in changes), rate_hz)

    def before_step(self, flight: Flight) -> None:
        for change in self._schedule.due(flight.k):
            target, origin = TARGETS[change.node]
            LIVE_APPLY[change.node](target(flight), change.name, change.value)
            flight.announce(origin, change.event_name())
