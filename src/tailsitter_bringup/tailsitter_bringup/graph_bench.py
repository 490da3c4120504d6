"""Transport ceiling of the lockstep graph: the bare three-process ring.

The real ``sim``, ``wnn_id`` and ``awpid`` nodes (same topics, types, QoS, handshake and
stepping code) with null cores that return constant arrays, so a step costs only the
messages. ``bare_ring(steps)`` returns steps per second of wall time between the first and
the last step (start-up excluded). ``tailsitter_bringup.bench`` prints it beside the full
graph; run alone: ``python -m tailsitter_bringup.graph_bench [--steps N] [--executor E]``.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tailsitter_sim import topics
from tailsitter_sim.ros_io import NS_PER_S

from .domain import graph_environment, reserve_domain
from .processes import NodeProcess, stop_all

RING = (topics.SIM, topics.WNN_ID, topics.AWPID)
DT_NS = 10_000_000
_ZERO3 = np.zeros(3)
_HOVER_X13 = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class _Output:
    y_hat: np.ndarray
    error: np.ndarray
    sensitivity: np.ndarray
    command: np.ndarray
    reference: np.ndarray
    gains: np.ndarray
    events: tuple = ()


_CONSTANT = _Output(np.zeros(12), np.zeros(12), np.zeros((12, 4)), np.zeros(4), _HOVER_X13,
                    np.ones((4, 3)))


class NullCore:
    """Plant, identifier and controller that do nothing (every node of the ring uses it)."""

    period_s = DT_NS / NS_PER_S
    initial_command = np.zeros(4)

    def __init__(self, node) -> None:
        self.steps = int(node.param("steps", 1000))

    def stamp_ns(self, k: int) -> int:
        return k * DT_NS

    def true_x13(self):
        return _HOVER_X13

    measured_x13 = true_x13

    def euler(self):
        return _ZERO3

    def imu(self):
        return _ZERO3, _ZERO3

    def step(self, command):
        return []

    def stop_reason(self):
        return None

    def update(self, u_prev, y12):
        return _CONSTANT

    def new_events(self):
        return []

    def time_of(self, stamp_ns: int) -> float:
        return stamp_ns / NS_PER_S

    def step_controller(self, t, x13, sensitivity):
        return _CONSTANT


class _ControllerView(NullCore):
    step = NullCore.step_controller


def _ring_node(role: str):
    if role == topics.SIM:
        from tailsitter_sim.node import SimNode
        return SimNode(NullCore)
    if role == topics.WNN_ID:
        from tailsitter_wnn_id.node import WnnIdNode
        return WnnIdNode(NullCore)
    from tailsitter_awpid.node import AwpidNode
    return AwpidNode(_ControllerView)


def result_of(process: NodeProcess) -> dict:
    """The sim's final ``result {json}`` line."""
    for line in reversed(process.last_lines):
        if line.startswith("result "):
            return json.loads(line[len("result "):])
    raise RuntimeError(f"{process.name} exited {process.returncode} without a result:\n"
                       f"{process.output_tail()}")


def bare_ring(steps: int = 3000, *, executor: str = "events", timeout_s: float = 120.0) -> float:
    """Steps per second of the bare ring (three processes on a fresh domain)."""
    reservation = reserve_domain()
    env = graph_environment(reservation.domain_id)
    env["TAILSITTER_EXECUTOR"] = executor
    log_dir = Path(tempfile.mkdtemp(prefix="tailsitter-ring-"))
    graph = f"graph_nodes:=[{','.join(RING)}]"
    processes = []
    try:
        for role in RING:
            processes.append(NodeProcess(
                role, "tailsitter_bringup.graph_bench", ["-p", graph, "-p", f"steps:={steps}",
                                                         "-p", "use_sim_time:=true"],
                env=env, log_dir=log_dir, args=["--role", role]))
        if not processes[0].wait(timeout_s):
            raise RuntimeError(f"bare ring: sim did not finish {steps} steps in {timeout_s} s")
        summary = result_of(processes[0])
    finally:
        stop_all(processes)
        reservation.release()
    return summary["steps"] / summary["wall_time_s"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--role", choices=RING, help=argparse.SUPPRESS)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--executor", choices=("events", "single"), default="events")
    args, ros_args = parser.parse_known_args(argv)
    if args.role:
        from tailsitter_sim.ros_io import run
        return run(lambda: _ring_node(args.role), ros_args)
    print(f"bare ring ({args.executor} executor): {bare_ring(args.steps, executor=args.executor):.0f} steps/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
