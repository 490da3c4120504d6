"""The ``sim`` node: owns time, publishes the plant's state, applies the actuator commands.

``ros2 run tailsitter_sim sim --ros-args --params-file sim.yaml``

Per step k (stamp t_k = k * dt, integer ns): ``/clock``, ``state`` (true x13),
``state/measured`` (``measured_x13()``, seeded noise), ``euler`` and ``imu``, all stamped t_k.

- Lockstep (default): waits for the ``actuators`` message whose header.stamp is t_k, applies
  it over [t_k, t_k+1) and publishes step k+1. No answer within ``lockstep_timeout_s`` of wall
  time -> a ``lockstep_timeout`` event, a message naming the stamp, exit 1 (never a hang).
- Real time (``realtime: true``): steps on a wall-clock timer every dt, holding the latest
  valid command (zero-order hold); a step whose command for the previous stamp has not
  arrived by its tick counts as late.

Non-finite commands are rejected (counted, a ``rejected_input`` event) and the flight goes on
with the valid answer or the held command. The clock starts only when every endpoint of
every node in ``graph_nodes`` has matched (each node's ``ready`` event). Progress lines
``progress {json}`` and a final ``result {json}`` go to stdout for bringup.
"""
from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from typing import Protocol

import numpy as np
from rclpy.clock import Clock, ClockType

from . import ros_io, topics
from .frames import QUATERNION, RATES

PROGRESS_PERIOD_S = 1.0
ACK_TIMEOUT_S = 2.0


class SimCore(Protocol):
    """What the node needs from the plant side (``tailsitter_sim.Simulator`` or a stand-in)."""

    dt_ns: int  # step period, ns
    steps: int  # steps in the phase
    initial_command: np.ndarray

    def true_x13(self) -> np.ndarray: ...
    def measured_x13(self) -> np.ndarray: ...
    def euler(self) -> np.ndarray: ...
    def specific_force(self) -> np.ndarray: ...
    def step(self, command: np.ndarray) -> tuple[str, ...]:
        """Advance one period holding ``command``; names of events (crash, touchdown)."""
    def stop_reason(self) -> str | None:
        """Why the phase must end now (e.g. "crash"), or None to go on."""


class SimNode(ros_io.GraphNode):
    def __init__(self, make_core: Callable[[ros_io.GraphNode], SimCore]) -> None:
        super().__init__(topics.SIM)
        self.core = make_core(self)
        self.realtime = bool(self.param("realtime", False))
        self.lockstep_timeout_s = float(self.param("lockstep_timeout_s", 10.0))
        self._pub = {name: self.publisher(name) for name in
                     (topics.CLOCK, topics.STATE, topics.STATE_MEASURED, topics.EULER, topics.IMU)}
        self.subscription(topics.ACTUATORS, self._on_actuators)
        self.subscription(topics.EVENTS, self._on_event)
        self._ready_nodes: set[str] = set()
        self.k = 0
        self.t_ns = 0
        self.started = False
        self.awaiting_since: float | None = None
        self.held_command = np.array(self.core.initial_command, dtype=np.float64)
        self.answered_stamp: int | None = None  # stamp of the latest valid command
        self.late_commands = 0
        self.rejected_inputs = 0
        self.events_seen: list[str] = []
        self.wall_start = 0.0
        self._last_progress = 0.0
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.05, self._watch, clock=self._steady)
        self.start_ready_check()

    # --- start: all nodes matched -----------------------------------------------------------
    def _on_event(self, msg) -> None:
        event = ros_io.parse_event(msg)
        if event.get("kind") == "ready":
            self._ready_nodes.add(event.get("node"))
            self._maybe_start()

    def on_ready(self) -> None:
        self._maybe_start()

    def _maybe_start(self) -> None:
        if self.started or not self.ready or not set(self.graph_nodes) <= self._ready_nodes:
            return
        self.started = True
        self.wall_start = time.monotonic()
        self._last_progress = self.wall_start
        self.event("phase_start", 0, realtime=self.realtime, steps=self.core.steps)
        self._publish_step()
        if self.realtime:
            self.create_timer(self.core.dt_ns / ros_io.NS_PER_S, self._tick, clock=self._steady)

    # --- one step ---------------------------------------------------------------------------
    def _publish_step(self) -> None:
        t_ns = self.t_ns = self.k * self.core.dt_ns
        x_true = self.core.true_x13()
        x_meas = self.core.measured_x13()
        self._pub[topics.CLOCK].publish(ros_io.clock_message(t_ns))
        self._pub[topics.STATE].publish(ros_io.odometry_from_x13(x_true, t_ns))
        self._pub[topics.STATE_MEASURED].publish(ros_io.odometry_from_x13(x_meas, t_ns))
        self._pub[topics.EULER].publish(ros_io.euler_message(self.core.euler(), t_ns))
        self._pub[topics.IMU].publish(ros_io.imu_message(
            x_true[QUATERNION], x_meas[RATES], self.core.specific_force(), t_ns))
        self.awaiting_since = time.monotonic()

    def _advance(self, command: np.ndarray) -> None:
        """Apply ``command`` over [t_k, t_k+1); publish step k+1 or end the phase."""
        for name in self.core.step(command):
            self.events_seen.append(name)
            self.event(name, self.t_ns)
        self.k += 1
        reason = "duration" if self.k >= self.core.steps else self.core.stop_reason()
        if reason is not None:
            self._end_phase(reason)
        else:
            self._publish_step()

    def _on_actuators(self, msg) -> None:
        if not self.started or self.finished.done():
            return
        stamp = ros_io.stamp_ns(msg.header.stamp)
        try:
            command = ros_io.command_from_actuators(msg)
        except ValueError as exc:
            return self._reject(stamp, str(exc))
        if not np.all(np.isfinite(command)):
            return self._reject(stamp, f"non-finite command {command.tolist()}")
        if self.realtime:
            self.held_command, self.answered_stamp = command, stamp
        elif stamp == self.t_ns:
            self.awaiting_since = None
            self._advance(command)

    def _reject(self, stamp: int, why: str) -> None:
        self.rejected_inputs += 1
        self.event("rejected_input", stamp, topic=topics.ACTUATORS, reason=why,
                   count=self.rejected_inputs)
        self.get_logger().warning(f"rejected actuator command stamped {stamp} ns: {why}")

    def _tick(self) -> None:
        """Real-time step: ZOH of the latest valid command, late if it does not answer t_k."""
        if self.finished.done():
            return
        if self.answered_stamp != self.t_ns:
            self.late_commands += 1
        self._advance(self.held_command)

    # --- watchdog, progress, end ------------------------------------------------------------
    def _watch(self) -> None:
        now = time.monotonic()
        if not self.started or self.finished.done():
            return
        if now - self._last_progress >= PROGRESS_PERIOD_S:
            self._last_progress = now
            print("progress " + json.dumps(self._summary()), flush=True)
        if (not self.realtime and self.awaiting_since is not None
                and now - self.awaiting_since > self.lockstep_timeout_s):
            self.event("lockstep_timeout", self.t_ns, waited_s=self.lockstep_timeout_s)
            print(f"sim: lockstep timeout: no actuator command stamped {self.t_ns} ns "
                  f"(t = {self.t_ns / ros_io.NS_PER_S:.3f} s) within {self.lockstep_timeout_s} s",
                  file=sys.stderr, flush=True)
            self._finish_run(1, "lockstep_timeout")

    def _summary(self) -> dict:
        wall = max(time.monotonic() - self.wall_start, 1e-9)
        sim_time = self.k * self.core.dt_ns / ros_io.NS_PER_S
        return {"steps": self.k, "sim_time_s": sim_time, "wall_time_s": wall,
                "real_time_factor": sim_time / wall, "late_commands": self.late_commands,
                "rejected_inputs": self.rejected_inputs}

    def _end_phase(self, reason: str) -> None:
        self._finish_run(0, reason)

    def _finish_run(self, code: int, reason: str) -> None:
        summary = {**self._summary(), "reason": reason, "events": self.events_seen}
        self.event("phase_end", self.t_ns, **summary)
        for pub in [*self._pub.values(), self._events]:
            pub.wait_for_all_acked(ros_io.duration(ACK_TIMEOUT_S))
        print("result " + json.dumps(summary), flush=True)
        self.end(code)


def main(args: list[str] | None = None) -> int:
    return ros_io.run(lambda: SimNode(simulator_core), args)


if __name__ == "__main__":
    sys.exit(main())
