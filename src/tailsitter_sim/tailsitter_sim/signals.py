"""The one table of what a flight produces: every signal by name, unit and layout, and where
the ROS graph publishes it.

ROS-free (no rclpy, no message classes): a publication names its message type as
``pkg/msg/Type``, which ``tailsitter_sim.ros.io`` resolves. It lives in the plant package,
the one every other package depends on, so the nodes, the in-process flight and the analysis
all read it without an import that runs upward. Everything else is derived from it:

- the in-process record (``tailsitter_bringup.flight``: its ``Recorder`` and ``FlightRecord``)
  keeps every signal with ``record`` set, one (steps, *shape) array per record key;
- the topic table of the graph (``tailsitter_sim.ros.topics.TOPICS``) has one row per
  publication: the nodes' publishers, the ready handshake, the recorder and
  ``GraphNode.publish`` (the message laid out by the signal's ``axes``) follow it;
- ``tailsitter_bringup.analysis.bagread`` decodes every row of a recording by its message
  type and layout, and gives each recorded signal back under its record key.

Adding a signal is one :class:`Signal` here plus its producer (docs/extending.md, "Adding a
signal"). Sample k of every per-step signal belongs to state k (time t_k) and to the command
answering it. Frames and units: x13 is ``pn pe pd`` (m, NED), ``u v w`` (m/s, body FRD),
``e0..e3`` (unit quaternion body FRD -> NED), ``p q r`` (rad/s, body FRD); commands are
surfaces in rad and the throttle 0..1.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from .frames import GAIN_NAMES, INPUT_NAMES, STATE_NAMES, X13_NAMES

NAMESPACE = "/tailsitter"

# Node names (no namespace; their topics are absolute).
SIM = "sim"
WNN_ID = "wnn_id"
AWPID = "awpid"
RECORDER = "recorder"
GRAPH_NODES = (SIM, WNN_ID, AWPID, RECORDER)

# Frame ids (docs/architecture.md, "State, frames and units").
WORLD_FRAME = "map_ned"
BODY_FRAME = "base_link_frd"

# Every identifier kind tailsitter_wnn_id can run (its factory.CONFIG_MODELS; a test checks
# they agree). The table is static, so a per-identifier signal has a topic for each; wnn_id
# publishes on those of the phase's identifiers.run.
IDENTIFIER_NAMES = ("wnn", "wnn_sp", "rls")


@dataclass(frozen=True)
class Qos:
    """A QoS profile in rosbag2's vocabulary (metadata.yaml version 9 spelling)."""

    reliability: str  # "reliable" | "best_effort"
    durability: str  # "volatile" | "transient_local"
    history: str  # "keep_last" | "keep_all"
    depth: int


# Lockstep data: reliable, volatile, keep-last 5000. The recorder is outside the lockstep
# chain, so on a loaded machine it falls behind the graph, and the backlog waits in the
# publishers' and its own histories; a full keep-last history overwrites its oldest sample
# (with 1000, a landing run lost 96 actuator commands; a recorder stopped for 2 s lost 914
# samples, with 5000 none). 5000 is the most a Fast DDS reader holds with its default
# resource limits (KEEP_ALL made ``publish`` fail once they were reached).
DATA_QOS = Qos(reliability="reliable", durability="volatile", history="keep_last", depth=5000)
# Events are rare and a late joiner (a `ros2 topic echo` started after the phase began, the
# sim waiting for the other nodes' "ready") must still see them.
EVENTS_QOS = Qos(reliability="reliable", durability="transient_local", history="keep_last", depth=100)
# The flight mode (a mission's): a late joiner gets the current one at once, and only that one.
MODE_QOS = Qos(reliability="reliable", durability="transient_local", history="keep_last", depth=1)

STAMPED_TYPES = frozenset({"rosgraph_msgs/msg/Clock", "nav_msgs/msg/Odometry", "sensor_msgs/msg/Imu",
                           "sensor_msgs/msg/JointState", "geometry_msgs/msg/Vector3Stamped"})
"""Message types whose CDR payload starts with a builtin_interfaces/Time (a header, or the
Clock itself): a recording logs them at their own stamp."""

Axes = tuple[tuple[str, tuple[str, ...]], ...]


def flat_labels(axes: Axes) -> tuple[str, ...]:
    """The flattened column names of a value laid out by ``axes``, row-major (two axes:
    ``row.col``; no axes: none)."""
    if not axes:
        return ()
    if len(axes) == 1:
        return axes[0][1]
    (_, rows), (_, cols) = axes
    return tuple(f"{r}.{c}" for r in rows for c in cols)


@dataclass(frozen=True)
class Publication:
    """Where the graph publishes a signal.

    ``topic``: fully qualified; for a per-identifier signal a template with ``{}`` for the
    identifier's name. ``type``: the ROS 2 interface name ``pkg/msg/Type``. ``frame_id``:
    header.frame_id of a Vector3Stamped. ``stamped_with``: for a type without a stamp (a
    Float64MultiArray), the stamped topic its node publishes with it once per step, whose
    stamps a recording's reader gives it.
    """

    topic: str
    type: str
    publishers: tuple[str, ...]  # node names that publish it
    subscribers: tuple[str, ...]  # node names that subscribe to it
    qos: Qos = DATA_QOS
    frame_id: str = ""
    stamped_with: str = ""


@dataclass(frozen=True)
class Signal:
    """One quantity a flight produces.

    ``axes``: the labelled axes of one sample (its shape is their lengths; ``()`` for the
    time, which a topic carries as its stamp, and for text): Odometry ``x13``, the x y z
    meaning of a Vector3Stamped, the joint names of a JointState, the layout dimensions of a
    Float64MultiArray. ``publication``: where the graph publishes it (None: in process only).
    ``record``: the in-process record keeps it, ``True`` whole under ``name``, or a column
    label to keep only that column as a scalar under that label (the true airspeed of the air
    data). ``per_identifier``: one signal per identifier run, recorded as
    ``"<record name>.<identifier>"``.
    """

    name: str
    unit: str
    axes: Axes
    description: str
    publication: Publication | None = None
    record: bool | str = False
    per_identifier: bool = False

    @property
    def labels(self) -> tuple[str, ...]:
        """One sample's flattened column names (:func:`flat_labels`)."""
        return flat_labels(self.axes)

    @property
    def record_name(self) -> str | None:
        """The name the in-process record keeps it under (None: not recorded)."""
        if self.record is True:
            return self.name
        return self.record or None

    @property
    def record_labels(self) -> tuple[str, ...]:
        """The columns the record keeps (read back from those of the topic)."""
        return self.labels if self.record is True else (self.record,)

    @property
    def record_shape(self) -> tuple[int, ...]:
        """The shape of one recorded sample."""
        return tuple(len(names) for _, names in self.axes) if self.record is True else ()

    def key(self, identifier: str | None = None) -> str:
        """The record key: the record name, ``name.identifier`` for a per-identifier signal."""
        return f"{self.record_name}.{identifier}" if self.per_identifier else self.record_name

    def topic(self, identifier: str | None = None) -> str | None:
        """The topic it is published on (``identifier``'s, for a per-identifier one)."""
        if self.publication is None:
            return None
        return self.publication.topic.format(identifier) if self.per_identifier else self.publication.topic


def _under(relative: str) -> str:
    return f"{NAMESPACE}/{relative}"


def table(*signals: Signal) -> dict[str, Signal]:
    """The signals by name, checked: unique names, record keys and topics; at most two axes; a
    record column is a label; a per-identifier signal's topic has its ``{}``; an unstamped
    array names a stamped partner of its node."""
    by_name: dict[str, Signal] = {}
    topics: dict[str, Publication] = {}
    records: set[str] = set()
    for s in signals:
        if s.name in by_name:
            raise ValueError(f"signal {s.name!r} is declared twice")
        if len(s.axes) > 2:
            raise ValueError(f"signal {s.name!r}: {len(s.axes)} axes; at most two (rows and columns)")
        by_name[s.name] = s
        if s.record:
            if s.record_name in records:
                raise ValueError(f"signal {s.name!r}: record name {s.record_name!r} is taken")
            if s.record is not True and s.record not in s.labels:
                raise ValueError(f"signal {s.name!r}: record column {s.record!r} is not one of {s.labels}")
            records.add(s.record_name)
        p = s.publication
        if p is None:
            continue
        if s.per_identifier != ("{}" in p.topic):
            raise ValueError(f"signal {s.name!r}: a per-identifier signal's topic (only) has a {{}}")
        for name in (IDENTIFIER_NAMES if s.per_identifier else (None,)):
            if s.topic(name) in topics:
                raise ValueError(f"signal {s.name!r}: topic {s.topic(name)!r} is taken")
            topics[s.topic(name)] = p
    for s in by_name.values():
        p = s.publication
        if p is None or p.type in STAMPED_TYPES or p.type == _STRING:  # text is not per step
            continue
        partner = topics.get(p.stamped_with)
        if partner is None or partner.type not in STAMPED_TYPES or partner.publishers != p.publishers:
            raise ValueError(f"signal {s.name!r}: an unstamped {p.type} needs stamped_with = a "
                             f"stamped topic of {p.publishers} (got {p.stamped_with!r})")
    return by_name


def recorded(signals: Mapping[str, Signal]) -> dict[str, Signal]:
    """The signals the in-process record keeps, by record name."""
    return {s.record_name: s for s in signals.values() if s.record}


X13_AXES: Axes = (("x13", X13_NAMES),)
AIR_DATA_AXES: Axes = (("air_data", ("Va", "alpha", "beta")),)
IMU_NAMES = ("e0", "e1", "e2", "e3", "p", "q", "r", "ax", "ay", "az")
Y12_AXES: Axes = (("output", STATE_NAMES),)  # an identifier's error or estimate y_hat (12)
SENSITIVITY_AXES: Axes = (("output", STATE_NAMES), ("input", INPUT_NAMES))
GAIN_AXES: Axes = (("channel", INPUT_NAMES), ("gain", GAIN_NAMES))

_ODOMETRY = "nav_msgs/msg/Odometry"
_VECTOR3 = "geometry_msgs/msg/Vector3Stamped"
_ARRAY = "std_msgs/msg/Float64MultiArray"
_STRING = "std_msgs/msg/String"
_WNN_ESTIMATE = _under("wnn/estimate")

SIGNALS: dict[str, Signal] = table(
    # every node runs with use_sim_time, so each one's TimeSource subscribes /clock (the
    # recorder a second time for the recording)
    Signal("t", "s", (), "sim time t_k of state k; every node runs with use_sim_time",
           Publication("/clock", "rosgraph_msgs/msg/Clock", (SIM,), GRAPH_NODES), record=True),
    Signal("x_true", "x13", X13_AXES, "true state x13 at t_k: pose in map_ned, twist in base_link_frd",
           Publication(_under("state"), _ODOMETRY, (SIM,), (RECORDER,)), record=True),
    Signal("x_meas", "x13", X13_AXES,
           "measured state x13 the loop sees (seeded sensor noise; the true state without it)",
           Publication(_under("state/measured"), _ODOMETRY, (SIM,), (WNN_ID, AWPID, RECORDER)), record=True),
    Signal("euler", "rad", (("euler", ("phi", "theta", "psi")),), "roll, pitch, yaw of the true state",
           Publication(_under("euler"), _VECTOR3, (SIM,), (RECORDER,), frame_id=WORLD_FRAME)),
    Signal("imu", "1, rad/s, m/s^2", (("imu", IMU_NAMES),),
           "measured attitude quaternion, body rates and specific force in base_link_frd",
           Publication(_under("imu"), "sensor_msgs/msg/Imu", (SIM,), (AWPID, RECORDER))),
    Signal("air_data", "m/s, rad, rad", AIR_DATA_AXES,
           "true air data relative to wind and gusts: x = Va, y = alpha, z = beta; the record "
           "keeps Va (the metrics' airspeed)",
           Publication(_under("air_data"), _VECTOR3, (SIM,), (RECORDER,), frame_id=BODY_FRAME),
           record="Va"),
    Signal("air_data_measured", "m/s, rad, rad", AIR_DATA_AXES,
           "measured air data (seeded probe noise): x = Va, y = alpha, z = beta",
           Publication(_under("air_data/measured"), _VECTOR3, (SIM,), (AWPID, RECORDER), frame_id=BODY_FRAME)),
    Signal("commands", "rad, throttle 0..1", (("joint", INPUT_NAMES),),
           "u(k): delta_a delta_e delta_t delta_r answering state k; header.stamp = stamp of that state",
           Publication(_under("actuators"), "sensor_msgs/msg/JointState", (AWPID,), (SIM, WNN_ID, RECORDER)),
           record=True),
    Signal("wnn_estimate", "x13", X13_AXES, "the drive identifier's estimate y_hat(k) of the state",
           Publication(_WNN_ESTIMATE, _ODOMETRY, (WNN_ID,), (RECORDER,))),
    Signal("sensitivity", "y12 per command unit", SENSITIVITY_AXES,
           "the drive identifier's d(output)/d(input), rows = y12, cols = delta",
           Publication(_under("wnn/sensitivity"), _ARRAY, (WNN_ID,), (AWPID, RECORDER),
                       stamped_with=_WNN_ESTIMATE)),
    Signal("wnn_error", "y12", Y12_AXES, "the drive identifier's error e(k) per identified output",
           Publication(_under("wnn/error"), _ARRAY, (WNN_ID,), (RECORDER,), stamped_with=_WNN_ESTIMATE)),
    Signal("estimates", "y12", Y12_AXES,
           "each identifier's a-priori estimate y_hat(k), exact, output = pn..psi (12)",
           Publication(_under("identifiers/{}/estimate"), _ARRAY, (WNN_ID,), (RECORDER,),
                       stamped_with=_WNN_ESTIMATE), record=True, per_identifier=True),
    Signal("reference", "x13", X13_AXES,
           "what the controller tracks at t_k (velocity in the measured body axes, rates 0)",
           Publication(_under("reference"), _ODOMETRY, (AWPID,), (RECORDER,)), record=True),
    Signal("wind_estimate", "m/s, NED", (("wind", ("x", "y", "z")),),
           "the controller's wind estimate at t_k (where the air moves to; tailsitter_awpid.wind)",
           Publication(_under("wind/estimate"), _VECTOR3, (AWPID,), (RECORDER,), frame_id=WORLD_FRAME),
           record=True),
    Signal("air_data_estimate", "m/s, rad, rad", AIR_DATA_AXES,
           "the air data the controller flew on at t_k: x = Va (the pitot fused with the IMU by "
           "tailsitter_awpid.air_data, or the filtered pitot without it), y = alpha, z = beta (the vanes)",
           Publication(_under("air_data/estimate"), _VECTOR3, (AWPID,), (RECORDER,), frame_id=BODY_FRAME),
           record=True),
    Signal("gains", "per-sample gains of eq 32", GAIN_AXES, "kp ki kd of each channel used for u(k), as they adapt",
           Publication(_under("awpid/gains"), _ARRAY, (AWPID,), (RECORDER,), stamped_with=_under("reference")),
           record=True),
    Signal("mode", "text", (), "the flight mode (hover, front_transition, fixed_wing, ...) on every change",
           Publication(_under("mode"), _STRING, (AWPID,), (RECORDER,), MODE_QOS)),
    Signal("events", "JSON text", (),
           "JSON events: ready, phase start/end, identifier counters, rejected input, crash, ...",
           Publication(_under("events"), _STRING, GRAPH_NODES, (SIM, WNN_ID, RECORDER), EVENTS_QOS)),
)

RECORDED: dict[str, Signal] = recorded(SIGNALS)
"""The signals the in-process record keeps, by record name (t, x_true, x_meas, Va, commands,
estimates, reference, wind_estimate, air_data_estimate, gains)."""
