"""The one table of the ROS 2 graph: every topic, its type, publisher, subscribers and QoS.

ROS-free on purpose: the recorder, the bag writer, the benchmarks and the tests read the same
table. ``tailsitter_sim.ros.io`` turns the QoS entries into ``rclpy.qos.QoSProfile`` objects
and, by each row's ``axes`` and ``frame_id``, a node's value into the row's message
(``GraphNode.publish``): a new topic is a row here plus the node's producer of its value.
All topics are under ``/tailsitter``, plus ``/clock``; docs/ros.md lists them with the reason
for each (``state/measured``, ``air_data``, ``air_data/measured`` and one
``identifiers/<name>/estimate`` per identifier included).
"""
from dataclasses import dataclass

from ..frames import GAIN_NAMES, INPUT_NAMES, STATE_NAMES, X13_NAMES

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
# Wall s a node that stops (SIGINT, or the sim at the end of the phase) waits for every
# reader's acknowledgement before it destroys its publishers. A reader stalled for 2 s (the
# recorder under load) misses samples, and a reliable reader delivers nothing of that writer
# past the gap until the writer repairs it, which takes seconds of heartbeats: a writer that
# exits earlier loses the gap and everything after it (measured: 650-1059 samples of a
# topic, about half the runs, with 1.5 s). Bringup stops the recorder only after the writers.
FINISH_ACK_TIMEOUT_S = 10.0


Axes = tuple[tuple[str, tuple[str, ...]], ...]


@dataclass(frozen=True)
class Topic:
    """One row of the topic table.

    ``axes``: the labelled axes of the value a node publishes on it (its shape is their
    lengths; ``()`` for ``/clock``, whose value is the stamp, and for String topics):
    Odometry ``x13``; Vector3Stamped the meaning of x, y, z; Imu ``e0..e3``, the body rates,
    the specific force; JointState the joint names; Float64MultiArray its layout dimensions.
    ``frame_id``: header.frame_id of a Vector3Stamped.
    """

    name: str  # fully qualified topic name
    type: str  # ROS 2 interface name, "pkg/msg/Type"
    publishers: tuple[str, ...]  # node names that publish it
    subscribers: tuple[str, ...]  # node names that subscribe to it
    qos: Qos
    content: str
    axes: Axes = ()
    frame_id: str = ""

    @property
    def labels(self) -> tuple[str, ...]:
        """The value's flattened column names, row-major (two axes: ``row.col``)."""
        if not self.axes:
            return ()
        if len(self.axes) == 1:
            return self.axes[0][1]
        (_, rows), (_, cols) = self.axes
        return tuple(f"{r}.{c}" for r in rows for c in cols)


def _under(relative: str) -> str:
    return f"{NAMESPACE}/{relative}"


# Every identifier kind tailsitter_wnn_id can run (its factory.CONFIG_MODELS; a test checks
# they agree). The topic table is static, so each has its estimate topic; wnn_id publishes on
# those of the phase's identifiers.run.
IDENTIFIER_NAMES = ("wnn", "wnn_sp", "rls")


IDENTIFIER_ESTIMATE = _under("identifiers/{}/estimate")
"""Template of the per-identifier estimate topics ({} = the identifier's name)."""


def identifier_estimate(name: str) -> str:
    """Topic of identifier ``name``'s estimate y_hat(k): 12 float64 (paper state order)."""
    if name not in IDENTIFIER_NAMES:
        raise KeyError(f"identifier {name!r} has no estimate topic ({', '.join(IDENTIFIER_NAMES)})")
    return IDENTIFIER_ESTIMATE.format(name)


X13_AXES: Axes = (("x13", X13_NAMES),)
AIR_DATA_AXES: Axes = (("air_data", ("Va", "alpha", "beta")),)
IMU_NAMES = ("e0", "e1", "e2", "e3", "p", "q", "r", "ax", "ay", "az")  # rad/s; m/s^2 specific force
SENSITIVITY_AXES: Axes = (("output", STATE_NAMES), ("input", INPUT_NAMES))
Y12_AXES: Axes = (("output", STATE_NAMES),)  # an identifier's error or estimate y_hat (12)
GAIN_AXES: Axes = (("channel", INPUT_NAMES), ("gain", GAIN_NAMES))

_ALL_NODES = GRAPH_NODES
TOPICS: tuple[Topic, ...] = (
    # every node runs with use_sim_time, so each one's TimeSource subscribes /clock (the
    # recorder a second time for the recording)
    Topic("/clock", "rosgraph_msgs/msg/Clock", (SIM,), _ALL_NODES, DATA_QOS,
          "simulated time; every node runs with use_sim_time"),
    Topic(_under("state"), "nav_msgs/msg/Odometry", (SIM,), (RECORDER,), DATA_QOS,
          "true state x13: pose in map_ned, twist in base_link_frd", X13_AXES),
    Topic(_under("state/measured"), "nav_msgs/msg/Odometry", (SIM,), (WNN_ID, AWPID, RECORDER),
          DATA_QOS, "measured state (seeded sensor noise; equals state when noise is off)", X13_AXES),
    Topic(_under("euler"), "geometry_msgs/msg/Vector3Stamped", (SIM,), (RECORDER,), DATA_QOS,
          "roll, pitch, yaw (rad) of the true state", (("euler", ("phi", "theta", "psi")),), WORLD_FRAME),
    Topic(_under("imu"), "sensor_msgs/msg/Imu", (SIM,), (RECORDER,), DATA_QOS,
          "body rates and specific force in base_link_frd", (("imu", IMU_NAMES),)),
    Topic(_under("air_data"), "geometry_msgs/msg/Vector3Stamped", (SIM,), (RECORDER,), DATA_QOS,
          "true air data relative to wind and gusts: x = Va (m/s), y = alpha, z = beta (rad)",
          AIR_DATA_AXES, BODY_FRAME),
    Topic(_under("air_data/measured"), "geometry_msgs/msg/Vector3Stamped", (SIM,),
          (AWPID, RECORDER), DATA_QOS,
          "measured air data (seeded probe noise): x = Va (m/s), y = alpha, z = beta (rad)",
          AIR_DATA_AXES, BODY_FRAME),
    Topic(_under("actuators"), "sensor_msgs/msg/JointState", (AWPID,), (SIM, WNN_ID, RECORDER),
          DATA_QOS, "delta_a delta_e delta_t delta_r; header.stamp = stamp of the state answered",
          (("joint", INPUT_NAMES),)),
    Topic(_under("wnn/estimate"), "nav_msgs/msg/Odometry", (WNN_ID,), (RECORDER,), DATA_QOS,
          "the drive identifier's estimate y_hat(k) of the state", X13_AXES),
    Topic(_under("wnn/sensitivity"), "std_msgs/msg/Float64MultiArray", (WNN_ID,),
          (AWPID, RECORDER), DATA_QOS, "the drive identifier's d(output)/d(input), rows = y12, cols = delta",
          SENSITIVITY_AXES),
    Topic(_under("wnn/error"), "std_msgs/msg/Float64MultiArray", (WNN_ID,), (RECORDER,), DATA_QOS,
          "the drive identifier's error e(k) per identified output", Y12_AXES),
    *(Topic(identifier_estimate(name), "std_msgs/msg/Float64MultiArray", (WNN_ID,), (RECORDER,),
            DATA_QOS, f"identifier {name}'s y_hat(k), exact, output = pn..psi (12)", Y12_AXES)
      for name in IDENTIFIER_NAMES),
    Topic(_under("reference"), "nav_msgs/msg/Odometry", (AWPID,), (RECORDER,), DATA_QOS,
          "the reference the controller tracks at that instant", X13_AXES),
    Topic(_under("wind/estimate"), "geometry_msgs/msg/Vector3Stamped", (AWPID,), (RECORDER,),
          DATA_QOS, "the controller's wind estimate, NED m/s (where the air moves to); stamp of the state",
          (("wind", ("x", "y", "z")),), WORLD_FRAME),
    Topic(_under("awpid/gains"), "std_msgs/msg/Float64MultiArray", (AWPID,), (RECORDER,),
          DATA_QOS, "kp ki kd of each channel, as they adapt", GAIN_AXES),
    Topic(_under("mode"), "std_msgs/msg/String", (AWPID,), (RECORDER,), MODE_QOS,
          "the flight mode (hover, front_transition, fixed_wing, ...) on every change"),
    Topic(_under("events"), "std_msgs/msg/String", _ALL_NODES, (SIM, WNN_ID, RECORDER), EVENTS_QOS,
          "JSON events: ready, phase start/end, identifier counters, rejected input, crash, ..."),
)

BY_NAME = {topic.name: topic for topic in TOPICS}

CLOCK = "/clock"
STATE = _under("state")
STATE_MEASURED = _under("state/measured")
EULER = _under("euler")
IMU = _under("imu")
AIR_DATA = _under("air_data")
AIR_DATA_MEASURED = _under("air_data/measured")
ACTUATORS = _under("actuators")
WNN_ESTIMATE = _under("wnn/estimate")
WNN_SENSITIVITY = _under("wnn/sensitivity")
WNN_ERROR = _under("wnn/error")
REFERENCE = _under("reference")
AWPID_GAINS = _under("awpid/gains")
WIND_ESTIMATE = _under("wind/estimate")
EVENTS = _under("events")
MODE = _under("mode")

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
