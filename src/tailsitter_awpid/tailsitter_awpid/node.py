"""The ``awpid`` node: adaptive wavelet PID from ``state/measured``, ``air_data/measured``,
``imu`` and ``wnn/sensitivity``.

``ros2 run tailsitter_awpid awpid --ros-args --params-file awpid.yaml``

For measured state k, the measured air data and the IMU's specific force stamped like it and
the identifier's sensitivity for k it calls ``controller.step(t_k, x13_meas, sensitivity,
air_data, specific_force)`` and publishes ``actuators`` (u(k), stamped with state k's stamp,
which is what the sim waits for), ``reference``, ``awpid/gains``, ``wind/estimate`` and
``air_data/estimate`` (stamped like state k); controller events go to ``events`` with
``origin: controller`` and the step k. A mission's command source names the mode each step
flew in (``mode``); each change is published on ``mode`` (std_msgs/String, transient local,
depth 1: a late subscriber gets the current mode).

Air data and IMU are paired with their state by stamp (the sim publishes the air data just
before the state and the IMU just after it; any may arrive first). ``Float64MultiArray`` has no header, so states and sensitivities are paired
first-in first-out. That is exact in lockstep, where the sim publishes state k+1 only after
u(k), so at most one state and one sensitivity are ever in flight; in real time a dropped
message would shift the pairing, which the reliable QoS of the table prevents.
"""
from __future__ import annotations

import collections
import copy
import sys
from collections.abc import Callable
from typing import Protocol

import numpy as np
from std_msgs.msg import String

from tailsitter_sim.ros import io as ros_io, topics
from tailsitter_sim.ros.live import LiveParameters
from tailsitter_sim.signals import SENSITIVITY_AXES


class ControllerCore(Protocol):
    rate_hz: float  # the sim's step rate
    live_target: object | None  # what the live parameters act on (live.apply); None: nothing

    def time_of(self, stamp_ns: int) -> float:
        """The controller time t_k (s) of a state stamp, exactly as the in-process runner."""

    def step(self, t: float, x13: np.ndarray, sensitivity: np.ndarray, air_data: np.ndarray,
             specific_force: np.ndarray):
        """``air_data``: measured [Va alpha beta]; ``specific_force``: the IMU's (3,); -> object with ``command`` (4,), ``reference`` (13,) and ``gains`` (4, 3) (both
        None in open loop), ``events`` (names) and, from a mission, ``mode`` (the mode's name)."""

    def warm_up(self) -> None:
        """Run once on a copy (first-call compilation), leaving the core untouched."""


class PhaseCommandCore:
    """The phase's command source (command.make_command_source): the AWPID ``Controller``
    (``controller.*`` section), or in the identification phase the open-loop excitation
    around u(-1) (``excitation.*``).

    Parameters: one of those sections, ``rate_hz`` (the sim's, for t_k), ``initial_command``
    (4, the resolved u(-1)), ``seed``.
    """

    def __init__(self, node: ros_io.GraphNode) -> None:
        from tailsitter_sim.ros.params import declare_section
        from tailsitter_wnn_id.excitation import ExcitationConfig

        from .command import make_command_source
        from .config import ControllerConfig
        self.rate_hz = float(node.required_param("rate_hz"))
        seed = int(node.param("seed", 0))
        initial_command = np.array(node.required_param("initial_command"), dtype=np.float64)
        controller = excitation = None
        if node.get_parameters_by_prefix("controller"):
            controller = declare_section(node, "controller", ControllerConfig)
        elif node.get_parameters_by_prefix("excitation"):
            excitation = declare_section(node, "excitation", ExcitationConfig)
        else:
            raise ValueError("parameters: neither a controller.* nor an excitation.* section")
        self.source = self.live_target = make_command_source(controller, excitation, initial_command, seed)

    def time_of(self, stamp_ns: int) -> float:
        return ros_io.step_time(stamp_ns, self.rate_hz)

    def warm_up(self) -> None:
        level = np.array([0.0] * 6 + [1.0, 0.0, 0.0, 0.0] + [0.0] * 3)  # at rest, level
        source = copy.deepcopy(self.source)
        for k in range(2):  # the air-data estimator's compiled update runs from the second step
            source.step(0.01 * k, level, np.zeros((12, 4)), np.array([7.2, 0.0, 0.0]), np.array([0.0, 0.0, -9.81]))

    def step(self, t: float, x13: np.ndarray, sensitivity: np.ndarray, air_data: np.ndarray,
             specific_force: np.ndarray):
        return self.source.step(t, x13, sensitivity, air_data, specific_force)


def _sensitivity_from_cdr(cdr: bytes) -> np.ndarray:
    return ros_io.array_from_multiarray_cdr(cdr, SENSITIVITY_AXES)


class AwpidNode(ros_io.GraphNode):
    def __init__(self, make_core: Callable[[ros_io.GraphNode], ControllerCore]) -> None:
        super().__init__(topics.AWPID)
        self.core = make_core(self)
        self.core.warm_up()  # before "ready": no first-step compile delay in real time
        self._mode_published: str | None = None
        self.subscription(topics.STATE_MEASURED, self._on_state, raw=True)
        self.subscription(topics.WNN_SENSITIVITY, self._on_sensitivity, raw=True)
        self.subscription(topics.AIR_DATA_MEASURED, self._on_air_data, raw=True)
        self.subscription(topics.IMU, self._on_imu, raw=True)
        self._states: collections.deque = collections.deque()
        self._sensitivities: collections.deque = collections.deque()
        self._air_data: dict[int, np.ndarray] = {}  # stamp ns -> measured [Va alpha beta]
        self._specific_force: dict[int, np.ndarray] = {}  # stamp ns -> the IMU's specific force
        from . import live
        target = self.core.live_target
        self.live = LiveParameters(self, target, live.live_names(target), live.apply,
                                   topics.CONTROLLER_ORIGIN, self.core.rate_hz)
        self.start_ready_check()

    def _on_state(self, cdr: bytes) -> None:
        state = self.decoded(topics.STATE_MEASURED, ros_io.x13_from_odometry_cdr, cdr)
        if state is not None:
            self._states.append(state)
            self._drain()

    def _on_sensitivity(self, cdr: bytes) -> None:
        sensitivity = self.decoded(topics.WNN_SENSITIVITY, _sensitivity_from_cdr, cdr)
        if sensitivity is not None:
            self._sensitivities.append(sensitivity)
            self._drain()

    def _on_air_data(self, cdr: bytes) -> None:
        stamped = self.decoded(topics.AIR_DATA_MEASURED, ros_io.values_from_vector3_stamped_cdr, cdr)
        if stamped is not None:
            self._air_data[stamped[0]] = stamped[1]
            self._drain()

    def _on_imu(self, cdr: bytes) -> None:
        stamped = self.decoded(topics.IMU, ros_io.specific_force_from_imu_cdr, cdr)
        if stamped is not None:
            self._specific_force[stamped[0]] = stamped[1]
            self._drain()

    def _drain(self) -> None:
        while (self._states and self._sensitivities and self._states[0][0] in self._air_data
               and self._states[0][0] in self._specific_force):
            stamp, x13 = self._states.popleft()
            sensitivity = self._sensitivities.popleft()
            air_data = self._air_data.pop(stamp)
            specific_force = self._specific_force.pop(stamp)
            t = self.core.time_of(stamp)
            self.live.before_step(stamp)
            out = self.core.step(t, x13, sensitivity, air_data, specific_force)
            self.publish(topics.ACTUATORS, out.command, stamp)
            if out.reference is not None:  # observers only: after the command
                self.publish(topics.REFERENCE, out.reference, stamp)
                self.publish(topics.AWPID_GAINS, out.gains, stamp)
                self.publish(topics.WIND_ESTIMATE, out.wind_ned, stamp)
                self.publish(topics.AIR_DATA_ESTIMATE, out.air_data, stamp)
            for name in out.events:
                self.event(name, t, origin=topics.CONTROLLER_ORIGIN,
                           step=ros_io.step_of_stamp(stamp, self.core.rate_hz))
            mode = getattr(out, "mode", None)  # only a mission names its modes
            if mode is not None and mode != self._mode_published:
                self.publish(topics.MODE, mode, stamp)
                self._mode_published = mode


def main(args: list[str] | None = None) -> int:
    return ros_io.run(lambda: AwpidNode(PhaseCommandCore), args)


if __name__ == "__main__":
    sys.exit(main())
