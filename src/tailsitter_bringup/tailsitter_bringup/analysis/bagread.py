"""Read rosbag2 MCAP recordings (a run folder) without ROS, through the ``rosbags`` package.

Two layers:

- ``open_bag`` / ``BagError``: open any rosbag2 bag directory with a clear error naming it.
  Shared by ``replay`` (raw CDR bytes) and ``report`` (arrays).
- ``read_run``: the recorded topics of the signal table (``tailsitter_sim.signals``; each
  decoded by its message type and its row's layout) as numpy arrays on the sim clock.
  ``flight_record``: the recorded signals of that table. This module is the one place
  that turns *rosbags* message objects into arrays; the live nodes use
  ``tailsitter_sim.ros.io`` for rclpy message objects.

Times are sim time. Stamped messages use their ``header.stamp``. Unstamped arrays (gains, WNN
error and sensitivity) take the stamp of the stamped message their node publishes with them
each step (the publication's ``stamped_with``: gains with ``reference``, WNN arrays with
``wnn/estimate``), paired in order; events
carry their own ``t``. Where that is not possible the recorded log time is mapped through the
recorded ``/clock`` (the last clock value logged at or before it), so a recorder that logs
wall time still lines up.
"""
from __future__ import annotations

import contextlib
import functools
import json
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Connection
from rosbags.rosbag2 import ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore
from tqdm import tqdm

from tailsitter_bringup.flight.metrics import FlightRecord
from tailsitter_sim.frames import STATE_NAMES, state12_from_x13
from tailsitter_sim.ros import topics
from tailsitter_sim.ros.topics import (
    ACTUATORS, AIR_DATA, AIR_DATA_ESTIMATE, AIR_DATA_MEASURED, AWPID_GAINS, CLOCK, EULER, EVENTS,
    FLIGHT_EVENT_ORIGINS, IDENTIFIER_COUNTERS_EVENT, IDENTIFIER_NAMES, PARAMETER_EVENT, REFERENCE,
    SIM, STATE, STATE_MEASURED, WIND_ESTIMATE, WNN_ERROR, WNN_ESTIMATE, WNN_SENSITIVITY, identifier_estimate,
    parameter_event_name,
)
from tailsitter_sim.signals import SIGNALS, Signal, recorded

NS_PER_S = 1_000_000_000
#: Errors the rosbags readers raise on a missing, unreadable or corrupt bag.
_READ_ERRORS = (AnyReaderError, ReaderError, SerdeError, OSError, ValueError, KeyError, EOFError)


class BagError(Exception):
    """A run folder or bag that cannot be read; the message names the path and the reason."""


@contextlib.contextmanager
def open_bag(run_dir: str | Path) -> Iterator[AnyReader]:
    """Open the rosbag2 bag in ``run_dir`` (the folder with ``metadata.yaml``) for reading.

    Message definitions are taken from the bag itself, falling back to the ROS 2 Kilted
    standard types. Raises ``BagError`` naming ``run_dir`` if it is missing or not a bag.
    """
    path = Path(run_dir)
    if not path.is_dir():
        raise BagError(f"{path}: no such run folder (expected a rosbag2 bag directory)")
    if not (path / "metadata.yaml").is_file():
        raise BagError(f"{path}: not a rosbag2 bag (no metadata.yaml)")
    reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_KILTED))
    try:
        reader.open()
    except _READ_ERRORS as exc:
        raise BagError(f"{path}: cannot open bag: {exc}") from None
    try:
        yield reader
    finally:
        reader.close()


def iter_raw(
    reader: AnyReader, connections: Iterable[Connection], start_ns: int | None = None,
    stop_ns: int | None = None, source: str | Path = "bag",
) -> Iterator[tuple[Connection, int, bytes]]:
    """Yield (connection, log time in ns, CDR bytes) in log-time order; corrupt data -> BagError.
    No connections: nothing (rosbags would read every topic)."""
    connections = list(connections)
    if not connections:
        return
    messages = reader.messages(connections=connections, start=start_ns, stop=stop_ns)
    while True:
        try:
            item = next(messages)
        except StopIteration:
            return
        except _READ_ERRORS as exc:
            raise BagError(f"{source}: corrupt bag data: {exc}") from None
        yield item


@dataclass(frozen=True)
class Series:
    """Samples of one recorded quantity: ``t_ns`` (N,) int sim time in ns, ``values`` (N, k),
    one label per column."""

    t_ns: np.ndarray
    values: np.ndarray
    labels: tuple[str, ...]

    @property
    def t(self) -> np.ndarray:
        """(N,) sim time in s (ns / 1e9, as the nodes convert stamps)."""
        return self.t_ns / NS_PER_S

    def column(self, label: str) -> np.ndarray:
        return self.values[:, self.labels.index(label)]


@dataclass(frozen=True)
class Event:
    """One message of ``/tailsitter/events``: sim time (s), its kind and the raw text."""

    t: float
    kind: str
    text: str

    @property
    def body(self) -> dict:
        """The JSON object of the event (empty for a plain-text event)."""
        try:
            obj = json.loads(self.text)
        except ValueError:
            return {}
        return obj if isinstance(obj, dict) else {}


def _recorded_topic(topic: str, doc: str) -> property:
    """A RunData attribute: the series of ``topic`` (None if the bag does not have it)."""
    return property(lambda self: self.series.get(topic), doc=doc)


@dataclass(frozen=True)
class RunData:
    """The recorded topics of the signal table (``signals``) as arrays.

    ``series``: by topic, every table topic the bag has that carries numbers: an Odometry as
    x13 (columns ``X13_NAMES``), a Vector3Stamped or an Imu by the row's labels, a JointState
    by its joint names, a Float64MultiArray's data flattened row-major, labelled ``row.col``
    from its layout. The attributes name the project's topics (None for a topic the bag does
    not have): ``state``, ``measured``, ``estimate``, ``reference``, ``euler`` (phi theta psi,
    rad), ``actuators``, ``air_data``, ``measured_air_data`` (Va alpha beta), ``gains``,
    ``wnn_error``, ``sensitivity``, ``wind_estimate``, ``air_data_estimate``; ``identifier_estimates`` per identifier
    name its exact y_hat(k) (12, paper state order).
    """

    source: Path
    series: dict[str, Series]
    events: tuple[Event, ...]
    message_counts: dict[str, int] = field(default_factory=dict)
    signals: dict[str, Signal] = field(default_factory=lambda: SIGNALS)

    state = _recorded_topic(STATE, "true state x13")
    measured = _recorded_topic(STATE_MEASURED, "measured state x13")
    estimate = _recorded_topic(WNN_ESTIMATE, "the drive identifier's estimate, x13")
    reference = _recorded_topic(REFERENCE, "the controller's reference, x13")
    euler = _recorded_topic(EULER, "phi theta psi (rad) of the true state")
    actuators = _recorded_topic(ACTUATORS, "delta_a delta_e delta_t delta_r (rad, throttle 0..1)")
    gains = _recorded_topic(AWPID_GAINS, "kp ki kd per channel, labelled channel.gain")
    wnn_error = _recorded_topic(WNN_ERROR, "the drive identifier's error e(k), y12")
    sensitivity = _recorded_topic(WNN_SENSITIVITY, "the drive identifier's sensitivity, output.input")
    air_data = _recorded_topic(AIR_DATA, "true Va alpha beta (m/s, rad)")
    measured_air_data = _recorded_topic(AIR_DATA_MEASURED, "measured Va alpha beta (m/s, rad)")
    wind_estimate = _recorded_topic(WIND_ESTIMATE, "the controller's wind estimate x y z (NED, m/s)")
    air_data_estimate = _recorded_topic(AIR_DATA_ESTIMATE, "the controller's Va alpha beta (m/s, rad)")

    @property
    def identifier_estimates(self) -> dict[str, Series]:
        return {name: self.series[identifier_estimate(name)] for name in IDENTIFIER_NAMES
                if identifier_estimate(name) in self.series}

    def y12(self, name: str) -> Series | None:
        """The paper's 12-state vector of an x13 series (``state``, ``estimate``, ...)."""
        series = getattr(self, name)
        if series is None:
            return None
        y = np.array([state12_from_x13(x) for x in series.values]).reshape(-1, len(STATE_NAMES))
        return Series(series.t_ns, y, STATE_NAMES)

    def wnn_y12(self) -> Series | None:
        """The identifier's estimate y_hat(k) as the paper's 12 outputs.

        Taken as y(k) - e(k) from the measured state and ``wnn/error`` (e = y - y_hat, eq 24)
        when both are recorded: exact, whereas going through the estimate's quaternion would
        fold Euler angles the network put outside the principal range. Else from ``estimate``.
        """
        measured = self.y12("measured")
        if measured is None or self.wnn_error is None:
            return self.y12("estimate")
        common, i, j = np.intersect1d(measured.t_ns, self.wnn_error.t_ns, return_indices=True)
        return Series(common, measured.values[i] - self.wnn_error.values[j], STATE_NAMES)


# ---- the one place that turns rosbags message objects into numbers --------------------------
# (tailsitter_sim.ros.io does the same for rclpy messages of the live nodes; same conventions)

def _stamp_ns(stamp) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def _x13_from_odometry(msg) -> list[float]:
    """x13 of a nav_msgs/Odometry (orientation (x, y, z, w) = (e1, e2, e3, e0), twist in body)."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    return [p.x, p.y, p.z, v.x, v.y, v.z, q.w, q.x, q.y, q.z, w.x, w.y, w.z]


def _multiarray_labels(msg) -> tuple[str, ...]:
    """Column labels of a flattened Float64MultiArray whose dims are labelled
    ``axis=name1,name2,...`` (2-D: ``row.col``); other layouts get index labels."""
    names = []
    for d in msg.layout.dim:
        listed = d.label.partition("=")[2].split(",")
        names.append(listed if len(listed) == d.size else [str(i) for i in range(d.size)])
    if len(names) == 2:
        return tuple(f"{r}.{c}" for r in names[0] for c in names[1])
    if len(names) == 1:
        return tuple(names[0])
    return tuple(str(i) for i in range(len(msg.data)))


def _event(log_t: float, text: str) -> Event:
    """An Event of a String: JSON ``{"kind", "node", "t", ...}`` (t falls back to the log time)."""
    try:
        obj = json.loads(text)
    except ValueError:
        obj = None
    if not isinstance(obj, dict):
        return Event(log_t, text, text)
    t = obj.get("t")
    return Event(log_t if t is None else float(t), str(obj.get("kind", text)), text)


def _vector3(msg) -> list[float]:
    v = msg.vector
    return [v.x, v.y, v.z]


def _imu(msg) -> list[float]:
    """e0..e3, body rates, specific force of a sensor_msgs/Imu (orientation (x, y, z, w))."""
    q, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
    return [q.w, q.x, q.y, q.z, w.x, w.y, w.z, a.x, a.y, a.z]


_DECODERS = {
    "nav_msgs/msg/Odometry": lambda msg, row: (_x13_from_odometry(msg), row.labels),
    "geometry_msgs/msg/Vector3Stamped": lambda msg, row: (_vector3(msg), row.labels),
    "sensor_msgs/msg/Imu": lambda msg, row: (_imu(msg), row.labels),
    "sensor_msgs/msg/JointState": lambda msg, row: (list(msg.position), tuple(msg.name)),
    "std_msgs/msg/Float64MultiArray": lambda msg, row: (list(msg.data), _multiarray_labels(msg)),
}
"""Message type -> (rosbags message, table row) -> (values, column labels): every type of the
table that carries numbers (``/clock`` and the String topics are read apart)."""


class _Collector:
    """Accumulates (t_ns, row) per topic while the bag is read."""

    def __init__(self) -> None:
        self.t_ns: dict[str, list[int]] = {}
        self.rows: dict[str, list] = {}
        self.labels: dict[str, tuple[str, ...]] = {}

    def add(self, name: str, t_ns: int, row, labels: tuple[str, ...]) -> None:
        self.t_ns.setdefault(name, []).append(t_ns)
        self.rows.setdefault(name, []).append(row)
        self.labels.setdefault(name, labels)

    def series(self) -> dict[str, Series]:
        return {name: Series(np.asarray(t, dtype=np.int64), np.asarray(self.rows[name], dtype=float),
                             self.labels[name]) for name, t in self.t_ns.items()}


def _sim_time_ns(log_ns: np.ndarray, clock_log_ns: np.ndarray, clock_ns: np.ndarray) -> np.ndarray:
    """Sim time of log times: the last /clock logged at or before each (the log time if none)."""
    if len(clock_log_ns) == 0:
        return log_ns
    i = np.searchsorted(clock_log_ns, log_ns, side="right") - 1
    return np.where(i >= 0, clock_ns[np.clip(i, 0, None)], clock_ns[0])


def _stamp_unstamped(out: _Collector, row: topics.Topic, log_ns: list[int], clock: tuple) -> None:
    """Give the unstamped array of ``row`` the stamps of its partner (``stamped_with``) when
    both have one message per step (the i-th with the i-th), else the recorded /clock at its
    log time."""
    partner = out.t_ns.get(row.stamped_with, [])
    out.t_ns[row.name] = (list(partner) if len(partner) == len(log_ns) else
                          _sim_time_ns(np.array(log_ns, dtype=np.int64), *clock).tolist())


def read_run(run_dir: str | Path, progress: bool | None = None,
             signals: dict[str, Signal] = SIGNALS) -> RunData:
    """Read the topics of the signal table ``signals`` in the bag in ``run_dir`` into arrays
    (see ``RunData``).

    ``progress``: show a tqdm progress bar (default: when stderr is a terminal). Raises
    ``BagError`` naming ``run_dir`` for a missing or corrupt bag or one without ``state``.
    """
    path = Path(run_dir)
    show = sys.stderr.isatty() if progress is None else progress
    table = {row.name: row for row in topics.rows(signals)}
    out = _Collector()
    log_ns: dict[str, list[int]] = {}
    event_msgs: list[tuple[int, str]] = []
    clock_log_ns: list[int] = []
    clock_ns: list[int] = []
    with open_bag(path) as reader:
        wanted = [c for c in reader.connections if c.topic in table
                  and (c.msgtype in _DECODERS or c.topic in (EVENTS, CLOCK))]
        counts = {c.topic: c.msgcount for c in reader.connections}
        total = sum(c.msgcount for c in wanted)
        for c, t_log, raw in tqdm(iter_raw(reader, wanted, source=path), total=total,
                                  disable=not show, desc=f"reading {path.name}", unit="msg"):
            try:
                msg = reader.deserialize(raw, c.msgtype)
            except _READ_ERRORS as exc:
                raise BagError(f"{path}: cannot decode a {c.msgtype} on {c.topic}: {exc}") from None
            if c.topic == CLOCK:
                clock_log_ns.append(t_log)
                clock_ns.append(_stamp_ns(msg.clock))
            elif c.topic == EVENTS:
                event_msgs.append((t_log, msg.data))
            else:
                row = table[c.topic]
                values, labels = _DECODERS[c.msgtype](msg, row)
                if hasattr(msg, "header"):
                    out.add(c.topic, _stamp_ns(msg.header.stamp), values, labels)
                else:
                    out.add(c.topic, 0, values, labels)
                    log_ns.setdefault(c.topic, []).append(t_log)
    if STATE not in out.t_ns:
        raise BagError(f"{path}: the bag has no {STATE} messages (topics: {', '.join(sorted(counts))})")
    clock = (np.array(clock_log_ns, dtype=np.int64), np.array(clock_ns, dtype=np.int64))
    for name, logged in log_ns.items():
        _stamp_unstamped(out, table[name], logged, clock)
    event_t = _sim_time_ns(np.array([t for t, _ in event_msgs], dtype=np.int64), *clock)
    events = tuple(_event(t / NS_PER_S, text) for t, (_, text) in zip(event_t, event_msgs))
    return RunData(source=path, series=out.series(), events=events, message_counts=counts,
                   signals=signals)


def _rows_at(series: Series, t_ns: np.ndarray) -> np.ndarray:
    """Rows of ``series`` stamped exactly ``t_ns`` (every stamp must be present)."""
    index = {int(t): i for i, t in enumerate(series.t_ns)}
    return series.values[[index[int(t)] for t in t_ns]]


def _columns(series: Series, names: Iterable[str]) -> Series:
    """``series`` with its columns reordered to ``names``; BagError naming a missing column."""
    missing = [n for n in names if n not in series.labels]
    if missing:
        raise BagError(f"recorded columns {series.labels} lack {missing}")
    return Series(series.t_ns, series.values[:, [series.labels.index(n) for n in names]], tuple(names))


def _record_topics(signals: dict[str, Signal]) -> dict[str, tuple[str, Signal]]:
    """Record key -> (topic, signal) of every recorded signal the graph publishes."""
    out = {}
    for signal in recorded(signals).values():
        for identifier in (IDENTIFIER_NAMES if signal.per_identifier else (None,)):
            if signal.topic(identifier) is not None:
                out[signal.key(identifier)] = (signal.topic(identifier), signal)
    return out


def _step_series(run: RunData) -> dict[str, Series]:
    """Every recorded per-step series a FlightRecord takes, by topic (the recorded signals'
    topics but ``/clock``, and ``wnn/estimate``, the estimate of recordings from before the
    per-identifier topics): each must hold every step."""
    wanted = [topic for topic, _ in _record_topics(run.signals).values() if topic != CLOCK]
    return {topic: run.series[topic] for topic in (*wanted, WNN_ESTIMATE) if topic in run.series}


def answered_stamps(run: RunData) -> np.ndarray:
    """The state stamps (ns) that have a recorded command and every other per-step series
    recorded (measured state, air data, reference, gains, estimates): the steps of the run.
    A state without them is a step the recording lost (or the last, unanswered state)."""
    if run.actuators is None:
        raise BagError(f"{run.source}: no {ACTUATORS} messages, so no step was answered")
    return functools.reduce(np.intersect1d, [s.t_ns for s in _step_series(run).values()])


def phase_end(run: RunData) -> dict | None:
    """The sim's ``phase_end`` event (with ``steps``, ``reason``), None if the run was cut."""
    ends = [e.body for e in run.events if e.kind == "phase_end" and e.body.get("node") == SIM]
    return ends[-1] if ends else None


def lost_messages(run: RunData) -> dict[str, int]:
    """Per per-step topic, how many of the run's steps it lacks (only topics that lack some).

    The run's steps are the sim's: ``phase_end``'s ``steps`` when the phase ended, else (a run
    that was cut, or a recording without the count) every state up to the last one answered. A complete recording
    gives ``{}``; a recorder that fell behind and dropped messages does not.
    """
    if run.actuators is None or len(run.actuators.t_ns) == 0:
        raise BagError(f"{run.source}: no {ACTUATORS} messages, so no step was answered")
    series = _step_series(run)
    stamps = functools.reduce(np.union1d, [s.t_ns for s in series.values()])
    end = phase_end(run) or {}
    steps = int(end.get("steps", np.searchsorted(stamps, run.actuators.t_ns.max(), side="right")))
    stamps = stamps[:steps]
    lost = {"(every topic)": steps - len(stamps)} if len(stamps) < steps else {}
    table = {row.name: row for row in topics.rows(run.signals)}
    for topic, s in series.items():
        if not table[topic].stamped:  # after a loss their times are log times, so count
            missing = len(stamps) - len(s.t_ns)
        else:
            missing = len(np.setdiff1d(stamps, s.t_ns))
        if missing > 0:
            lost[topic] = missing
    return lost


def _flight_events(run: RunData) -> list[tuple[float, str]]:
    """The flight's events (``origin`` identifier / controller / plant) in the in-process
    runner's order: by step, within a step by origin, then as each node published them.
    A recording from before events had an origin (and before ``air_data``) gives every event."""
    if run.air_data is None:
        return [(e.t, e.kind) for e in run.events]
    flight = [(e.body["step"], FLIGHT_EVENT_ORIGINS.index(e.body["origin"]), i, e)
              for i, e in enumerate(run.events) if e.body.get("origin") in FLIGHT_EVENT_ORIGINS]
    return [(e.t, _flight_event_name(e)) for *_, e in sorted(flight, key=lambda item: item[:3])]


def _flight_event_name(event: Event) -> str:
    """The runner's name of a flight event: its kind, a parameter change with what changed."""
    if event.kind == PARAMETER_EVENT:
        return parameter_event_name(event.body["node"], event.body["name"], event.body["value"])
    return event.kind


def _identifier_counters(run: RunData) -> dict[str, dict[str, int]]:
    """wnn_id's counters at the end of the phase ({} if the run was cut before)."""
    reports = [e.body for e in run.events if e.kind == IDENTIFIER_COUNTERS_EVENT]
    return reports[-1]["counters"] if reports else {}


def flight_record(run: RunData, identifier: str = "wnn") -> FlightRecord:
    """The ``metrics.FlightRecord`` of a recording, for ``metrics.compute_metrics``: the one
    way from a recording to metrics, for lockstep and real-time runs alike.

    Steps are the state stamps with every per-step series recorded (``answered_stamps``; check
    ``lost_messages`` for steps the recording lost), in order. Each recorded signal of the
    table the run was read with (``run.signals``) is its topic's ``record_labels`` columns at
    those steps (a per-identifier one from each identifier's topic), ``t`` the stamps;
    ``events`` the flight's events; ``identifier_counters`` wnn_id's final
    ``identifier_counters`` event. Recordings made before those topics existed (no
    ``air_data``): Va = |body velocity| (no wind), the estimate ``RunData.wnn_y12`` under the
    name ``identifier``, every event.
    """
    t_ns = answered_stamps(run)
    if len(t_ns) == 0:
        raise BagError(f"{run.source}: no state stamp has a command answering it")
    series = _step_series(run)
    series.setdefault(STATE_MEASURED, run.state)  # recordings without state/measured
    signals = {"t": t_ns / NS_PER_S}
    for key, (topic, signal) in _record_topics(run.signals).items():
        if topic in series and key != "t":
            rows = _rows_at(_columns(series[topic], signal.record_labels), t_ns)
            signals[key] = rows.reshape(len(t_ns), *signal.record_shape)
    if "Va" not in signals:
        signals["Va"] = np.linalg.norm(signals["x_true"][:, 3:6], axis=1)
    if not run.identifier_estimates:
        legacy = run.wnn_y12()
        if legacy is not None:
            signals[recorded(run.signals)["estimates"].key(identifier)] = _rows_at(legacy, t_ns)
    return FlightRecord.from_signals(signals, _flight_events(run), _identifier_counters(run))
