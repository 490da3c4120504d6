"""Read rosbag2 MCAP recordings (a run folder) without ROS, through the ``rosbags`` package.

Two layers:

- ``open_bag`` / ``BagError``: open any rosbag2 bag directory with a clear error naming it.
  Shared by ``replay`` (raw CDR bytes) and ``report`` (arrays).
- ``read_run``: the project's recorded topics (the topic table of docs/ros.md) as numpy arrays on the sim clock. This module is the one place
  that turns *rosbags* message objects into arrays; the live nodes use
  ``tailsitter_sim.ros.io`` for rclpy message objects.

Times are sim time. Stamped messages use their ``header.stamp``. Unstamped arrays (gains, WNN
error and sensitivity) take the stamp of the stamped message their node publishes with them
each step (gains with ``reference``, WNN arrays with ``wnn/estimate``), paired in order; events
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
from tailsitter_bringup.flight.signals import SIGNALS
from tailsitter_sim.frames import STATE_NAMES, X13_NAMES, state12_from_x13
from tailsitter_sim.ros.topics import (
    ACTUATORS, AIR_DATA, AIR_DATA_MEASURED, AWPID_GAINS, CLOCK, EULER, EVENTS,
    FLIGHT_EVENT_ORIGINS, IDENTIFIER_COUNTERS_EVENT, IDENTIFIER_NAMES, PARAMETER_EVENT, REFERENCE,
    SIM, STATE, STATE_MEASURED, WIND_ESTIMATE, WNN_ERROR, WNN_ESTIMATE, WNN_SENSITIVITY, identifier_estimate,
    parameter_event_name,
)

NS_PER_S = 1_000_000_000
AIR_DATA_NAMES = ("Va", "alpha", "beta")  # x, y, z of air_data and air_data/measured
WIND_NAMES = ("x", "y", "z")  # wind/estimate: north, east, down (m/s)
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


@dataclass(frozen=True)
class RunData:
    """The project's recorded topics as arrays (``None`` for a topic the bag does not have).

    ``state``, ``measured``, ``estimate``, ``reference``: x13 (columns ``X13_NAMES``);
    ``euler``: phi theta psi (rad); ``actuators``: delta_a delta_e delta_t delta_r (rad,
    throttle 0..1); ``air_data``, ``measured_air_data``: Va alpha beta (m/s, rad);
    ``gains``, ``wnn_error``, ``sensitivity``: the Float64MultiArray data, flattened
    row-major, labelled ``row.col`` from the layout; ``identifier_estimates``: per identifier
    name, its exact y_hat(k) (12, paper state order) from ``identifiers/<name>/estimate``;
    ``wind_estimate``: the controller's wind estimate x y z (NED, m/s).
    """

    source: Path
    state: Series
    measured: Series | None
    estimate: Series | None
    reference: Series | None
    euler: Series | None
    actuators: Series | None
    gains: Series | None
    wnn_error: Series | None
    sensitivity: Series | None
    events: tuple[Event, ...]
    air_data: Series | None = None
    measured_air_data: Series | None = None
    wind_estimate: Series | None = None
    identifier_estimates: dict[str, Series] = field(default_factory=dict)
    message_counts: dict[str, int] = field(default_factory=dict)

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


_ODOMETRY = {STATE: "state", STATE_MEASURED: "measured", WNN_ESTIMATE: "estimate",
             REFERENCE: "reference"}
_VECTOR3 = {EULER: ("euler", ("phi", "theta", "psi")), AIR_DATA: ("air_data", AIR_DATA_NAMES),
            AIR_DATA_MEASURED: ("measured_air_data", AIR_DATA_NAMES),
            WIND_ESTIMATE: ("wind_estimate", WIND_NAMES)}
_IDENTIFIER_ESTIMATES = {identifier_estimate(name): f"identifier.{name}" for name in IDENTIFIER_NAMES}
_MULTIARRAY = {AWPID_GAINS: "gains", WNN_ERROR: "wnn_error", WNN_SENSITIVITY: "sensitivity",
               **_IDENTIFIER_ESTIMATES}
#: Unstamped arrays and the stamped message published with them, once per step, by the same node.
_PARTNER = {"gains": "reference", "wnn_error": "estimate", "sensitivity": "estimate",
            **{field: "estimate" for field in _IDENTIFIER_ESTIMATES.values()}}


class _Collector:
    """Accumulates (t_ns, row) per field while the bag is read."""

    def __init__(self) -> None:
        self.t_ns: dict[str, list[int]] = {}
        self.rows: dict[str, list] = {}
        self.labels: dict[str, tuple[str, ...]] = {}

    def add(self, name: str, t_ns: int, row, labels: tuple[str, ...]) -> None:
        self.t_ns.setdefault(name, []).append(t_ns)
        self.rows.setdefault(name, []).append(row)
        self.labels.setdefault(name, labels)

    def series(self, name: str) -> Series | None:
        if name not in self.t_ns:
            return None
        return Series(np.asarray(self.t_ns[name], dtype=np.int64),
                      np.asarray(self.rows[name], dtype=float), self.labels[name])


def _sim_time_ns(log_ns: np.ndarray, clock_log_ns: np.ndarray, clock_ns: np.ndarray) -> np.ndarray:
    """Sim time of log times: the last /clock logged at or before each (the log time if none)."""
    if len(clock_log_ns) == 0:
        return log_ns
    i = np.searchsorted(clock_log_ns, log_ns, side="right") - 1
    return np.where(i >= 0, clock_ns[np.clip(i, 0, None)], clock_ns[0])


def _stamp_unstamped(out: _Collector, name: str, log_ns: list[int], clock: tuple) -> None:
    """Give the unstamped array ``name`` the stamps of its partner when both have one message
    per step (the i-th with the i-th), else the recorded /clock at its log time."""
    partner = out.t_ns.get(_PARTNER[name], [])
    out.t_ns[name] = (list(partner) if len(partner) == len(log_ns) else
                      _sim_time_ns(np.array(log_ns, dtype=np.int64), *clock).tolist())


def read_run(run_dir: str | Path, progress: bool | None = None) -> RunData:
    """Read the project's topics of the bag in ``run_dir`` into arrays (see ``RunData``).

    ``progress``: show a tqdm progress bar (default: when stderr is a terminal). Raises
    ``BagError`` naming ``run_dir`` for a missing or corrupt bag or one without ``state``.
    """
    path = Path(run_dir)
    show = sys.stderr.isatty() if progress is None else progress
    out = _Collector()
    log_ns: dict[str, list[int]] = {}
    event_msgs: list[tuple[int, str]] = []
    clock_log_ns: list[int] = []
    clock_ns: list[int] = []
    with open_bag(path) as reader:
        wanted = [c for c in reader.connections
                  if c.topic in (*_ODOMETRY, *_MULTIARRAY, *_VECTOR3, ACTUATORS, EVENTS, CLOCK)]
        counts = {c.topic: c.msgcount for c in reader.connections}
        total = sum(c.msgcount for c in wanted)
        for c, t_log, raw in tqdm(iter_raw(reader, wanted, source=path), total=total,
                                  disable=not show, desc=f"reading {path.name}", unit="msg"):
            try:
                msg = reader.deserialize(raw, c.msgtype)
            except _READ_ERRORS as exc:
                raise BagError(f"{path}: cannot decode a {c.msgtype} on {c.topic}: {exc}") from None
            if c.topic in _ODOMETRY:
                out.add(_ODOMETRY[c.topic], _stamp_ns(msg.header.stamp), _x13_from_odometry(msg),
                        X13_NAMES)
            elif c.topic in _VECTOR3:
                v = msg.vector
                name, labels = _VECTOR3[c.topic]
                out.add(name, _stamp_ns(msg.header.stamp), [v.x, v.y, v.z], labels)
            elif c.topic == ACTUATORS:
                out.add("actuators", _stamp_ns(msg.header.stamp), list(msg.position), tuple(msg.name))
            elif c.topic == CLOCK:
                clock_log_ns.append(t_log)
                clock_ns.append(_stamp_ns(msg.clock))
            elif c.topic == EVENTS:
                event_msgs.append((t_log, msg.data))
            else:
                name = _MULTIARRAY[c.topic]
                out.add(name, 0, list(msg.data), _multiarray_labels(msg))
                log_ns.setdefault(name, []).append(t_log)
    if "state" not in out.t_ns:
        raise BagError(f"{path}: the bag has no {STATE} messages (topics: {', '.join(sorted(counts))})")
    clock = (np.array(clock_log_ns, dtype=np.int64), np.array(clock_ns, dtype=np.int64))
    for name, logged in log_ns.items():
        _stamp_unstamped(out, name, logged, clock)
    event_t = _sim_time_ns(np.array([t for t, _ in event_msgs], dtype=np.int64), *clock)
    events = tuple(_event(t / NS_PER_S, text) for t, (_, text) in zip(event_t, event_msgs))
    return RunData(
        source=path, state=out.series("state"), measured=out.series("measured"),
        estimate=out.series("estimate"), reference=out.series("reference"),
        euler=out.series("euler"), actuators=out.series("actuators"), gains=out.series("gains"),
        wnn_error=out.series("wnn_error"), sensitivity=out.series("sensitivity"),
        events=events, air_data=out.series("air_data"),
        measured_air_data=out.series("measured_air_data"), wind_estimate=out.series("wind_estimate"),
        identifier_estimates={name: out.series(f"identifier.{name}") for name in IDENTIFIER_NAMES
                              if f"identifier.{name}" in out.t_ns},
        message_counts=counts,
    )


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


def _step_series(run: RunData) -> dict[str, Series]:
    """Every recorded per-step series a FlightRecord takes, by topic: each must hold every step."""
    series = {STATE: run.state, STATE_MEASURED: run.measured, ACTUATORS: run.actuators,
              AIR_DATA: run.air_data, REFERENCE: run.reference, AWPID_GAINS: run.gains,
              WNN_ESTIMATE: run.estimate, WIND_ESTIMATE: run.wind_estimate,
              **{identifier_estimate(n): s for n, s in run.identifier_estimates.items()}}
    return {topic: s for topic, s in series.items() if s is not None}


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
    for topic, s in series.items():
        if topic in _MULTIARRAY:  # unstamped: after a loss their times are log times, so count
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
    ``lost_messages`` for steps the recording lost), in order. Each declared signal
    (flight.signals) is its topic's ``labels`` columns at those steps (a per-identifier one from
    each identifier's topic); ``events`` the flight's events; ``identifier_counters`` wnn_id's
    final ``identifier_counters`` event. Recordings made before those topics existed (no
    ``air_data``): Va = |body velocity| (no wind), the estimate ``RunData.wnn_y12`` under the
    name ``identifier``, every event.
    """
    t_ns = answered_stamps(run)
    if len(t_ns) == 0:
        raise BagError(f"{run.source}: no state stamp has a command answering it")
    recorded = _step_series(run)
    recorded.setdefault(STATE_MEASURED, run.state)  # recordings without state/measured
    signals = {"t": t_ns / NS_PER_S}
    for signal in SIGNALS.values():
        keys = ({signal.key(n): signal.topic_of(n) for n in IDENTIFIER_NAMES} if signal.per_identifier
                else {signal.name: signal.topic})
        for key, topic in keys.items():
            if topic in recorded and key != "t":
                rows = _rows_at(_columns(recorded[topic], signal.labels), t_ns)
                signals[key] = rows.reshape(len(t_ns), *signal.shape)
    if "Va" not in signals:
        signals["Va"] = np.linalg.norm(signals["x_true"][:, 3:6], axis=1)
    if not run.identifier_estimates:
        legacy = run.wnn_y12()
        if legacy is not None:
            signals[SIGNALS["estimates"].key(identifier)] = _rows_at(legacy, t_ns)
    return FlightRecord.from_signals(signals, _flight_events(run), _identifier_counters(run))
