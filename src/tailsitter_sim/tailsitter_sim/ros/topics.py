"""The topic table of the ROS 2 graph: every topic, its type, publisher, subscribers and QoS,
derived from the one signal table (``tailsitter_sim.signals``: a topic is a signal's
publication, with the signal's layout).

ROS-free on purpose: the recorder, the bag writer, the benchmarks and the tests read the same
table. ``tailsitter_sim.ros.io`` turns the QoS entries into ``rclpy.qos.QoSProfile`` objects
and, by each row's ``axes`` and ``frame_id``, a node's value into the row's message
(``GraphNode.publish``): a new topic is a signal with a publication plus the node's producer
of its value. All topics are under ``/tailsitter``, plus ``/clock``; docs/ros.md lists them with the reason
for each (``state/measured``, ``air_data``, ``air_data/measured`` and one
``identifiers/<name>/estimate`` per identifier included).
"""
from collections.abc import Mapping
from dataclasses import dataclass

from ..signals import (  # noqa: F401  (the graph's names, declared with the signals)
    AWPID, BODY_FRAME, DATA_QOS, GRAPH_NODES, IDENTIFIER_NAMES, RECORDER, SIGNALS, SIM,
    STAMPED_TYPES, WNN_ID, WORLD_FRAME, Axes, Qos, Signal, flat_labels,
)

# Wall s a node that stops (SIGINT, or the sim at the end of the phase) waits for every
# reader's acknowledgement before it destroys its publishers. A reader stalled for 2 s (the
# recorder under load) misses samples, and a reliable reader delivers nothing of that writer
# past the gap until the writer repairs it, which takes seconds of heartbeats: a writer that
# exits earlier loses the gap and everything after it (measured: 650-1059 samples of a
# topic, about half the runs, with 1.5 s). Bringup stops the recorder only after the writers.
FINISH_ACK_TIMEOUT_S = 10.0


@dataclass(frozen=True)
class Topic:
    """One row of the topic table: a signal's publication (one per identifier for a
    per-identifier signal), with the signal's layout.

    ``axes``: the labelled axes of the value a node publishes on it (its shape is their
    lengths; ``()`` for ``/clock``, whose value is the stamp, and for String topics).
    ``frame_id``: header.frame_id of a Vector3Stamped. ``stamped_with``: an unstamped
    type's stamped partner (``signals.Publication``). ``signal``: the signal's name.
    """

    name: str  # fully qualified topic name
    type: str  # ROS 2 interface name, "pkg/msg/Type"
    publishers: tuple[str, ...]  # node names that publish it
    subscribers: tuple[str, ...]  # node names that subscribe to it
    qos: Qos
    content: str
    axes: Axes = ()
    frame_id: str = ""
    stamped_with: str = ""
    signal: str = ""

    @property
    def labels(self) -> tuple[str, ...]:
        """The value's flattened column names, row-major (two axes: ``row.col``)."""
        return flat_labels(self.axes)

    @property
    def stamped(self) -> bool:
        """Whether the message carries its own stamp (signals.STAMPED_TYPES)."""
        return self.type in STAMPED_TYPES


def rows(signals: Mapping[str, Signal]) -> tuple[Topic, ...]:
    """The topic table of a signal table: one row per publication, in table order."""
    out = []
    for s in signals.values():
        p = s.publication
        if p is None:
            continue
        for identifier in (IDENTIFIER_NAMES if s.per_identifier else (None,)):
            out.append(Topic(s.topic(identifier), p.type, p.publishers, p.subscribers, p.qos,
                             s.description, s.axes, p.frame_id, p.stamped_with, s.name))
    return tuple(out)


TOPICS: tuple[Topic, ...] = rows(SIGNALS)
BY_NAME = {topic.name: topic for topic in TOPICS}

CLOCK = SIGNALS["t"].topic()
STATE = SIGNALS["x_true"].topic()
STATE_MEASURED = SIGNALS["x_meas"].topic()
EULER = SIGNALS["euler"].topic()
IMU = SIGNALS["imu"].topic()
AIR_DATA = SIGNALS["air_data"].topic()
AIR_DATA_MEASURED = SIGNALS["air_data_measured"].topic()
ACTUATORS = SIGNALS["commands"].topic()
WNN_ESTIMATE = SIGNALS["wnn_estimate"].topic()
WNN_SENSITIVITY = SIGNALS["sensitivity"].topic()
WNN_ERROR = SIGNALS["wnn_error"].topic()
REFERENCE = SIGNALS["reference"].topic()
AWPID_GAINS = SIGNALS["gains"].topic()
WIND_ESTIMATE = SIGNALS["wind_estimate"].topic()
AIR_DATA_ESTIMATE = SIGNALS["air_data_estimate"].topic()
EVENTS = SIGNALS["events"].topic()
MODE = SIGNALS["mode"].topic()


def identifier_estimate(name: str) -> str:
    """Topic of identifier ``name``'s estimate y_hat(k): 12 float64 (paper state order)."""
    if name not in IDENTIFIER_NAMES:
        raise KeyError(f"identifier {name!r} has no estimate topic ({', '.join(IDENTIFIER_NAMES)})")
    return SIGNALS["estimates"].topic(name)


# Events of the flight itself (the runner's FlightRecord.events) carry ``"origin"`` and
# ``"step"`` (the step k during which the in-process runner records them); within a step the
# runner records them in this order of origin. Other events (ready, phase_start, phase_end,
# rejected_input, ...) describe the graph, not the flight.
IDENTIFIER_ORIGIN, CONTROLLER_ORIGIN, PLANT_ORIGIN = "identifier", "controller", "plant"
FLIGHT_EVENT_ORIGINS = (IDENTIFIER_ORIGIN, CONTROLLER_ORIGIN, PLANT_ORIGIN)
# wnn_id's answer to the sim's phase_end: {"counters": {name: {updates, guard_trips, ...}}}
IDENTIFIER_COUNTERS_EVENT = "identifier_counters"
# A live parameter change (a phase's parameter_schedule or ``ros2 param set``), a flight event
# of the node whose parameter changed: {"kind": "parameter", "name", "value", "origin", "step"}
PARAMETER_EVENT = "parameter"


def parameter_event_name(node: str, name: str, value) -> str:
    """A parameter change as a flight event name: ``parameter:<node>/<name>=<value>``."""
    return f"{PARAMETER_EVENT}:{node}/{name}={value!r}"


def topic(name: str) -> Topic:
    """The table row of ``name``; a clear error for a topic that is not in the table."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise KeyError(f"topic {name!r} is not in the tailsitter topic table "
                       f"({', '.join(BY_NAME)})") from None


def published_by(node: str) -> tuple[Topic, ...]:
    return tuple(t for t in TOPICS if node in t.publishers)


def subscribed_by(node: str) -> tuple[Topic, ...]:
    return tuple(t for t in TOPICS if node in t.subscribers)


def expected_matches(node: str, participants: tuple[str, ...]) -> dict[tuple[str, str], int]:
    """How many peers each endpoint of ``node`` must match before the clock may start.

    Keys are ``("pub" | "sub", topic name)``; the count only includes nodes in ``participants``
    (a graph started without the recorder, say, waits for fewer). A node's own endpoints on the
    same topic (the events publisher and subscription of the sim) count like any other.
    """
    counts: dict[tuple[str, str], int] = {}
    for t in published_by(node):
        counts[("pub", t.name)] = sum(1 for n in t.subscribers if n in participants)
    for t in subscribed_by(node):
        counts[("sub", t.name)] = sum(1 for n in t.publishers if n in participants)
    return counts
