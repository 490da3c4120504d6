"""The ``sim`` node: owns time, publishes the plant's state, applies the actuator commands.

``ros2 run tailsitter_sim sim --ros-args --params-file sim.yaml``

Per step k (stamp t_k = k * dt, integer ns): ``/clock``, ``state`` (true x13),
``state/measured`` (``measured_x13()``, seeded noise), ``air_data`` (true [Va alpha beta]),
``air_data/measured`` (``measured_air_data()``), ``euler`` and ``imu``, all stamped t_k.
The plant's events (liftoff, touchdown, crash, fault) go to ``events`` with ``origin: plant`` and
the step k they happened in.

- Lockstep (default): waits for the ``actuators`` message whose header.stamp is t_k, applies
  it over [t_k, t_k+1) and publishes step k+1. No answer within ``lockstep_timeout_s`` of wall
  time -> a ``lockstep_timeout`` event, a message naming the stamp, exit 1 (never a hang).
- Real time (``realtime: true``): steps on a wall-clock timer every dt, holding the latest
  valid command (zero-order hold); a step whose command for the previous stamp has not
  arrived by its tick counts as late. ``realtime_priority`` > 0 runs the sim process under
  SCHED_FIFO at that priority (1..99; needs the permission to) so that its ticks do not wait
  for other processes' time slices; 0 (default) keeps normal scheduling. The result line
  has the wall-clock period between published states (median, p99, max in ms).

Non-finite commands are rejected (counted, a ``rejected_input`` event) and the flight goes on
with the valid answer or the held command. The clock starts only when every endpoint of
every node in ``graph_nodes`` has matched (each node's ``ready`` event). At the end the sim
publishes ``phase_end`` and, when ``wnn_id`` is in the graph, waits up to ACK_TIMEOUT_S for
its ``identifier_counters`` answer, so the recording holds the identifiers' counters before
bringup stops the nodes. Progress lines ``progress {json}`` and a final ``result {json}`` go
to stdout for bringup.
"""
from __future__ import annotations

import copy
import json
import os
import sys
import time
from collections.abc import Callable
from typing import Protocol

import numpy as np

from .ros import io as ros_io, topics
from .frames import QUATERNION, euler_from_quaternion

PROGRESS_PERIOD_S = 1.0
ACK_TIMEOUT_S = 2.0


class SimCore(Protocol):
    """What the node needs from the plant side (:class:`SimulatorCore` or a stand-in)."""

    period_s: float  # step period (1 / rate), s
    steps: int  # steps in the phase
    initial_command: np.ndarray

    def true_x13(self) -> np.ndarray: ...
    def measured_x13(self) -> np.ndarray: ...
    def euler(self) -> np.ndarray: ...
    def air_data(self) -> np.ndarray:
        """True [Va alpha beta] (m/s, rad, rad) relative to wind and gusts."""
    def measured_air_data(self) -> np.ndarray:
        """[Va alpha beta] as the air-data sensor reads it (seeded noise)."""
    def imu(self) -> tuple[np.ndarray, np.ndarray]:
        """(gyro rad/s, specific force m/s^2) in base_link_frd."""
    def step(self, command: np.ndarray) -> list[tuple[float, str, str]]:
        """Advance one period holding ``command``; events as (t s, kind, detail)."""
    def stop_reason(self) -> str | None:
        """Why the phase must end now (e.g. "crash"), or None to go on."""
    def warm_up(self) -> None:
        """Run once on a copy (first-call compilation), leaving the core untouched."""


class SimulatorCore:
    """:class:`tailsitter_sim.Simulator` configured from the sim node's parameters.

    Parameters: ``vehicle`` (name or path), the whole ``sim.*`` section (SimConfig),
    ``initial_x13`` (13), ``initial_command`` (4, the resolved u(-1)), ``steps``, ``seed``.
    """

    def __init__(self, node: ros_io.GraphNode) -> None:
        from .ros.params import declare_section
        from .simulator import SimConfig, Simulator
        config = declare_section(node, "sim", SimConfig)
        self.sim = Simulator(node.param("vehicle", "vbat"), config, int(node.param("seed", 0)))
        self.rate_hz = config.rate_hz
        self.period_s = 1.0 / config.rate_hz
        self.steps = int(node.required_param("steps"))
        self.initial_command = np.array(node.required_param("initial_command"), dtype=np.float64)
        self.sim.reset(np.array(node.required_param("initial_x13"), dtype=np.float64),
                       self.initial_command)

    def stamp_ns(self, k: int) -> int:
        return ros_io.stamp_of_step(k, self.rate_hz)

    def true_x13(self) -> np.ndarray:
        return self.sim.x13

    def measured_x13(self) -> np.ndarray:
        return self.sim.measured_x13()

    def euler(self) -> np.ndarray:
        return euler_from_quaternion(self.sim.x13[QUATERNION])

    def imu(self) -> tuple[np.ndarray, np.ndarray]:
        return self.sim.imu()

    def air_data(self) -> np.ndarray:
        return self.sim.air_data()

    def measured_air_data(self) -> np.ndarray:
        return self.sim.measured_air_data()

    def step(self, command: np.ndarray) -> list[tuple[float, str, str]]:
        return [(ev.t, ev.kind, ev.detail) for ev in self.sim.step(command)]

    def stop_reason(self) -> str | None:
        return "crash" if self.sim.crashed else None

    def warm_up(self) -> None:
        copy.deepcopy(self.sim).step(self.initial_command)


class SimNode(ros_io.GraphNode):
    def __init__(self, make_core: Callable[[ros_io.GraphNode], SimCore]) -> None:
        super().__init__(topics.SIM)
        self.core = make_core(self)
        self.core.warm_up()  # before "ready": no first-step compile delay in real time
        self.realtime = bool(self.param("realtime", False))
        priority = int(self.param("realtime_priority", 0))
        if self.realtime and priority > 0:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        self.lockstep_timeout_s = float(self.param("lockstep_timeout_s", 10.0))
        self._pub = {name: self.publisher(name) for name in
                     (topics.CLOCK, topics.STATE, topics.STATE_MEASURED, topics.EULER, topics.IMU,
                      topics.AIR_DATA, topics.AIR_DATA_MEASURED)}
        self.subscription(topics.ACTUATORS, self._on_actuators, raw=True)
        self.subscription(topics.EVENTS, self._on_event)
        self._ready_nodes: set[str] = set()
        self._ending: dict | None = None  # the summary, once phase_end is out
        self._ending_since = 0.0
        self._exit_code = 0
        self.k = 0
        self.t_ns = 0
        self.started = False
        self.awaiting_since: float | None = None
        self.held_command = np.array(self.core.initial_command, dtype=np.float64)
        self.answered_stamp: int | None = None  # stamp of the latest valid command
        self.late_commands = 0
        self.events_seen: list[str] = []
        self._published_at: list[float] = []  # wall time of each state, s
        self.wall_start = 0.0
        self._last_progress = 0.0
        self._steady = ros_io.steady_clock()
        self.create_timer(0.05, self._watch, clock=self._steady)
        self.declare_read_only()  # nothing of the sim changes in flight
        self.start_ready_check()

    # --- start: all nodes matched -----------------------------------------------------------
    def _on_event(self, msg) -> None:
        event = ros_io.parse_event(msg)
        if event.get("kind") == "ready":
            self._ready_nodes.add(event.get("node"))
            self._maybe_start()
        elif event.get("kind") == topics.IDENTIFIER_COUNTERS_EVENT and self._ending is not None:
            self._exit()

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
            self.create_timer(self.core.period_s, self._tick, clock=self._steady)

    # --- one step ---------------------------------------------------------------------------
    def _publish_step(self) -> None:
        """Publish step k: the measured air data and state first (the measured state starts
        the identifier and the controller, and the controller pairs both by stamp), then what
        only observers (recorder, ros2 CLI) read."""
        t_ns = self.t_ns = self.core.stamp_ns(self.k)
        self._published_at.append(time.monotonic())
        x_meas = self.core.measured_x13()
        pub = self._pub
        pub[topics.AIR_DATA_MEASURED].publish(ros_io.air_data_cdr(self.core.measured_air_data(), t_ns))
        pub[topics.STATE_MEASURED].publish(ros_io.odometry_cdr(x_meas, t_ns))
        self.awaiting_since = time.monotonic()
        pub[topics.CLOCK].publish(ros_io.clock_cdr(t_ns))
        pub[topics.STATE].publish(ros_io.odometry_cdr(self.core.true_x13(), t_ns))
        pub[topics.EULER].publish(ros_io.euler_cdr(self.core.euler(), t_ns))
        gyro, specific_force = self.core.imu()
        pub[topics.IMU].publish(ros_io.imu_cdr(x_meas[QUATERNION], gyro, specific_force, t_ns))
        pub[topics.AIR_DATA].publish(ros_io.air_data_cdr(self.core.air_data(), t_ns))

    def _advance(self, command: np.ndarray) -> None:
        """Apply ``command`` over [t_k, t_k+1); publish step k+1 or end the phase."""
        for t_s, kind, detail in self.core.step(command):
            self.events_seen.append(kind)
            self.event(kind, t_s, detail=detail, origin=topics.PLANT_ORIGIN, step=self.k)
        self.k += 1
        reason = "duration" if self.k >= self.core.steps else self.core.stop_reason()
        if reason is not None:
            self._finish_run(0, reason)
        else:
            self._publish_step()

    def _on_actuators(self, cdr: bytes) -> None:
        if not self.started or self._ending is not None:
            return
        stamp, command = self.accepted_command(cdr)
        if command is None:
            return
        if self.realtime:
            self.held_command, self.answered_stamp = command, stamp
        elif stamp == self.t_ns:
            self.awaiting_since = None
            self._advance(command)

    def _tick(self) -> None:
        """Real-time step: ZOH of the latest valid command, late if it does not answer t_k."""
        if self._ending is not None:
            return
        if self.answered_stamp != self.t_ns:
            self.late_commands += 1
        self._advance(self.held_command)

    # --- watchdog, progress, end ------------------------------------------------------------
    def _watch(self) -> None:
        now = time.monotonic()
        if not self.started or self.finished.done():
            return
        if self._ending is not None:
            if now - self._ending_since > ACK_TIMEOUT_S:
                print(f"sim: no {topics.IDENTIFIER_COUNTERS_EVENT} event from {topics.WNN_ID} "
                      f"within {ACK_TIMEOUT_S} s of phase_end", file=sys.stderr, flush=True)
                self._exit()
            return
        if now - self._last_progress >= PROGRESS_PERIOD_S:
            self._last_progress = now
            print("progress " + json.dumps(self._summary()), flush=True)
        if (not self.realtime and self.awaiting_since is not None
                and now - self.awaiting_since > self.lockstep_timeout_s):
            self.event("lockstep_timeout", self._t_s(), waited_s=self.lockstep_timeout_s)
            print(f"sim: lockstep timeout: no actuator command stamped {self.t_ns} ns "
                  f"(t = {self.t_ns / ros_io.NS_PER_S:.3f} s) within {self.lockstep_timeout_s} s",
                  file=sys.stderr, flush=True)
            self._finish_run(1, "lockstep_timeout")

    def _t_s(self) -> float:
        return self.k * self.core.period_s

    def _summary(self) -> dict:
        wall = max(time.monotonic() - self.wall_start, 1e-9)
        sim_time = self._t_s()
        return {"steps": self.k, "sim_time_s": sim_time, "wall_time_s": wall,
                "real_time_factor": sim_time / wall, "late_commands": self.late_commands,
                "rejected_inputs": self.rejected_inputs}

    def _state_period_ms(self) -> dict:
        periods = np.diff(self._published_at) * 1e3
        if len(periods) == 0:
            return {}
        return {"state_period_median_ms": float(np.median(periods)),
                "state_period_p99_ms": float(np.percentile(periods, 99)),
                "state_period_max_ms": float(periods.max())}

    def _finish_run(self, code: int, reason: str) -> None:
        """Publish phase_end; exit once wnn_id has answered with its counters (or at once)."""
        self.awaiting_since = None
        summary = {**self._summary(), **self._state_period_ms(), "reason": reason,
                   "events": self.events_seen}
        self.event("phase_end", self._t_s(), **summary)
        self._ending, self._ending_since, self._exit_code = summary, time.monotonic(), code
        if topics.WNN_ID not in self.graph_nodes:
            self._exit()

    def _exit(self) -> None:
        if self.finished.done():
            return
        print("result " + json.dumps(self._ending), flush=True)
        self.end(self._exit_code)


def main(args: list[str] | None = None) -> int:
    return ros_io.run(lambda: SimNode(SimulatorCore), args)


if __name__ == "__main__":
    sys.exit(main())
