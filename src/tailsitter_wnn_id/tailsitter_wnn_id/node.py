"""The ``wnn_id`` node: the online identifier between ``state/measured`` and the controller.

``ros2 run tailsitter_wnn_id wnn_id --ros-args --params-file wnn_id.yaml``

For each measured state y(k) it calls ``update(u_prev, y12(k))`` of every identifier of the
phase (``identifiers.run``) and publishes, for the *drive* identifier (``identifiers.drive``,
the one whose sensitivity the controller uses), ``wnn/sensitivity`` (12 x 4, rows = outputs,
cols = inputs), ``wnn/estimate`` (y_hat(k) as Odometry, stamped t_k) and ``wnn/error`` (12);
and for every identifier ``identifiers/<name>/estimate`` (y_hat(k), 12 float64, exact).
``u_prev`` is u(k-1), the ``actuators`` command stamped with the previous state's stamp;
before the first command it is the phase's ``initial_command``.

An identifier's first guard trip is a ``divergence:<name>`` event (``origin: identifier``,
the step k). When the sim publishes ``phase_end``, wnn_id answers with an
``identifier_counters`` event (every identifier's updates, guard trips, rejected inputs).

- Lockstep (default): state k waits until u(k-1) has arrived (states and commands come from
  different publishers and may arrive in either order), so the pairing is exact.
- ``realtime: true``: the latest valid command is used, as the plant holds it.

Non-finite commands are rejected (a ``rejected_input`` event), never fed to the network.
"""
from __future__ import annotations

import collections
import copy
import sys
from collections.abc import Callable
from typing import Protocol

import numpy as np

from tailsitter_sim.ros import io as ros_io, topics
from tailsitter_sim.ros.live import LiveParameters
from tailsitter_sim.frames import state12_from_x13, x13_from_state12


class IdentifierCore(Protocol):
    initial_command: np.ndarray
    drive: str  # the identifier whose outputs go to wnn/*
    live_target: object | None  # the IdentifierBank the live parameters act on; None: nothing

    def update(self, u_prev: np.ndarray, y12: np.ndarray) -> dict:
        """-> {name: object with ``y_hat`` (12,), ``error`` (12,), ``sensitivity`` (12, 4)}."""

    def counters(self) -> dict[str, dict[str, int]]:
        """{name: {updates, guard_trips, rejected_inputs}}."""

    def new_events(self) -> list[str]:
        """Events since the last call (e.g. ``divergence:wnn``)."""

    def warm_up(self) -> None:
        """Run once on a copy (first-call compilation), leaving the core untouched."""


class IdentifiersCore:
    """Every identifier of the phase, as the in-process runner runs them; ``drive`` answers.

    Parameters: ``identifiers.drive`` and the whole ``identifiers.run.<name>.*`` section of
    each identifier (WNNConfig / RLSConfig), ``initial_command`` (4), ``seed``.
    """

    def __init__(self, node: ros_io.GraphNode) -> None:
        from tailsitter_sim.ros.params import declare_section

        from .factory import CONFIG_MODELS, IdentifierBank
        seed = int(node.param("seed", 0))
        self.drive = node.required_param("identifiers.drive")
        names = sorted({key.split(".")[0] for key in node.get_parameters_by_prefix("identifiers.run")})
        unknown = [n for n in names if n not in CONFIG_MODELS]
        if unknown or self.drive not in names:
            raise ValueError(f"identifiers.run: {names} must name known identifiers "
                             f"{sorted(CONFIG_MODELS)} and include drive {self.drive!r}")
        self.bank = self.live_target = IdentifierBank(
            {name: declare_section(node, f"identifiers.run.{name}", CONFIG_MODELS[name]) for name in names},
            seed)
        self.initial_command = np.array(node.required_param("initial_command"), dtype=np.float64)
        self.update, self.counters, self.new_events = self.bank.update, self.bank.counters, self.bank.new_events

    def warm_up(self) -> None:
        copy.deepcopy(self.bank).update(self.initial_command, np.zeros(12))


class WnnIdNode(ros_io.GraphNode):
    def __init__(self, make_core: Callable[[ros_io.GraphNode], IdentifierCore]) -> None:
        super().__init__(topics.WNN_ID)
        self.core = make_core(self)
        self.core.warm_up()  # before "ready": no first-step compile delay in real time
        self.realtime = bool(self.param("realtime", False))
        self.rate_hz = float(self.required_param("rate_hz"))
        # every kind's topic (the table is static); the phase's identifiers publish on theirs
        self._estimates = {name: self.publisher(topics.identifier_estimate(name))
                           for name in topics.IDENTIFIER_NAMES}
        self._estimate = self.publisher(topics.WNN_ESTIMATE)
        self._sensitivity = self.publisher(topics.WNN_SENSITIVITY)
        self._error = self.publisher(topics.WNN_ERROR)
        self.subscription(topics.STATE_MEASURED, self._on_state, raw=True)
        self.subscription(topics.ACTUATORS, self._on_actuators, raw=True)
        self.subscription(topics.EVENTS, self._on_event)
        self._states: collections.deque = collections.deque()
        self._commands: dict[int, np.ndarray] = {}
        self._previous_stamp: int | None = None  # stamp of the last state answered
        self._latest_command = np.array(self.core.initial_command, dtype=np.float64)
        from . import live
        target = self.core.live_target
        self.live = LiveParameters(self, target, live.live_names(target) if target is not None else (),
                                   live.apply, topics.IDENTIFIER_ORIGIN, self.rate_hz)
        self.start_ready_check()

    def _on_actuators(self, cdr: bytes) -> None:
        stamp, command = self.accepted_command(cdr)
        if command is None:
            return
        self._latest_command = command
        if not self.realtime:
            self._commands.setdefault(stamp, command)
            self._drain()

    def _on_event(self, msg) -> None:
        event = ros_io.parse_event(msg)
        if event.get("kind") == "phase_end" and event.get("node") == topics.SIM:
            self.event(topics.IDENTIFIER_COUNTERS_EVENT, event.get("t"),
                       counters=self.core.counters())

    def _on_state(self, cdr: bytes) -> None:
        state = self.decoded(topics.STATE_MEASURED, ros_io.x13_from_odometry_cdr, cdr)
        if state is not None:
            self._states.append(state)
            self._drain()

    def _drain(self) -> None:
        """Answer every queued state whose u(k-1) is known."""
        while self._states:
            stamp, x13 = self._states[0]
            if self.realtime or self._previous_stamp is None:
                u_prev = self._latest_command
            elif self._previous_stamp in self._commands:
                u_prev = self._commands.pop(self._previous_stamp)
            else:
                return  # u(k-1) still in flight
            self._states.popleft()
            self._previous_stamp = stamp
            self._answer(stamp, u_prev, x13)

    def _answer(self, stamp: int, u_prev: np.ndarray, x13: np.ndarray) -> None:
        """Sensitivity first (the controller waits for it), then what observers read."""
        self.live.before_step(stamp)
        outputs = self.core.update(u_prev, state12_from_x13(x13))
        out = outputs[self.core.drive]
        self._sensitivity.publish(ros_io.multiarray_cdr(out.sensitivity, ros_io.SENSITIVITY_AXES))
        self._estimate.publish(ros_io.odometry_cdr(x13_from_state12(out.y_hat), stamp))
        self._error.publish(ros_io.multiarray_cdr(out.error, ros_io.ERROR_AXES))
        for name, output in outputs.items():
            self._estimates[name].publish(ros_io.multiarray_cdr(output.y_hat, ros_io.ERROR_AXES))
        for kind in self.core.new_events():
            self.event(kind, ros_io.step_time(stamp, self.rate_hz), origin=topics.IDENTIFIER_ORIGIN,
                       step=ros_io.step_of_stamp(stamp, self.rate_hz))


def main(args: list[str] | None = None) -> int:
    return ros_io.run(lambda: WnnIdNode(IdentifiersCore), args)


if __name__ == "__main__":
    sys.exit(main())
