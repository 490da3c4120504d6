"""Parameters that act in flight, for a graph node (awpid, wnn_id): ``ros2 param set`` and the
phase's ``parameter_schedule``, both through the node's own ROS-free live function.

A node hands :class:`LiveParameters` the object its parameters act on (``target``), the names
that may change in flight and ``apply(target, name, value)`` (ValueError naming the parameter,
changing nothing, when it refuses). Then:

- every other parameter but ``use_sim_time`` is declared read-only
  (:meth:`GraphNode.declare_read_only`), so ``ros2 param set`` answers that it is;
- a set of a live parameter is checked at once on a deep copy of ``target`` (a refusal is the
  answer of the parameter service, its reason the ValueError's text, and nothing changes),
  then applied to ``target`` between two steps, so that it acts from the next step computed;
- the node's ``parameter_schedule.N.{t,name,value}`` parameters (the orchestrator writes the
  node's own changes of the phase) are applied at the step boundaries
  (tailsitter_sim.clock.step_at), in the order the in-process runner applies them;
- :meth:`before_step` (called by the node before it computes step k) applies the scheduled
  changes due and announces every change since the last step on ``/tailsitter/events``: kind
  ``parameter``, ``name``, ``value``, the node's ``origin`` and the step k, before the node's
  other events of the step (the in-process order).

A scheduled change is also set as the node's ROS parameter, so ``ros2 param get`` reads the
value in force.
"""
from __future__ import annotations

import array
import copy
from collections.abc import Callable, Iterable

from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter

from ..clock import StepSchedule
from . import io as ros_io, topics
from .params import unflatten

SCHEDULE = "parameter_schedule"


def plain_value(value):
    """A ROS parameter value as the schemas take it (arrays -> lists)."""
    return list(value) if isinstance(value, (array.array, tuple, list)) else value


class LiveParameters:
    """The live parameters of ``node`` acting on ``target`` (module docstring)."""

    def __init__(self, node: ros_io.GraphNode, target, names: Iterable[str],
                 apply: Callable[[object, str, object], None], origin: str, rate_hz: float) -> None:
        self._node, self._target, self._apply = node, target, apply
        self._origin, self._rate_hz = origin, rate_hz
        self.names = frozenset(names)
        self._schedule = StepSchedule(self._read_schedule(), rate_hz)
        self._announce: list[tuple[str, object]] = []  # applied since the last step
        self._scheduling = False  # setting a scheduled change as the ROS parameter
        node.declare_read_only(live=self.names)
        node.add_on_set_parameters_callback(self._check)
        node.add_post_set_parameters_callback(self._accept)

    def _read_schedule(self) -> list[tuple[float, tuple[str, object]]]:
        """The node's ``parameter_schedule`` as (t, (name, value)), each change checked in
        order on a copy of the target; ValueError naming ``parameter_schedule.N``."""
        given = {f"{SCHEDULE}.{key}": parameter.value
                 for key, parameter in self._node.get_parameters_by_prefix(SCHEDULE).items()}
        changes = unflatten(given, SCHEDULE) if given else []
        timed = []
        for index, change in enumerate(changes):
            if not isinstance(change, dict) or set(change) != {"t", "name", "value"}:
                raise ValueError(f"{SCHEDULE}.{index}: needs exactly t, name and value")
            if not isinstance(change["t"], (int, float)) or change["t"] < 0:
                raise ValueError(f"{SCHEDULE}.{index}.t: {change['t']!r} is not a sim time >= 0 s")
            timed.append((float(change["t"]), (index, change["name"], plain_value(change["value"]))))
        trial = copy.deepcopy(self._target)
        for _, (index, name, value) in StepSchedule(timed, self._rate_hz).pending:
            self._checked(f"{SCHEDULE}.{index}: ", trial, name, value)
        return [(t, (name, value)) for t, (_, name, value) in timed]

    def _checked(self, context: str, target, name: str, value) -> None:
        if name not in self.names:
            raise ValueError(f"{context}{name}: not a parameter {self._node.get_name()} changes in flight")
        try:
            self._apply(target, name, value)
        except ValueError as err:
            raise ValueError(f"{context}{err}") from None

    def _check(self, parameters: list[Parameter]) -> SetParametersResult:
        """rclpy's on-set callback: the live ones of ``parameters``, applied in order to a copy."""
        live = [p for p in parameters if p.name in self.names]
        if live and not self._scheduling:
            trial = copy.deepcopy(self._target)
            try:
                for parameter in live:
                    self._checked("", trial, parameter.name, plain_value(parameter.value))
            except ValueError as err:
                return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _accept(self, parameters: list[Parameter]) -> None:
        """rclpy's post-set callback: apply what :meth:`_check` accepted (the same calls on the
        real target as on its copy, so they succeed the same way)."""
        if self._scheduling:
            return
        for parameter in parameters:
            if parameter.name in self.names:
                value = plain_value(parameter.value)
                self._apply(self._target, parameter.name, value)
                self._announce.append((parameter.name, value))

    def before_step(self, stamp_ns: int) -> None:
        """Before the node computes the step stamped ``stamp_ns``: the scheduled changes due,
        then one event per change since the last step."""
        k = ros_io.step_of_stamp(stamp_ns, self._rate_hz)
        for name, value in self._schedule.due(k):
            self._apply(self._target, name, value)
            self._set_as_parameter(name, value)
            self._announce.append((name, value))
        for name, value in self._announce:
            self._node.event(topics.PARAMETER_EVENT, k / self._rate_hz, origin=self._origin, step=k,
                             name=name, value=value)
        self._announce.clear()

    def _set_as_parameter(self, name: str, value) -> None:
        """Show a scheduled change in ``ros2 param get`` (an integer for a float parameter
        as that float; a value of another type stays out of the parameter)."""
        declared = self._node.get_parameter(name).type_
        if declared == Parameter.Type.DOUBLE and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        self._scheduling = True
        try:
            result, = self._node.set_parameters([Parameter(name, value=value)])
        finally:
            self._scheduling = False
        if not result.successful:
            self._node.get_logger().warning(f"{name} = {value!r} acts but is not shown as the parameter: {result.reason}")
