"""Run a phase as the ROS 2 graph: sim, wnn_id, awpid and the recorder as separate processes.

``run_graph(cfg, out_dir=..., seed=..., realtime=..., domain_id=...)`` is what
``python bringup.py --phase P`` calls (without ``--inprocess``):

1. reserves a ROS domain (``--domain-id`` or a free one, see ``domain``), localhost-only;
2. writes the resolved configuration (``config.yaml``) and one ``--params-file`` per node
   (``params/<node>.yaml``: each node's whole section, flattened, ``use_sim_time: true``);
3. starts the recorder, sim, wnn_id and awpid (``sys.executable -m <module>``); the sim
   starts the clock only when every endpoint of every node has matched (``ready`` events);
4. watches them: progress line (sim time, real-time factor); a node that exits early
   stops the graph (SIGINT -> SIGTERM -> SIGKILL by PID) and fails the run naming it with
   its last output; Ctrl-C stops everything the same way and still leaves a valid bag;
5. computes ``metrics.json`` from the recording (see :func:`flight_record_from_bag`).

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

from tailsitter_awpid.node import CONTROLLER_ORIGIN
from tailsitter_sim import Simulator, topics
from tailsitter_sim.frames import state12_from_x13
from tailsitter_sim.ros_io import stamp_of_step
from tailsitter_sim.ros_params import flatten, params_file_text
from tailsitter_wnn_id.factory import make_identifier

from .bag import METADATA_FILE
from .bagread import flight_record, read_run
from .config import PhaseConfig
from .domain import graph_environment, reserve_domain
from .metrics import FlightRecord, compute_metrics, write_metrics
from .processes import NodeProcess, stop_all
from .runner import initial_command

MODULES = {
    topics.RECORDER: "tailsitter_bringup.recorder",
    topics.SIM: "tailsitter_sim.node",
    topics.WNN_ID: "tailsitter_wnn_id.node",
    topics.AWPID: "tailsitter_awpid.node",
}
START_ORDER = (topics.RECORDER, topics.SIM, topics.WNN_ID, topics.AWPID)
STOP_ORDER = (topics.SIM, topics.AWPID, topics.WNN_ID, topics.RECORDER)
STARTUP_TIMEOUT_S = 60.0  # process start + discovery + matching, wall
POLL_S = 0.05
EXIT_OK, EXIT_FAILED, EXIT_CONFIG, EXIT_INTERRUPTED = 0, 1, 2, 130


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
    wnn = {**common, **flatten(cfg.identifiers, "identifiers")}
    command_section = (flatten(cfg.controller, "controller") if cfg.controller is not None
                       else flatten(cfg.excitation, "excitation"))
    awpid = {**common, "rate_hz": cfg.sim.rate_hz, **command_section}
    recorder = {"use_sim_time": True, "graph_nodes": list(topics.GRAPH_NODES),
                "output_dir": str(out_dir.resolve())}
    return {topics.SIM: sim, topics.WNN_ID: wnn, topics.AWPID: awpid, topics.RECORDER: recorder}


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
              stop: threading.Event | None = None, realtime_priority: int = 0) -> GraphResult:
    """Fly ``cfg`` through the ROS graph; write the bag, ``metrics.json`` and the config.

    ``out_dir`` becomes the rosbag2 bag folder (it must not hold a recording yet); the node
    logs and ``logs/pids.json`` (node -> PID, domain) go to ``out_dir/logs``.
    ``handle_signals``: install SIGINT/SIGTERM handlers for a clean stop (main thread only).
    ``stop``: setting this event stops the run like Ctrl-C (for callers in another thread).
    ``realtime_priority``: with ``realtime``, the sim's SCHED_FIFO priority (0: normal).
    """
    out_dir = Path(out_dir)
    if (out_dir / METADATA_FILE).exists() or any(out_dir.glob("*.mcap")):
        return GraphResult(EXIT_CONFIG, out_dir, error=f"--out {out_dir}: already holds a "
                           "recording; choose a new folder")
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
    code = EXIT_OK
    try:
        for name in START_ORDER:
            processes[name] = NodeProcess(
                name, MODULES[name], ["--params-file", str(params_dir / f"{name}.yaml")],
                env=env, log_dir=out_dir / "logs", on_line=progress.on_line)
        (out_dir / "logs" / "pids.json").write_text(json.dumps(
            {"domain_id": reservation.domain_id, **{n: p.pid for n, p in processes.items()}}))
        if progress_stream is not None:
            progress_stream.write(f"bringup: ROS_DOMAIN_ID {reservation.domain_id}, " + ", ".join(
                f"{n} (pid {p.pid})" for n, p in processes.items()) + "\n")
        code, error = _watch(processes, progress, interrupted)
    finally:
        stop_all([processes[n] for n in STOP_ORDER if n in processes])
        reservation.release()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    wall = time.monotonic() - wall_start
    recorder = processes.get(topics.RECORDER)
    if recorder is not None and recorder.returncode not in (0, -signal.SIGINT):
        error = error or (f"recorder exited {recorder.returncode}; last output:\n"
                          f"{recorder.output_tail()}")
        code = EXIT_FAILED
    result = GraphResult(code, out_dir, error=error, sim_summary=progress.summary)
    if code == EXIT_OK or (code == EXIT_INTERRUPTED and (out_dir / METADATA_FILE).exists()):
        try:
            record = (realtime_flight_record(out_dir, cfg.identifiers.drive) if realtime
                      else flight_record_from_bag(out_dir, cfg, seed))
        except GraphError as exc:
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


def flight_record_from_bag(run_dir: Path, cfg: PhaseConfig, seed: int) -> FlightRecord:
    """The run's ``FlightRecord``, from the bag, verified against a replay of the plant.

    States, measured states, commands, references and gains are the recorded float64 values
    (exact). What is not on the wire is recovered by replaying the deterministic cores with
    the recorded commands: the true airspeed (wind and seeded gusts), the sim's events and
    every identifier's y_hat. The replay must reproduce each recorded state and the driving
    identifier's recorded error bit for bit, else GraphError names the first step that
    differs; so the metrics are those of the in-process runner when the graph ran the same
    computation.
    """
    try:
        run = read_run(run_dir, progress=False)
    except Exception as exc:  # noqa: BLE001 (BagError and rosbags errors alike)
        raise GraphError(f"{run_dir}: the recording cannot be read: {exc}") from None
    rate = cfg.sim.rate_hz
    commands: dict[int, np.ndarray] = {}
    if run.actuators is not None:
        for stamp, row in zip(run.actuators.t_ns, run.actuators.values):
            if np.all(np.isfinite(row)):
                commands.setdefault(int(stamp), row)
    controller_events: dict[int, list[str]] = {}
    for ev in run.events:
        body = json.loads(ev.text)
        if body.get("node") == topics.AWPID and body.get("origin") == CONTROLLER_ORIGIN:
            controller_events.setdefault(round(ev.t * rate), []).append(ev.kind)
    measured = run.measured or run.state
    error_rows = None if run.wnn_error is None else run.wnn_error.values

    sim = Simulator(cfg.vehicle, cfg.sim, seed)
    u_prev = initial_command(cfg, sim)
    sim.reset(cfg.initial_state.x13(), u_prev)
    identifiers = {n: make_identifier(n, c, seed) for n, c in cfg.identifiers.run.items()}
    diverged: set[str] = set()  # identifiers whose guard has tripped (runner.fly's events)
    n = 0
    t, Va, events = [], [], []
    estimates = {name: [] for name in identifiers}
    for k, stamp in enumerate(run.state.t_ns):
        if int(stamp) != stamp_of_step(k, rate) or int(stamp) not in commands:
            break  # the run ended before this state was answered
        _check(k, "state", sim.x13, run.state.values[k])
        _check(k, "state/measured", sim.measured_x13(), measured.values[k])
        t.append(sim.t)
        Va.append(sim.plant.air_data(sim.x13, cfg.sim.wind_ned, sim.gust_body)[0])
        y = state12_from_x13(measured.values[k])
        for name, identifier in identifiers.items():
            est = identifier.update(u_prev, y)
            estimates[name].append(est.y_hat)
            if identifier.guard_trips and name not in diverged:
                diverged.add(name)
                events.append((sim.t, f"divergence:{name}"))
            if name == cfg.identifiers.drive and error_rows is not None:
                _check(k, "wnn/error", est.error, error_rows[k])
        events.extend((sim.t, kind) for kind in controller_events.get(k, []))
        u_prev = commands[int(stamp)]
        events.extend((ev.t, ev.kind) for ev in sim.step(u_prev))
        n = k + 1
        if sim.crashed:
            break
    if n == 0:
        raise GraphError(f"{run_dir}: no recorded state was answered by a command")
    x_true = run.state.values[:n]

    def rows(series, width=None):
        if series is None:
            return None
        values = series.values[:n]
        return values if width is None else values.reshape(n, *width)

    return FlightRecord(
        t=np.array(t), x_true=x_true, x_meas=measured.values[:n],
        commands=np.array([commands[int(s)] for s in run.state.t_ns[:n]]), Va=np.array(Va),
        reference=rows(run.reference) if cfg.controller is not None else None,
        gains=rows(run.gains, (4, 3)) if cfg.controller is not None else None,
        estimates={name: np.array(v) for name, v in estimates.items()}, events=events,
        identifier_counters={name: dict(i.counters) for name, i in identifiers.items()})


def realtime_flight_record(run_dir: Path, drive: str) -> FlightRecord:
    """The ``FlightRecord`` of a ``--realtime`` run, from the bag alone (``bagread``).

    No replay: in real time the sim applies whichever command it holds at its tick, so the
    recorded answers are not necessarily what the plant flew. Va is |body velocity| and the
    drive identifier's estimate is y - e (bagread.flight_record), so these metrics are close
    to, not bit-equal with, a lockstep or in-process run.
    """
    try:
        return flight_record(read_run(run_dir, progress=False), identifier=drive)
    except Exception as exc:  # noqa: BLE001
        raise GraphError(f"{run_dir}: the recording cannot be read: {exc}") from None


def _check(k: int, what: str, replayed: np.ndarray, recorded: np.ndarray) -> None:
    if not np.array_equal(replayed, recorded):
        diff = float(np.max(np.abs(np.asarray(replayed) - np.asarray(recorded))))
        raise GraphError(f"step {k}: recorded {what} differs from the replay of the plant and "
                         f"identifiers (max |diff| {diff:.3e}); the graph did not compute what "
                         f"the in-process runner computes")


__all__ = ["GraphError", "GraphResult", "flight_record_from_bag", "node_parameters", "run_graph"]
