"""The ``awpid`` node: adaptive wavelet PID from ``state/measured`` and ``wnn/sensitivity``.

``ros2 run tailsitter_awpid awpid --ros-args --params-file awpid.yaml``

For measured state k and the identifier's sensitivity for k it calls
``controller.step(t_k, x13_meas, sensitivity)`` and publishes ``actuators`` (u(k), stamped
with state k's stamp, which is what the sim waits for), ``reference`` and ``awpid/gains``.

``Float64MultiArray`` has no header, so states and sensitivities are paired first-in
first-out. That is exact in lockstep, where the sim publishes state k+1 only after u(k), so
at most one state and one sensitivity are ever in flight; in real time a dropped message
would shift the pairing, which the reliable QoS of the table prevents.
"""
from __future__ import annotations

import collections
import sys
from collections.abc import Callable
from typing import Protocol

import numpy as np

from tailsitter_sim import ros_io, topics


class ControllerCore(Protocol):
    def time_of(self, stamp_ns: int) -> float:
        """The controller time t_k (s) of a state stamp, exactly as the in-process runner."""

    def step(self, t: float, x13: np.ndarray, sensitivity: np.ndarray):
        """-> object with ``command`` (4,), ``reference`` (13,), ``gains`` (4, 3), ``events``."""


class AwpidNode(ros_io.GraphNode):
    def __init__(self, make_core: Callable[[ros_io.GraphNode], ControllerCore]) -> None:
        super().__init__(topics.AWPID)
        self.core = make_core(self)
        self._actuators = self.publisher(topics.ACTUATORS)
        self._reference = self.publisher(topics.REFERENCE)
        self._gains = self.publisher(topics.AWPID_GAINS)
        self.subscription(topics.STATE_MEASURED, self._on_state)
        self.subscription(topics.WNN_SENSITIVITY, self._on_sensitivity)
        self._states: collections.deque = collections.deque()
        self._sensitivities: collections.deque = collections.deque()
        self.start_ready_check()

    def _on_state(self, msg) -> None:
        self._states.append((ros_io.stamp_ns(msg.header.stamp), ros_io.x13_from_odometry(msg)))
        self._drain()

    def _on_sensitivity(self, msg) -> None:
        self._sensitivities.append(ros_io.array_from_multiarray(msg))
        self._drain()

    def _drain(self) -> None:
        while self._states and self._sensitivities:
            stamp, x13 = self._states.popleft()
            sensitivity = self._sensitivities.popleft()
            out = self.core.step(self.core.time_of(stamp), x13, sensitivity)
            self._actuators.publish(ros_io.actuators_message(out.command, stamp))
            self._reference.publish(ros_io.odometry_from_x13(out.reference, stamp))
            self._gains.publish(ros_io.multiarray(out.gains, ros_io.GAIN_AXES))
            for name in out.events:
                self.event(name, stamp)


def main(args: list[str] | None = None) -> int:
    return ros_io.run(lambda: AwpidNode(controller_core), args)


if __name__ == "__main__":
    sys.exit(main())
