"""Run a phase as the ROS 2 graph: sim, wnn_id, awpid and the recorder as separate processes.

``run_graph(cfg, out_dir=..., seed=..., realtime=..., domain_id=...)`` is what
``python bringup.py --phase P`` calls (without ``--inprocess``):

1. reserves a ROS domain (``--domain-id`` or a free one, see ``domain``), localhost-only;
2. writes the resolved configuration (``config.yaml``) and one ``--params-file`` per node
   (``params/<node>.yaml``: each node's whole section, flattened, ``use_sim_time: true``);
3. starts the recorder, sim, wnn_id and awpid (``sys.executable -m <module>``; ``modules``
   swaps the module of sim, wnn_id or awpid for a user's own, see :func:`node_modules`); the
   sim starts the clock only when every endpoint of every node has matched (``ready`` events);
4. watches them: progress line (sim time, real-time factor); a node that exits early
   stops the graph (SIGINT -> SIGTERM -> SIGKILL by PID) and fails the run naming it with
   its last output; Ctrl-C stops everything the same way and still leaves a valid bag;
5. computes ``metrics.json`` from the recording alone (see :func:`recorded_flight`); a
   recording that lost steps fails the run (exit 1) naming the topics.

Exit codes of :class:`GraphResult`: 0 phase succeeded, 1 flight failed or a node failed,
2 configuration error, 130 interrupted (Ctrl-C / SIGINT / SIGTERM).
"""
from __future__ import annotations

import json
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tailsitter_sim import Simulator
from tailsitter_sim.ros import topics
from tailsitter_sim.ros.params import flatten, params_file_text

from .bag import METADATA_FILE, run_folder_problem
from ..analysis.bagread import BagError, flight_record, lost_messages, read_run
from ..flight.config import PhaseConfig
from .domain import graph_environment, reserve_domain
from ..flight.metrics import FlightRecord, compute_metrics, write_metrics
from .processes import SIGINT_TIMEOUT_S, NodeProcess, stop_all
from ..flight.flight import initial_command

MODULES = {
    topics.RECORDER: "tailsitter_bringup.graph.recorder",
    topics.SIM: "tailsitter_sim.node",
    topics.WNN_ID: "tailsitter_wnn_id.node",
    topics.AWPID: "tailsitter_awpid.node",
}
START_ORDER = (topics.RECORDER, topics.SIM, topics.WNN_ID, topics.AWPID)
REPLACEABLE = (topics.SIM, topics.WNN_ID, topics.AWPID)
"""Roles ``--node ROLE=MODULE`` may give a module of the user's own (docs/extending.md); the
recorder stays, since the run's metrics come from its recording."""
STARTUP_TIMEOUT_S = 60.0  # process start + discovery + matching, wall
POLL_S = 0.05
EXIT_OK, EXIT_FAILED, EXIT_CONFIG, EXIT_INTERRUPTED = 0, 1, 2, 130


def node_modules(replacements: dict[str, str] | None = None) -> dict[str, str]:
    """``MODULES`` with the roles of ``replacements`` ({role: module}) swapped for the given
    modules, each checked the way its node process will run it (``python -m MODULE``, from
    the current directory): ValueError naming the role or module when the role is not in
    REPLACEABLE or the module cannot be imported (bringup imports it once to check)."""
    modules = dict(MODULES)
    for role, module in (replacements or {}).items():
        if role not in REPLACEABLE:
            raise ValueError(f"--node {role}={module}: the role must be one of "
                             f"{', '.join(REPLACEABLE)}")
        problem = _import_problem(module)
        if problem:
            raise ValueError(f"--node {role}={module}: {problem}")
        modules[role] = module
    return modules


def _import_problem(module: str) -> str | None:
    """Why ``python -m module`` cannot run it (None: it can), importing it as that would."""
    import importlib
    import importlib.util
    import os
    sys.path.insert(0, os.getcwd())  # where ``python -m`` looks first
    try:
        spec = importlib.util.find_spec(module)
        if spec is None:
            return f"no module named {module!r}"
        if spec.submodule_search_locations is not None:  # a package runs its __main__
            if importlib.util.find_spec(f"{module}.__main__") is None:
                return f"{module} is a package without __main__; name the node's module"
        importlib.import_module(module)
    except Exception as exc:  # noqa: BLE001 - whatever the user's module raises, name it
        return f"cannot import {module}: {type(exc).__name__}: {exc}"
    finally:
        sys.path.remove(os.getcwd())
    return None


class GraphError(RuntimeError):
    """The graph could not run the phase (a node died, never matched, the bag is unusable)."""


@dataclass
class GraphResult:
    """A finished graph run. ``metrics`` is the metrics.json content (None if none could be
    computed), ``error`` says what went wrong when ``exit_code`` is not 0 or 1 by verdict."""

    exit_code: int
    out_dir: Path
    metrics: dict | None = None
    record: FlightRecord | None = None
    error: str | None = None
    sim_summary: dict = field(default_factory=dict)


def node_parameters(cfg: PhaseConfig, *, seed: int, realtime: bool, out_dir: Path,
                    u0: np.ndarray, lockstep_timeout_s: float,
                    realtime_priority: int = 0) -> dict[str, dict]:
    """``{node: {dotted parameter: value}}`` of every node for this phase."""
    vehicle = cfg.vehicle
    if Path(vehicle).exists():
        vehicle = str(Path(vehicle).resolve())
    common = {"use_sim_time": True, "graph_nodes": list(topics.GRAPH_NODES), "seed": seed,
              "initial_command": [float(v) for v in u0], "realtime": realtime}
    sim = {**common, "vehicle": vehicle, **flatten(cfg.sim, "sim"),
           "initial_x13": [float(v) for v in cfg.initial_state.x13()],
           "steps": int(round(cfg.duration_s * cfg.sim.rate_hz)),
           "lockstep_timeout_s": lockstep_timeout_s, "realtime_priority": realtime_priority}
    wnn = {**common, "rate_hz": cfg.sim.rate_hz, **flatten(cfg.identifiers, "identifiers"),
           **_schedule(cfg, topics.WNN_ID)}
    command_section = (flatten(cfg.controller, "controller") if cfg.controller is not None
                       else flatten(cfg.excitation, "excitation"))
    awpid = {**common, "rate_hz": cfg.sim.rate_hz, **command_section, **_schedule(cfg, topics.AWPID)}
    recorder = {"use_sim_time": True, "graph_nodes": list(topics.GRAPH_NODES),
                "output_dir": str(out_dir.resolve())}
    return {topics.SIM: sim, topics.WNN_ID: wnn, topics.AWPID: awpid, topics.RECORDER: recorder}


def _schedule(cfg: PhaseConfig, node: str) -> dict:
    """The node's own changes of the phase's parameter_schedule (``parameter_schedule.N.t``,
    ``.name``, ``.value``, in the phase's order), which it applies at the step boundaries."""
    own = [change.model_dump(exclude={"node"}) for change in cfg.parameter_schedule if change.node == node]
    return flatten(own, "parameter_schedule")


class _Progress:
    """Parses the sim's ``progress``/``result`` lines; prints one updating progress line."""

    def __init__(self, stream) -> None:
        self.stream = stream
        self.summary: dict = {}
        self.lock = threading.Lock()

    def on_line(self, node: str, line: str) -> None:
        if node != topics.SIM:
            return
        kind, _, body = line.partition(" ")
        if kind not in ("progress", "result"):
            return
        with self.lock:
            self.summary = json.loads(body)
            if self.stream is not None:
                s = self.summary
                self.stream.write(f"\r  t = {s['sim_time_s']:7.2f} s   "
                                  f"real-time factor {s['real_time_factor']:6.2f}   "
                                  f"late commands {s['late_commands']}   ")
                if kind == "result":
                    self.stream.write("\n")
                self.stream.flush()


def run_graph(cfg: PhaseConfig, *, out_dir: str | Path, seed: int = 0, realtime: bool = False,
              domain_id: int | None = None, lockstep_timeout_s: float = 10.0,
              progress_stream=sys.stderr, handle_signals: bool = True,
              stop: threading.Event | None = None, realtime_priority: int = 0,
              modules: dict[str, str] | None = None) -> GraphResult:
    """Fly ``cfg`` through the ROS graph; write the bag, ``metrics.json`` and the config.

    ``out_dir`` becomes the rosbag2 bag folder (it must not hold a recording yet); the node
    logs and ``logs/pids.json`` (node -> PID, domain) go to ``out_dir/logs``.
    ``handle_signals``: install SIGINT/SIGTERM handlers for a clean stop (main thread only).
    ``stop``: setting this event stops the run like Ctrl-C (for callers in another thread).
    ``realtime_priority``: with ``realtime``, the sim's SCHED_FIFO priority (0: normal).
    ``modules``: {role: module} of every node (:func:`node_modules`; default ``MODULES``).
    """
    out_dir = Path(out_dir)
    problem = run_folder_problem(out_dir)
    if problem:
        return GraphResult(EXIT_CONFIG, out_dir, error=f"--out {problem}")
    out_dir.mkdir(parents=True, exist_ok=True)
    u0 = initial_command(cfg, Simulator(cfg.vehicle, cfg.sim, seed))
    (out_dir / "config.yaml").write_text(cfg.resolved_yaml())
    params_dir = out_dir / "params"
    params_dir.mkdir(exist_ok=True)
    parameters = node_parameters(cfg, seed=seed, realtime=realtime, out_dir=out_dir, u0=u0,
                                 lockstep_timeout_s=lockstep_timeout_s,
                                 realtime_priority=realtime_priority)
    for name, flat in parameters.items():
        (params_dir / f"{name}.yaml").write_text(params_file_text({name: flat}))

    reservation = reserve_domain(domain_id)
    env = graph_environment(reservation.domain_id)
    progress = _Progress(progress_stream)
    interrupted = stop if stop is not None else threading.Event()
    previous = {}
    if handle_signals:
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous[signum] = signal.signal(signum, lambda *_: interrupted.set())
    processes: dict[str, NodeProcess] = {}
    wall_start = time.monotonic()
    error = None
    code = None  # until the graph ran: a failed start gets the short stop
    try:
        for name in START_ORDER:
            processes[name] = NodeProcess(
                name, (modules or MODULES)[name], ["--params-file", str(params_dir / f"{name}.yaml")],
                env=env, log_dir=out_dir / "logs", on_line=progress.on_line)
            # after each start (atomically), so that whoever must kill bringup finds every
            # node it started
            pids = out_dir / "logs" / "pids.json"
            pids.with_suffix(".tmp").write_text(json.dumps(
                {"domain_id": reservation.domain_id, **{n: p.pid for n, p in processes.items()}}))
            pids.with_suffix(".tmp").replace(pids)
        if progress_stream is not None:
            progress_stream.write(f"bringup: ROS_DOMAIN_ID {reservation.domain_id}, " + ", ".join(
                f"{n} (pid {p.pid})" for n, p in processes.items()) + "\n")
        code, error = _watch(processes, progress, interrupted)
    finally:
        _stop_graph(processes, graceful=code == EXIT_OK)
        reservation.release()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    wall = time.monotonic() - wall_start
    recorder = processes.get(topics.RECORDER)
    if recorder is not None and recorder.returncode not in (0, -signal.SIGINT):
        error = error or (f"recorder exited {recorder.returncode}; last output:\n"
                          f"{recorder.output_tail()}")
        code = EXIT_CONFIG if recorder.returncode == EXIT_CONFIG else EXIT_FAILED
        if not (out_dir / METADATA_FILE).exists():  # killed: never leave the folder unreadable
            error += "\n" + _recover_bag(out_dir)
    result = GraphResult(code, out_dir, error=error, sim_summary=progress.summary)
    if code == EXIT_OK or (code == EXIT_INTERRUPTED and (out_dir / METADATA_FILE).exists()):
        try:
            record = recorded_flight(out_dir, cfg.identifiers.drive)
        except GraphError as exc:
            if code == EXIT_INTERRUPTED:  # stopped before the recording held a whole step
                result.error = f"{error}; no metrics: {exc}"
            else:
                result.exit_code, result.error = EXIT_FAILED, str(exc)
            return result
        metrics = compute_metrics(record, cfg.criteria, cfg.phase, "ros", seed,
                                  progress.summary.get("wall_time_s", wall))
        metrics.update(realtime=realtime, domain_id=reservation.domain_id,
                       late_commands=progress.summary.get("late_commands", 0),
                       rejected_inputs=progress.summary.get("rejected_inputs", 0))
        if realtime:  # wall-clock pacing of the states as the sim published them
            metrics.update({k: v for k, v in progress.summary.items()
                            if k.startswith("state_period_")})
        write_metrics(metrics, out_dir)
        result.metrics, result.record = metrics, record
        if code == EXIT_OK and metrics["verdict"] != "success":
            result.exit_code = EXIT_FAILED
    return result


def _recover_bag(out_dir: Path) -> str:
    """Turn the chunks a killed recorder left into a valid bag (``recover``); what it did."""
    from .recover import RecoverError, recover
    try:
        counts = recover(out_dir)
    except RecoverError as exc:
        return f"no bag to recover: {exc}"
    return (f"recovered {sum(counts.values())} messages of the killed recorder into a valid bag "
            f"in {out_dir} (python -m tailsitter_bringup.graph.recover)")


def _stop_graph(processes: dict[str, NodeProcess], *, graceful: bool) -> None:
    """Stop the writers, then the recorder, so that it outlives every writer it lags behind.

    A SIGINTed node waits for its readers' acknowledgements before it destroys its
    publishers (``topics.FINISH_ACK_TIMEOUT_S``): a recorder that fell behind (stalled by
    load) gets the reliable repair of what it missed, which takes seconds, instead of losing
    it and every later sample with the writer. After a phase that ended normally the writers
    get that whole wait (``graceful``); on Ctrl-C or a failure, SIGINT_TIMEOUT_S, then SIGTERM
    (which ends the wait) keeps the stop within a few seconds.
    """
    writers = [p for n, p in processes.items() if n != topics.RECORDER]
    sigint_timeout_s = topics.FINISH_ACK_TIMEOUT_S + 1.0 if graceful else SIGINT_TIMEOUT_S
    stop_all(writers, sigint_timeout_s=sigint_timeout_s)
    stop_all([p for n, p in processes.items() if n == topics.RECORDER])


def _watch(processes: dict[str, NodeProcess], progress: _Progress,
           interrupted: threading.Event) -> tuple[int, str | None]:
    """Until the sim ends the phase: (exit code, error or None)."""
    start = time.monotonic()
    sim = processes[topics.SIM]
    while True:
        if interrupted.is_set():
            return EXIT_INTERRUPTED, "interrupted: the graph was stopped on request"
        for name, process in processes.items():
            if process.alive() or (name == topics.SIM and process.returncode == 0):
                continue
            code = EXIT_CONFIG if process.returncode == EXIT_CONFIG else EXIT_FAILED
            return code, (f"node {name} exited with code {process.returncode} during the run; "
                          f"its last output:\n{process.output_tail()}")
        if not sim.alive():  # the sim ended the phase
            return EXIT_OK, None
        if not progress.summary and time.monotonic() - start > STARTUP_TIMEOUT_S:
            waiting = [n for n, p in processes.items()
                       if not any(line.endswith(": ready") for line in p.last_lines)]
            return EXIT_FAILED, (f"the graph did not start within {STARTUP_TIMEOUT_S:.0f} s; "
                                 f"nodes not matched: {', '.join(waiting) or 'none'}")
        time.sleep(POLL_S)


def recorded_flight(run_dir: Path, drive: str) -> FlightRecord:
    """The run's ``FlightRecord`` from its recording alone (``bagread.flight_record``), for
    lockstep and real time alike; GraphError naming the topics if the recording lost steps
    (a silently shorter record would give metrics of part of the flight)."""
    try:
        run = read_run(run_dir, progress=False)
        lost = lost_messages(run)
        if not lost:
            return flight_record(run, identifier=drive)
    except BagError as exc:
        raise GraphError(f"{run_dir}: the recording cannot be read: {exc}") from None
    raise GraphError(f"{run_dir}: the recording lost steps, so no metrics: " + ", ".join(
        f"{topic} lacks {n}" for topic, n in lost.items()))


__all__ = ["GraphError", "GraphResult", "node_modules", "node_parameters", "recorded_flight",
           "run_graph"]
