"""The example's ROS node: the fixed-gain PID in the awpid node's place.

``python bringup.py --phase cruise --node awpid=examples.fixed_pid_controller.node``

bringup runs it as ``python -m examples.fixed_pid_controller.node --ros-args --params-file
RUN/params/awpid.yaml`` (from the repository's root), like the shipped node. What it does is
the contract of docs/extending.md:

- node name ``awpid``; every endpoint of that row of the topic table, with the table's QoS:
  ``GraphNode`` creates the row's publishers (``wind/estimate`` too, which this controller
  and ``air_data/estimate``, which this controller never publishes), the node its
  subscriptions (``GraphNode.subscription``); it subscribes ``wnn/sensitivity`` and ``imu``
  although it ignores them, because the start waits until every endpoint has matched;
- a ``ready`` event once they have (``GraphNode.start_ready_check``);
- for each measured state k and the measured air data of the same stamp: ``actuators``
  stamped with state k's stamp (what the lockstep sim waits for), then ``reference`` and
  ``awpid/gains`` with the same stamp, which the recording and the metrics need every step;
- t_k = ``step_time(stamp)`` = k / rate_hz, exactly the in-process loop's time.

Parameters (from the phase, through the params file): ``rate_hz``, ``initial_command`` (4),
``controller.guidance.kind`` (``cruise`` or ``cruise_tecs``), ``.airspeed_mps``, ``.theta_trim_rad``; the gains
come from ``fixed_pid.yaml``. A missing or bad one exits 2 naming it.
"""
from __future__ import annotations

import sys

import numpy as np

from tailsitter_sim.ros import io as ros_io, topics

from .controller import FixedPidController, load_config

NO_SENSITIVITY = np.zeros((12, 4))  # this controller does not use the identifier


class FixedPidNode(ros_io.GraphNode):
    def __init__(self) -> None:
        super().__init__(topics.AWPID)
        self.rate_hz = float(self.required_param("rate_hz"))
        kind = self.required_param("controller.guidance.kind")
        if kind not in ("cruise", "cruise_tecs"):  # the straight-and-level kinds
            raise ValueError(f"parameter controller.guidance.kind: the fixed PID example flies "
                             f"cruise phases, not {kind!r}")
        self.controller = FixedPidController(
            load_config(), float(self.required_param("controller.guidance.airspeed_mps")),
            float(self.required_param("controller.guidance.theta_trim_rad")),
            np.array(self.required_param("initial_command"), dtype=np.float64), 1.0 / self.rate_hz)
        self._states: dict[int, np.ndarray] = {}  # stamp ns -> measured x13
        self._air_data: dict[int, np.ndarray] = {}  # stamp ns -> measured [Va alpha beta]
        self.subscription(topics.STATE_MEASURED, self._on_state, raw=True)
        self.subscription(topics.AIR_DATA_MEASURED, self._on_air_data, raw=True)
        self.subscription(topics.WNN_SENSITIVITY, lambda _cdr: None, raw=True)
        self.subscription(topics.IMU, lambda _cdr: None, raw=True)
        self.start_ready_check()

    def _on_state(self, cdr: bytes) -> None:
        stamped = self.decoded(topics.STATE_MEASURED, ros_io.x13_from_odometry_cdr, cdr)
        if stamped is not None:
            self._states[stamped[0]] = stamped[1]
            self._answer(stamped[0])

    def _on_air_data(self, cdr: bytes) -> None:
        stamped = self.decoded(topics.AIR_DATA_MEASURED, ros_io.values_from_vector3_stamped_cdr, cdr)
        if stamped is not None:
            self._air_data[stamped[0]] = stamped[1]
            self._answer(stamped[0])

    def _answer(self, stamp: int) -> None:
        """Answer state ``stamp`` once its measured state and air data are both in."""
        if stamp not in self._states or stamp not in self._air_data:
            return
        x13, air_data = self._states.pop(stamp), self._air_data.pop(stamp)
        out = self.controller.step(ros_io.step_time(stamp, self.rate_hz), x13, NO_SENSITIVITY,
                                   air_data)
        self.publish(topics.ACTUATORS, out.command, stamp)  # each as the topic table lays it out
        self.publish(topics.REFERENCE, out.reference, stamp)
        self.publish(topics.AWPID_GAINS, out.gains, stamp)


def main(args: list[str] | None = None) -> int:
    return ros_io.run(FixedPidNode, args)


if __name__ == "__main__":
    sys.exit(main())
