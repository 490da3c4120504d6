"""Benchmarks of the ROS graph (not tests): transport ceiling, full graph, real-time jitter.

- ``bare_ring(steps)``: the real ``sim``, ``wnn_id`` and ``awpid`` nodes (same topics, types,
  QoS, handshake and stepping code) with null cores that return constant arrays, so a step
  costs only the messages: the transport ceiling of the lockstep ring.
- ``full_graph_cpu(phase)``: ``orchestrator.run_graph`` of the phase in lockstep, recorder
  on: steps/s and each node process's CPU per step while it steps (their sum bounds the steps
  per second the machine's cores allow however the work is spread).
- ``flight_nodes_cpu(phase)``: the same phase flown by ``sim``, ``wnn_id`` and ``awpid``
  alone (their real cores and parameters, no recorder, so no bag and no metrics): the
  difference to ``full_graph_cpu`` is what recording every topic costs.
- ``realtime_state_period(duration_s, probe=...)``: a ``--realtime`` run watched from another
  node: percentiles of the wall-clock period between ``state`` messages and the late commands;
  with ``probe``, while a probe participant (``probe.py``, its own process) joins, lists the
  graph, takes the state for a second and leaves, every 2 s (what a user inspecting the graph
  with the ros2 CLI does).

Rates are steps per wall second between the first and the last step (start-up excluded).
``python -m tailsitter_bringup.bench`` prints bare ring, full graph and their ratio; alone:
``python -m tailsitter_bringup.graph.graph_bench [--steps N] [--executor events|single]
[--realtime [--duration S] [--probe] [--priority N]]`` (``--realtime`` skips the ring with
``--probe``).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tailsitter_sim.ros import topics
from tailsitter_sim.ros.io import NS_PER_S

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
    wind_ned: np.ndarray
    air_data: np.ndarray
    events: tuple = ()


_CONSTANT = _Output(np.zeros(12), np.zeros(12), np.zeros((12, 4)), np.zeros(4), _HOVER_X13,
                    np.ones((4, 3)), _ZERO3, _ZERO3)


class NullCore:
    """Plant, identifier and controller that do nothing (every node of the ring uses it)."""

    period_s = DT_NS / NS_PER_S
    rate_hz = NS_PER_S / DT_NS
    initial_command = np.zeros(4)
    drive = "wnn"
    live_target = None  # no live parameters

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

    def air_data(self):
        return _ZERO3

    measured_air_data = air_data

    def step(self, command):
        return []

    def stop_reason(self):
        return None

    def warm_up(self):
        pass

    def update(self, u_prev, y12):
        return {self.drive: _CONSTANT}

    def counters(self):
        return {self.drive: {}}

    def new_events(self):
        return []

    def time_of(self, stamp_ns: int) -> float:
        return stamp_ns / NS_PER_S

    def step_controller(self, t, x13, sensitivity, air_data, specific_force):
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


def bare_ring(steps: int = 3000, *, executor: str = "events", timeout_s: float = 120.0,
              log_dir: Path | None = None) -> float:
    """Steps per second of the bare ring (three processes on a fresh domain); the nodes' logs
    go to ``log_dir`` (default: a new temporary folder, kept for a look after a failure)."""
    reservation = reserve_domain()
    env = graph_environment(reservation.domain_id)
    env["TAILSITTER_EXECUTOR"] = executor
    log_dir = log_dir if log_dir is not None else Path(tempfile.mkdtemp(prefix="tailsitter-ring-"))
    graph = f"graph_nodes:=[{','.join(RING)}]"
    rate = f"rate_hz:={NS_PER_S / DT_NS}"
    processes = []
    try:
        for role in RING:
            processes.append(NodeProcess(
                role, "tailsitter_bringup.graph.graph_bench", ["-p", graph, "-p", f"steps:={steps}",
                                                         "-p", rate, "-p", "use_sim_time:=true"],
                env=env, log_dir=log_dir, args=["--role", role]))
        if not processes[0].wait(timeout_s):
            raise RuntimeError(f"bare ring: sim did not finish {steps} steps in {timeout_s} s")
        summary = result_of(processes[0])
    finally:
        stop_all(processes)
        reservation.release()
    if summary.get("reason") != "duration":  # a node of the ring failed: no rate to report
        raise RuntimeError(f"bare ring: the sim stopped after {summary['steps']} of {steps} steps "
                           f"({summary.get('reason')}); the nodes' logs are in {log_dir}")
    return summary["steps"] / summary["wall_time_s"]


@contextlib.contextmanager
def _environment(env: dict[str, str]):
    """``os.environ`` is ``env`` inside the block (rcl and Fast DDS read their settings from
    it when a participant is created), the caller's again after it."""
    saved = dict(os.environ)
    os.environ.clear()
    os.environ.update(env)
    try:
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)


PROBE_PERIOD_S, PROBE_SUBSCRIBE_S, PROBE_TIMEOUT_S = 2.0, 1.0, 5.0
PROBE_SPAN_S = 5.0  # the probe process's start, a try's discovery, subscription and leaving (wall s)


def _probe_loop(domain_id: int, started, done, flight_s: float, results: list[dict]) -> None:
    """From the first state on: one probe process (``probe.py``, the caller's environment,
    LOCALHOST discovery unless it names a range) whose fresh participants join every
    PROBE_PERIOD_S while they can finish within the ``flight_s`` of the flight; their JSON
    results. One process, so that what is measured is the participants coming and going,
    not the start of a Python interpreter every 2 s (docs/ros.md, "Real time under
    inspection", has both). ``done`` (the run ended) stops it."""
    import subprocess
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    tries = int((flight_s - PROBE_SPAN_S) // PROBE_PERIOD_S) + 1
    while not started.wait(0.05):
        if done.is_set():
            return
    probe = subprocess.Popen(
        [sys.executable, "-m", "tailsitter_bringup.graph.probe", "--domain-id", str(domain_id),
         "--tries", str(tries), "--period", str(PROBE_PERIOD_S), "--subscribe",
         str(PROBE_SUBSCRIBE_S), "--timeout", str(PROBE_TIMEOUT_S)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    while probe.poll() is None and not done.wait(0.1):
        pass
    if probe.poll() is None:  # the run ended first: its last tries are of no use
        probe.kill()
    out, _ = probe.communicate()
    results.extend(json.loads(line) for line in out.splitlines())


def realtime_state_period(duration_s: float = 30.0, phase: str = "cruise",
                          priority: int = 0, probe: bool = False) -> dict:
    """Wall-clock period (ms) between ``state`` messages during a ``--realtime`` run, at a
    separate observer node (median, p99, max) and as the sim published them (``sim_*``),
    the late commands the sim counted and the steps. ``priority``: the sim's SCHED_FIFO
    priority. ``probe``: probes join and leave every PROBE_PERIOD_S meanwhile (their results
    under ``probes``)."""
    import threading
    import time

    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from tailsitter_sim.ros.io import message_type, qos_profile

    from ..flight.config import load_phase
    from .orchestrator import run_graph
    cfg = load_phase(phase, overrides={"duration_s": duration_s})
    reservation = reserve_domain()
    arrivals: list[float] = []
    first_state = threading.Event()

    def on_state(_msg) -> None:
        arrivals.append(time.perf_counter())
        first_state.set()

    context = rclpy.Context()
    with _environment(graph_environment(reservation.domain_id)):  # a participant like the nodes
        rclpy.init(context=context, domain_id=reservation.domain_id)
        node = rclpy.create_node("state_period_observer", context=context)
    node.create_subscription(message_type(topics.STATE), topics.STATE, on_state,
                             qos_profile(topics.topic(topics.STATE).qos))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    done = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(0.05) for _ in iter(done.is_set, True)])
    spinner.start()
    probes: list[dict] = []
    prober = threading.Thread(target=_probe_loop, args=(reservation.domain_id, first_state,
                                                        done, duration_s, probes))
    if probe:
        prober.start()
    try:
        with tempfile.TemporaryDirectory(prefix="tailsitter-rt-") as tmp:
            result = run_graph(cfg, out_dir=Path(tmp) / "run", seed=0, realtime=True,
                               domain_id=reservation.domain_id, progress_stream=None,
                               handle_signals=False, realtime_priority=priority)
    finally:
        done.set()
        spinner.join()
        if probe:
            prober.join()
        executor.shutdown()
        node.destroy_node()
        context.shutdown()
        reservation.release()
    if result.metrics is None:
        raise RuntimeError(f"real-time run failed: {result.error}")
    periods = np.diff(arrivals) * 1e3
    sim = result.sim_summary
    return {"samples": len(periods), "median_ms": float(np.median(periods)),
            "p99_ms": float(np.percentile(periods, 99)), "max_ms": float(periods.max()),
            "sim_median_ms": sim["state_period_median_ms"], "sim_p99_ms": sim["state_period_p99_ms"],
            "sim_max_ms": sim["state_period_max_ms"], "late_commands": sim["late_commands"],
            "steps": sim["steps"], "probes": probes}


def print_realtime(p: dict, priority: int) -> None:
    """The real-time lines: state period at the observer and as published, late commands,
    and with probes how many saw the whole graph within 1 s and took states."""
    late_percent = 100.0 * p["late_commands"] / max(p["steps"], 1)
    print(f"realtime state period (SCHED_FIFO priority {priority or 'off'}):\n"
          f"  at an observer node: median {p['median_ms']:.2f} ms, p99 {p['p99_ms']:.2f} ms, "
          f"max {p['max_ms']:.2f} ms over {p['samples']} periods\n"
          f"  as the sim published: median {p['sim_median_ms']:.2f} ms, "
          f"p99 {p['sim_p99_ms']:.2f} ms, max {p['sim_max_ms']:.2f} ms\n"
          f"  late commands: {p['late_commands']} of {p['steps']} steps ({late_percent:.2f} %)")
    if p["probes"]:
        seen = sorted(r["seen_s"] for r in p["probes"] if r["seen_s"] is not None)
        print(f"  probes: {len(p['probes'])}, saw the whole graph within 1 s: "
              f"{sum(1 for s in seen if s <= 1.0)}, at all: {len(seen)} "
              f"(slowest {max(seen) if seen else float('nan'):.2f} s), took states: "
              f"{sum(1 for r in p['probes'] if r['states'] > 0)}")


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a live process (Linux ``/proc/<pid>/stat``), 0 if gone."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
    except (FileNotFoundError, ProcessLookupError):
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _cpu_per_step(samples: list[tuple[int, dict[str, float]]]) -> dict[str, float]:
    """CPU s per step of each process between the first and the last (steps, {node: CPU s})
    sample."""
    if len(samples) < 2 or samples[-1][0] == samples[0][0]:
        raise RuntimeError("run too short for two progress lines")
    (steps0, cpu0), (steps1, cpu1) = samples[0], samples[-1]
    return {node: (cpu1[node] - cpu0[node]) / (steps1 - steps0) for node in cpu0}


def flight_nodes_cpu(phase: str = "cruise",
                     timeout_s: float = 300.0) -> tuple[float, dict[str, float]]:
    """(steps/s, {node: CPU s per step}) of a lockstep run of ``phase`` by
    ``sim``, ``wnn_id`` and ``awpid`` alone, sampled at the sim's progress lines."""
    from tailsitter_sim import Simulator
    from tailsitter_sim.ros.params import params_file_text

    from ..flight.config import load_phase
    from .orchestrator import MODULES, node_parameters
    from ..flight.flight import initial_command
    cfg = load_phase(phase)
    u0 = initial_command(cfg, Simulator(cfg.vehicle, cfg.sim, 0))
    processes: list[NodeProcess] = []
    samples: list[tuple[int, dict[str, float]]] = []

    def on_line(node: str, line: str) -> None:
        if node == topics.SIM and line.startswith("progress "):
            samples.append((json.loads(line[len("progress "):])["steps"],
                            {p.name: _cpu_s(p.pid) for p in processes}))

    reservation = reserve_domain()
    env = graph_environment(reservation.domain_id)
    with tempfile.TemporaryDirectory(prefix="tailsitter-flight-") as tmp:
        folder = Path(tmp)
        parameters = node_parameters(cfg, seed=0, realtime=False, out_dir=folder, u0=u0,
                                     lockstep_timeout_s=10.0)
        try:
            for role in RING:
                params_file = folder / f"{role}.yaml"
                params_file.write_text(params_file_text(
                    {role: {**parameters[role], "graph_nodes": list(RING)}}))
                processes.append(NodeProcess(
                    role, MODULES[role], ["--params-file", str(params_file)], env=env,
                    log_dir=folder / "logs", on_line=on_line))
            finished = processes[0].wait(timeout_s)
        finally:
            stop_all(processes)  # also reads the sim's output to its end
            reservation.release()
    if not finished:
        raise RuntimeError(f"flight nodes: sim did not finish {phase} in {timeout_s} s")
    summary = result_of(processes[0])
    return summary["steps"] / summary["wall_time_s"], _cpu_per_step(samples)


def full_graph_cpu(phase: str = "cruise") -> tuple[int, float, dict[str, float]]:
    """(steps, steps/s, {node: CPU s per step}) of a lockstep run of
    ``phase``, recorder on. The CPU is sampled at the sim's first and last progress lines
    (once a second), so start-up (imports, compilation, discovery) and shutdown are left out."""
    import threading
    import time

    from ..flight.config import load_phase
    from .orchestrator import run_graph
    cfg = load_phase(phase)
    with tempfile.TemporaryDirectory(prefix="tailsitter-graph-") as tmp:
        out_dir = Path(tmp) / "run"
        result, stop = {}, threading.Event()
        runner = threading.Thread(target=lambda: result.update(run=run_graph(
            cfg, out_dir=out_dir, seed=0, progress_stream=None, handle_signals=False,
            stop=stop)))
        runner.start()
        samples, pids, seen = [], {}, 0
        try:
            while runner.is_alive():
                time.sleep(0.02)
                pids_file = out_dir / "logs" / "pids.json"
                if len(pids) < len(topics.GRAPH_NODES) and pids_file.exists():
                    pids = {k: v for k, v in json.loads(pids_file.read_text()).items()
                            if k != "domain_id"}
                log = out_dir / "logs" / "sim.log"
                lines = log.read_text().splitlines() if pids and log.exists() else []
                progress = [line for line in lines if line.startswith("progress ")]
                if len(progress) > seen:
                    seen = len(progress)
                    steps = json.loads(progress[-1][len("progress "):])["steps"]
                    samples.append((steps, {node: _cpu_s(pid) for node, pid in pids.items()}))
        finally:  # Ctrl-C: stop the graph before its folder goes
            stop.set()  # harmless once the run has ended
            runner.join()
    run = result["run"]
    if run.metrics is None:
        raise RuntimeError(f"full graph run failed: {run.error}")
    summary = run.sim_summary
    return summary["steps"], summary["steps"] / summary["wall_time_s"], _cpu_per_step(samples)


def _split(cpu: dict[str, float]) -> str:
    """"2889 us (sim 740, ...)": the sum and each process's share, us per step."""
    parts = ", ".join(f"{node} {1e6 * s:.0f}" for node, s in cpu.items())
    return f"{1e6 * sum(cpu.values()):.0f} us ({parts})"


def print_comparison(phase: str = "cruise") -> None:
    """The bench's graph section; its last three lines are the figures of issue 5."""
    ring = bare_ring()
    flight, flight_cpu = flight_nodes_cpu(phase)
    steps, full, graph_cpu = full_graph_cpu(phase)
    cores = len(os.sched_getaffinity(0))
    cpu_per_step = sum(graph_cpu.values())
    print(f"flight nodes alone (sim, wnn_id, awpid; no recorder): {flight:.0f} steps/s, "
          f"cpu per step {_split(flight_cpu)}")
    print(f"full lockstep {phase} with recorder: {steps} steps")
    print(f"cpu per step, four node processes: {_split(graph_cpu)} -> "
          f"at most {cores / cpu_per_step:.0f} steps/s on {cores} cores")
    print(f"bare ring: {ring:.0f} steps/s")
    print(f"full graph: {full:.0f} steps/s")
    print(f"ratio: {full / ring:.2f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--role", choices=RING, help=argparse.SUPPRESS)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--executor", choices=("events", "single"), default="events")
    parser.add_argument("--realtime", action="store_true",
                        help="also the state period of a --realtime cruise")
    parser.add_argument("--duration", type=float, default=30.0, metavar="S",
                        help="with --realtime: the cruise's duration (default 30 s)")
    parser.add_argument("--probe", action="store_true",
                        help="with --realtime: a probe joins, lists the graph, takes the state "
                             "for 1 s and leaves, every 2 s (the ring is skipped)")
    parser.add_argument("--priority", type=int, default=0,
                        help="with --realtime: the sim's SCHED_FIFO priority (0: normal)")
    args, ros_args = parser.parse_known_args(argv)
    if args.role:
        from tailsitter_sim.ros.io import run
        return run(lambda: _ring_node(args.role), ros_args)
    if args.probe and not args.realtime:
        parser.error("--probe needs --realtime")
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    if not args.probe:
        print(f"bare ring ({args.executor} executor): "
              f"{bare_ring(args.steps, executor=args.executor):.0f} steps/s")
    if args.realtime:
        print_realtime(realtime_state_period(args.duration, priority=args.priority,
                                             probe=args.probe), args.priority)
    print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
