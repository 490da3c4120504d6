"""The one table of the ROS 2 graph: every topic, its type, publisher, subscribers and QoS.

ROS-free on purpose: the recorder, the bag writer, the benchmarks and the tests read the same
table. ``tailsitter_sim.ros_io`` turns the QoS entries into ``rclpy.qos.QoSProfile`` objects.
Topic names follow DESIGN.md section 4 (all under ``/tailsitter``, plus ``/clock``); the one
addition is ``state/measured`` (see docs/ros.md, "Deviations").
"""
from dataclasses import dataclass

NAMESPACE = "/tailsitter"

# Node names (no namespace; their topics are absolute).
SIM = "sim"
WNN_ID = "wnn_id"
AWPID = "awpid"
RECORDER = "recorder"
GRAPH_NODES = (SIM, WNN_ID, AWPID, RECORDER)

# Frame ids (DESIGN.md section 3).
WORLD_FRAME = "map_ned"
BODY_FRAME = "base_link_frd"


@dataclass(frozen=True)
class Qos:
    """A QoS profile in rosbag2's vocabulary (metadata.yaml version 9 spelling)."""

    reliability: str  # "reliable" | "best_effort"
    durability: str  # "volatile" | "transient_local"
    history: str  # "keep_last" | "keep_all"
    depth: int


# Lockstep data: reliable, volatile, deep enough that the recorder never loses a sample while it
# catches up (about 1 s of steps at 1000 steps/s).
DATA_QOS = Qos(reliability="reliable", durability="volatile", history="keep_last", depth=1000)
# Events are rare and a late joiner (a `ros2 topic echo` started after the phase began, the
# sim waiting for the other nodes' "ready") must still see them.
EVENTS_QOS = Qos(reliability="reliable", durability="transient_local", history="keep_last", depth=100)


@dataclass(frozen=True)
class Topic:
    """One row of the topic table."""

    name: str  # fully qualified topic name
    type: str  # ROS 2 interface name, "pkg/msg/Type"
    publishers: tuple[str, ...]  # node names that publish it
    subscribers: tuple[str, ...]  # node names that subscribe to it
    qos: Qos
    content: str


def _under(relative: str) -> str:
    return f"{NAMESPACE}/{relative}"


_ALL_NODES = GRAPH_NODES
TOPICS: tuple[Topic, ...] = (
    # every node runs with use_sim_time, so each one's TimeSource subscribes /clock (the
    # recorder a second time for the recording)
    Topic("/clock", "rosgraph_msgs/msg/Clock", (SIM,), _ALL_NODES, DATA_QOS,
          "simulated time; every node runs with use_sim_time"),
    Topic(_under("state"), "nav_msgs/msg/Odometry", (SIM,), (RECORDER,), DATA_QOS,
          "true state x13: pose in map_ned, twist in base_link_frd"),
    Topic(_under("state/measured"), "nav_msgs/msg/Odometry", (SIM,), (WNN_ID, AWPID, RECORDER),
          DATA_QOS, "measured state (seeded sensor noise; equals state when noise is off)"),
    Topic(_under("euler"), "geometry_msgs/msg/Vector3Stamped", (SIM,), (RECORDER,), DATA_QOS,
          "roll, pitch, yaw (rad) of the true state"),
    Topic(_under("imu"), "sensor_msgs/msg/Imu", (SIM,), (RECORDER,), DATA_QOS,
          "body rates and specific force in base_link_frd"),
    Topic(_under("actuators"), "sensor_msgs/msg/JointState", (AWPID,), (SIM, WNN_ID, RECORDER),
          DATA_QOS, "delta_a delta_e delta_t delta_r; header.stamp = stamp of the state answered"),
    Topic(_under("wnn/estimate"), "nav_msgs/msg/Odometry", (WNN_ID,), (RECORDER,), DATA_QOS,
          "the identifier's estimate y_hat(k) of the state"),
    Topic(_under("wnn/sensitivity"), "std_msgs/msg/Float64MultiArray", (WNN_ID,),
          (AWPID, RECORDER), DATA_QOS, "d(output)/d(input), rows = y12 names, cols = delta names"),
    Topic(_under("wnn/error"), "std_msgs/msg/Float64MultiArray", (WNN_ID,), (RECORDER,), DATA_QOS,
          "identification error e(k) per identified output"),
    Topic(_under("reference"), "nav_msgs/msg/Odometry", (AWPID,), (RECORDER,), DATA_QOS,
          "the reference the controller tracks at that instant"),
    Topic(_under("awpid/gains"), "std_msgs/msg/Float64MultiArray", (AWPID,), (RECORDER,),
          DATA_QOS, "kp ki kd of each channel, as they adapt"),
    Topic(_under("events"), "std_msgs/msg/String", _ALL_NODES, (SIM, RECORDER), EVENTS_QOS,
          "JSON events: ready, phase start/end, rejected input, lockstep timeout, crash"),
)

BY_NAME = {topic.name: topic for topic in TOPICS}

CLOCK = "/clock"
STATE = _under("state")
STATE_MEASURED = _under("state/measured")
EULER = _under("euler")
IMU = _under("imu")
ACTUATORS = _under("actuators")
WNN_ESTIMATE = _under("wnn/estimate")
WNN_SENSITIVITY = _under("wnn/sensitivity")
WNN_ERROR = _under("wnn/error")
REFERENCE = _under("reference")
AWPID_GAINS = _under("awpid/gains")
EVENTS = _under("events")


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
