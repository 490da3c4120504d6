"""Everything that touches rclpy message objects: conversions, QoS, events, node lifecycle.

The one module that builds or reads ROS messages (docs/architecture.md). Conversions are
float64 end to end, so ``x13 -> Odometry -> x13`` and every array round trip is exact, which
is what makes a lockstep graph run bit-identical to the in-process runner.

Conventions (docs/architecture.md and docs/ros.md):

- ``nav_msgs/Odometry``: header.frame_id ``map_ned``, child_frame_id ``base_link_frd``;
  pose.position = (pn, pe, pd) in m; pose.orientation (x, y, z, w) = (e1, e2, e3, e0), the
  attitude of ``base_link_frd`` in ``map_ned``; twist.linear = (u, v, w) m/s and
  twist.angular = (p, q, r) rad/s, both in ``base_link_frd``.
- ``sensor_msgs/JointState`` actuators: names ``delta_a delta_e delta_t delta_r``, positions in
  rad / throttle 0..1, header.stamp = the stamp of the state the command answers.
- ``std_msgs/Float64MultiArray``: row-major, one layout dimension per axis whose label is
  ``axis=name1,name2,...`` (e.g. ``output=pn,pe,...`` x ``input=delta_a,...``).
- Stamps are sim time in integer nanoseconds (``stamp_ns`` / ``to_stamp``).
- ``std_msgs/String`` events carry one JSON object: ``{"kind", "node", "t", ...}``.
"""
from __future__ import annotations

import array
import json
import os
import signal
import struct
import sys
import time
from collections.abc import Callable, Collection, Sequence
from functools import lru_cache

import numpy as np
import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray, Header, MultiArrayDimension, String

from . import topics
from ..frames import INPUT_NAMES

NS_PER_S = 1_000_000_000
ACK_POLL_S = 0.1

_RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {"volatile": DurabilityPolicy.VOLATILE,
               "transient_local": DurabilityPolicy.TRANSIENT_LOCAL}
_HISTORY = {"keep_last": HistoryPolicy.KEEP_LAST, "keep_all": HistoryPolicy.KEEP_ALL}

MESSAGE_TYPES = {
    "rosgraph_msgs/msg/Clock": Clock,
    "nav_msgs/msg/Odometry": Odometry,
    "geometry_msgs/msg/Vector3Stamped": Vector3Stamped,
    "sensor_msgs/msg/Imu": Imu,
    "sensor_msgs/msg/JointState": JointState,
    "std_msgs/msg/Float64MultiArray": Float64MultiArray,
    "std_msgs/msg/String": String,
}


def qos_profile(qos: topics.Qos) -> QoSProfile:
    """The rclpy QoS profile of a topic-table entry."""
    return QoSProfile(reliability=_RELIABILITY[qos.reliability],
                      durability=_DURABILITY[qos.durability],
                      history=_HISTORY[qos.history], depth=qos.depth)


def message_type(topic_name: str):
    """The rclpy message class of a table topic."""
    return MESSAGE_TYPES[topics.topic(topic_name).type]


# --- time -------------------------------------------------------------------------------------

def to_stamp(t_ns: int) -> Time:
    sec, nanosec = divmod(int(t_ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def stamp_ns(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def stamp_of_step(k: int, rate_hz: float) -> int:
    """Stamp (ns) of step k: round(k / rate_hz * 1e9); :func:`step_time` inverts it exactly."""
    return round(k * NS_PER_S / rate_hz)


def step_of_stamp(stamp_ns: int, rate_hz: float) -> int:
    """The step k stamped ``stamp_ns`` (inverse of :func:`stamp_of_step`)."""
    return round(stamp_ns * rate_hz / NS_PER_S)


def step_time(stamp_ns: int, rate_hz: float) -> float:
    """The simulator's time of the step stamped ``stamp_ns``: k / rate_hz, as Simulator.t."""
    return step_of_stamp(stamp_ns, rate_hz) / rate_hz


def duration(seconds: float) -> Duration:
    return Duration(nanoseconds=int(seconds * NS_PER_S))


def wait_for_acks(publishers, timeout_s: float,
                  give_up: Callable[[], bool] = lambda: False) -> list[str]:
    """Wait until every reliable reader has acknowledged each publisher's samples, within one
    overall deadline of ``timeout_s`` (wall s) or until ``give_up()`` (polled every
    ACK_POLL_S); return the topics still unacknowledged.

    A node must not destroy a publisher while a reader lags (a recorder stalled by load):
    the samples the reader has not received yet would be lost with the writer's history, and
    with them every later sample, which a reliable reader holds back until the gap is repaired.
    """
    deadline = time.monotonic() + timeout_s
    pending = list(publishers)
    while pending:
        still = []
        for i, pub in enumerate(pending):
            left = deadline - time.monotonic()
            if left <= 0.0 or give_up():
                return [p.topic_name for p in still + pending[i:]]
            if not pub.wait_for_all_acked(duration(min(ACK_POLL_S / len(pending), left))):
                still.append(pub)
        pending = still
    return []


def steady_clock() -> RosClock:
    """The wall clock for timers that must run whatever the sim time does (use_sim_time)."""
    return RosClock(clock_type=ClockType.STEADY_TIME)


def clock_message(t_ns: int) -> Clock:
    """For nodes of your own; the sim publishes :func:`clock_cdr` (same bytes)."""
    return Clock(clock=to_stamp(t_ns))


def clock_cdr(t_ns: int) -> bytes:
    """:func:`clock_message` as serialized CDR bytes: encapsulation, sec, nanosec."""
    return _CDR_LE + _STAMP.pack(*divmod(int(t_ns), NS_PER_S))


# --- state ------------------------------------------------------------------------------------

def odometry_from_x13(x13: np.ndarray, t_ns: int) -> Odometry:
    """x13 = [pn pe pd u v w e0 e1 e2 e3 p q r] -> Odometry stamped ``t_ns`` (exact).

    For nodes of your own; the project's nodes publish :func:`odometry_cdr` (the same message).
    """
    x = x13.tolist() if isinstance(x13, np.ndarray) else [float(v) for v in x13]
    msg = Odometry()
    msg.header.stamp = to_stamp(t_ns)
    msg.header.frame_id = topics.WORLD_FRAME
    msg.child_frame_id = topics.BODY_FRAME
    pose, twist = msg.pose.pose, msg.twist.twist
    pose.position.x, pose.position.y, pose.position.z = x[0], x[1], x[2]
    twist.linear.x, twist.linear.y, twist.linear.z = x[3], x[4], x[5]
    q = pose.orientation
    q.w, q.x, q.y, q.z = x[6], x[7], x[8], x[9]
    twist.angular.x, twist.angular.y, twist.angular.z = x[10], x[11], x[12]
    return msg


def x13_from_odometry(msg: Odometry) -> np.ndarray:
    """Inverse of :func:`odometry_from_x13` (exact); the nodes use :func:`x13_from_odometry_cdr`."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    return np.array([p.x, p.y, p.z, v.x, v.y, v.z, q.w, q.x, q.y, q.z, w.x, w.y, w.z])


# Hot path: the nodes exchange Odometry as CDR bytes (raw subscriptions, ``publish(bytes)``).
# rclpy's conversion of an Odometry costs about 45 us to serialize and 140 us to deserialize
# (its two 36-double covariances become numpy arrays); these two functions do the same in a
# few microseconds, bit for bit (tests/ros/test_ros_io.py checks them against rclpy).
_STAMP = struct.Struct("<iI")
_CDR_LE = b"\x00\x01\x00\x00"  # encapsulation header: little-endian plain CDR
_U32 = struct.Struct("<I")
_POSE = struct.Struct("<7d")  # position x y z, orientation x y z w
_TWIST = struct.Struct("<6d")  # linear x y z, angular x y z
_TWIST_AT = 7 + 36  # doubles from position.x to twist.linear.x (pose covariance between)


def cdr_stamp_ns(cdr: bytes) -> int:
    """The first field of a serialized message, a builtin_interfaces/Time, in ns: the header
    stamp of every stamped type, the value of a Clock (little-endian CDR only)."""
    if cdr[:2] != b"\x00\x01":
        raise ValueError("only little-endian CDR (encapsulation 0x0001) is supported")
    sec, nanosec = _STAMP.unpack_from(cdr, 4)
    return sec * NS_PER_S + nanosec


def _cdr_align(offset: int, size: int) -> int:
    """Align ``offset`` (from the start of the buffer) in a CDR payload that starts at 4."""
    return offset + (-(offset - 4)) % size


def _doubles_at(cdr: bytes, strings: int) -> int:
    """Offset of the first double after the stamp and ``strings`` strings (Odometry: 2,
    header.frame_id and child_frame_id, then pose.pose.position.x; Vector3Stamped: 1)."""
    offset = 12
    for _ in range(strings):
        offset = _cdr_align(offset, 4)
        offset += 4 + _U32.unpack_from(cdr, offset)[0]
    return _cdr_align(offset, 8)


def _template(msg, strings: int) -> tuple[bytes, int]:
    """(rclpy's CDR of ``msg`` with the alignment padding after its first ``strings`` strings
    zeroed, offset of the first double after them). rclpy leaves that padding as it finds it
    in memory, so every process would publish (and record) different bytes."""
    cdr = bytearray(serialize_message(msg))
    offset = 12
    for _ in range(strings):
        aligned = _cdr_align(offset, 4)
        cdr[offset:aligned] = bytes(aligned - offset)
        offset = aligned + 4 + _U32.unpack_from(cdr, aligned)[0]
    at = _cdr_align(offset, 8)
    cdr[offset:at] = bytes(at - offset)
    return bytes(cdr), at


@lru_cache(maxsize=4)
def _odometry_template(frame_id: str, child_frame_id: str) -> tuple[bytes, int]:
    return _template(Odometry(child_frame_id=child_frame_id, header=Header(frame_id=frame_id)), 2)


def odometry_cdr(x13: np.ndarray, t_ns: int) -> bytes:
    """:func:`odometry_from_x13` as serialized CDR bytes, ready for ``publish``."""
    template, at = _odometry_template(topics.WORLD_FRAME, topics.BODY_FRAME)
    x = x13.tolist() if isinstance(x13, np.ndarray) else [float(v) for v in x13]
    cdr = bytearray(template)
    _STAMP.pack_into(cdr, 4, *divmod(int(t_ns), NS_PER_S))
    _POSE.pack_into(cdr, at, x[0], x[1], x[2], x[7], x[8], x[9], x[6])
    _TWIST.pack_into(cdr, at + 8 * _TWIST_AT, x[3], x[4], x[5], x[10], x[11], x[12])
    return bytes(cdr)


def x13_from_odometry_cdr(cdr: bytes) -> tuple[int, np.ndarray]:
    """(stamp ns, x13) of a serialized Odometry: :func:`x13_from_odometry` without rclpy."""
    stamp = cdr_stamp_ns(cdr)
    at = _doubles_at(cdr, 2)
    px, py, pz, qx, qy, qz, qw = _POSE.unpack_from(cdr, at)
    vx, vy, vz, wx, wy, wz = _TWIST.unpack_from(cdr, at + 8 * _TWIST_AT)
    return stamp, np.array([px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz])


def vector3_stamped(values: np.ndarray, t_ns: int, frame_id: str) -> Vector3Stamped:
    """Three float64 values (x, y, z) stamped ``t_ns`` (exact).

    For nodes of your own; the project's nodes publish :func:`vector3_stamped_cdr` (the same
    message).
    """
    msg = Vector3Stamped()
    msg.header.stamp = to_stamp(t_ns)
    msg.header.frame_id = frame_id
    msg.vector.x, msg.vector.y, msg.vector.z = (float(v) for v in values)
    return msg


# The same hot path for Vector3Stamped (rclpy: about 35 us to serialize, 70 us to deserialize
# one here under load; these: a few microseconds, bit for bit).
_VECTOR3 = struct.Struct("<3d")


@lru_cache(maxsize=4)
def _vector3_template(frame_id: str) -> tuple[bytes, int]:
    return _template(Vector3Stamped(header=Header(frame_id=frame_id)), 1)


def vector3_stamped_cdr(values: np.ndarray, t_ns: int, frame_id: str) -> bytes:
    """:func:`vector3_stamped` as serialized CDR bytes, ready for ``publish``."""
    template, at = _vector3_template(frame_id)
    cdr = bytearray(template)
    _STAMP.pack_into(cdr, 4, *divmod(int(t_ns), NS_PER_S))
    _VECTOR3.pack_into(cdr, at, *(float(v) for v in values))
    return bytes(cdr)


def values_from_vector3_stamped_cdr(cdr: bytes) -> tuple[int, np.ndarray]:
    """(stamp ns, [x y z]) of a serialized Vector3Stamped, without rclpy."""
    return cdr_stamp_ns(cdr), np.array(_VECTOR3.unpack_from(cdr, _doubles_at(cdr, 1)))


def imu_message(e: np.ndarray, rates: np.ndarray, specific_force: np.ndarray, t_ns: int) -> Imu:
    """Attitude ``e`` (e0..e3), body rates (rad/s) and specific force (m/s^2), base_link_frd.

    For nodes of your own; the sim publishes :func:`imu_cdr` (the same message)."""
    msg = Imu()
    msg.header.stamp = to_stamp(t_ns)
    msg.header.frame_id = topics.BODY_FRAME
    o = msg.orientation
    o.w, o.x, o.y, o.z = (float(v) for v in e)
    w, a = msg.angular_velocity, msg.linear_acceleration
    w.x, w.y, w.z = (float(v) for v in rates)
    a.x, a.y, a.z = (float(v) for v in specific_force)
    return msg


# The same hot path for Imu (zero covariances: the doubles sit at fixed offsets after the
# header) and, below, JointState: rclpy's conversion of each costs tens of microseconds.
_QUATERNION_XYZW = struct.Struct("<4d")
_RATES_AT, _FORCE_AT = 4 + 9, 4 + 9 + 3 + 9  # doubles from orientation.x (covariances between)


@lru_cache(maxsize=1)
def _imu_template() -> tuple[bytes, int]:
    return _template(Imu(header=Header(frame_id=topics.BODY_FRAME)), 1)


def imu_cdr(e: np.ndarray, rates: np.ndarray, specific_force: np.ndarray, t_ns: int) -> bytes:
    """:func:`imu_message` as serialized CDR bytes, ready for ``publish``."""
    return imu_values_cdr(np.concatenate((e, rates, specific_force)), t_ns)


def imu_values_cdr(values: np.ndarray, t_ns: int) -> bytes:
    """:func:`imu_cdr` of the 10 values ``e0..e3``, the body rates, the specific force (the
    ``imu`` row's axes)."""
    e0, e1, e2, e3, p, q, r, ax, ay, az = np.asarray(values, dtype=np.float64).tolist()
    template, at = _imu_template()
    cdr = bytearray(template)
    _STAMP.pack_into(cdr, 4, *divmod(int(t_ns), NS_PER_S))
    _QUATERNION_XYZW.pack_into(cdr, at, e1, e2, e3, e0)
    _VECTOR3.pack_into(cdr, at + 8 * _RATES_AT, p, q, r)
    _VECTOR3.pack_into(cdr, at + 8 * _FORCE_AT, ax, ay, az)
    return bytes(cdr)


def specific_force_from_imu_cdr(cdr: bytes) -> tuple[int, np.ndarray]:
    """(stamp ns, specific force [ax ay az] m/s^2) of a serialized Imu of :func:`imu_values_cdr`, without rclpy."""
    return cdr_stamp_ns(cdr), np.array(_VECTOR3.unpack_from(cdr, _doubles_at(cdr, 1) + 8 * _FORCE_AT))


# --- actuators --------------------------------------------------------------------------------

def actuators_message(command: np.ndarray, t_ns: int) -> JointState:
    """delta = [delta_a delta_e delta_t delta_r] answering the state stamped ``t_ns``.

    For nodes of your own; awpid publishes :func:`actuators_cdr` (the same message)."""
    msg = JointState()
    msg.header.stamp = to_stamp(t_ns)
    msg.name = list(INPUT_NAMES)
    msg.position = array.array("d", np.asarray(command, dtype=np.float64).tobytes())
    return msg


# JointState as the project's nodes send it (names in INPUT_NAMES order, four positions, no
# velocity or effort) is a constant layout: stamp; frame_id "" and the names; the four
# float64 positions; two empty sequences. Anything else (another publisher's order or extra
# fields, or rclpy's bytes, whose padding is not zeroed) goes through rclpy and
# command_from_actuators.
_COMMAND = struct.Struct("<4d")


def _cdr_string(text: str) -> bytes:
    """A CDR string at a 4-aligned offset: uint32 length with the NUL, bytes, zero padding."""
    data = text.encode() + b"\x00"
    return _U32.pack(len(data)) + data + b"\x00" * (-len(data) % 4)


@lru_cache(maxsize=4)
def _actuators_template(names: tuple[str, ...] = INPUT_NAMES) -> tuple[bytes, bytes]:
    """(bytes from after the stamp to the positions, bytes after them) of a JointState
    naming ``names``."""
    middle = (_cdr_string("") + _U32.pack(len(names))
              + b"".join(_cdr_string(name) for name in names) + _U32.pack(len(names)))
    middle += b"\x00" * (_cdr_align(12 + len(middle), 8) - 12 - len(middle))
    return middle, _U32.pack(0) + _U32.pack(0)


def joint_state_cdr(positions: np.ndarray, t_ns: int, names: tuple[str, ...]) -> bytes:
    """A JointState naming ``names`` with ``positions`` (float64) and no velocity or effort,
    as serialized CDR bytes (what rclpy sends, with the padding zeroed)."""
    middle, tail = _actuators_template(names)
    values = np.ascontiguousarray(positions, dtype="<f8")
    if values.shape != (len(names),):
        raise ValueError(f"{values.shape} positions for the {len(names)} joints {names}")
    return _CDR_LE + _STAMP.pack(*divmod(int(t_ns), NS_PER_S)) + middle + values.tobytes() + tail


def actuators_cdr(command: np.ndarray, t_ns: int) -> bytes:
    """:func:`actuators_message` as serialized CDR bytes, ready for ``publish``."""
    return joint_state_cdr(command, t_ns, INPUT_NAMES)


def stamp_and_command_from_actuators_cdr(cdr: bytes) -> tuple[int, np.ndarray]:
    """(stamp ns, delta) of a serialized JointState: the constant layout of
    :func:`actuators_cdr` without rclpy, any other through :func:`command_from_actuators`
    (ValueError naming what is wrong)."""
    middle, tail = _actuators_template()
    at = 12 + len(middle)
    if (len(cdr) == at + _COMMAND.size + len(tail) and cdr.startswith(_CDR_LE)
            and cdr[12:at] == middle and cdr.endswith(tail)):
        return cdr_stamp_ns(cdr), np.array(_COMMAND.unpack_from(cdr, at))
    msg = deserialize_message(cdr, JointState)
    return stamp_ns(msg.header.stamp), command_from_actuators(msg)


def _stamp_or_zero(cdr: bytes) -> int:
    """The stamp that names a rejected message, 0 when not even that can be read."""
    try:
        return cdr_stamp_ns(cdr)
    except (ValueError, struct.error):
        return 0


def command_from_actuators(msg: JointState) -> np.ndarray:
    """delta from a JointState, reordered by name; ValueError naming what is wrong.

    Non-finite values are returned as they are: rejecting them (and saying so on the events
    topic) is the receiving node's decision.
    """
    if len(msg.name) != len(INPUT_NAMES) or set(msg.name) != set(INPUT_NAMES):
        raise ValueError(f"actuators: names {list(msg.name)} are not {list(INPUT_NAMES)}")
    if len(msg.position) != len(msg.name):
        raise ValueError(f"actuators: {len(msg.position)} positions for {len(msg.name)} names")
    by_name = dict(zip(msg.name, msg.position))
    return np.array([by_name[n] for n in INPUT_NAMES], dtype=np.float64)


# --- arrays -----------------------------------------------------------------------------------

def multiarray(values: np.ndarray, axes: Sequence[tuple[str, Sequence[str]]]) -> Float64MultiArray:
    """Row-major Float64MultiArray with one labelled dimension ``axis=names`` per axis."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    shape = tuple(len(names) for _, names in axes)
    if values.shape != shape:
        raise ValueError(f"array of shape {values.shape} does not match labelled axes {shape}")
    msg = Float64MultiArray()
    stride = int(np.prod(shape))
    for axis, names in axes:
        msg.layout.dim.append(MultiArrayDimension(label=f"{axis}={','.join(names)}",
                                                  size=len(names), stride=stride))
        stride //= len(names)
    msg.data = array.array("d", values.tobytes())
    return msg


def array_from_multiarray(msg: Float64MultiArray) -> np.ndarray:
    """Inverse of :func:`multiarray`: the values shaped by the layout dimensions."""
    shape = tuple(d.size for d in msg.layout.dim)
    return np.frombuffer(msg.data, dtype=np.float64).reshape(shape).copy()


# Hot path: the data is a Float64MultiArray's last field, so with the layout fixed by the axes
# the CDR bytes are a constant prefix and the float64 values (rclpy: about 18 us to serialize
# and 39 us to deserialize a 12 x 4 one; this: under a microsecond, bit for bit).
@lru_cache(maxsize=8)
def _multiarray_prefix(axes: tuple) -> tuple[bytes, tuple[int, ...]]:
    shape = tuple(len(names) for _, names in axes)
    size = int(np.prod(shape))
    cdr = serialize_message(multiarray(np.zeros(shape), axes))
    return cdr[:len(cdr) - 8 * size], shape


def multiarray_cdr(values: np.ndarray, axes: Sequence[tuple[str, Sequence[str]]]) -> bytes:
    """:func:`multiarray` as serialized CDR bytes, ready for ``publish``."""
    prefix, shape = _multiarray_prefix(tuple(axes))
    values = np.ascontiguousarray(values, dtype="<f8")
    if values.shape != shape:
        raise ValueError(f"array of shape {values.shape} does not match labelled axes {shape}")
    return prefix + values.tobytes()


def array_from_multiarray_cdr(cdr: bytes, axes: Sequence[tuple[str, Sequence[str]]]) -> np.ndarray:
    """The values of a serialized Float64MultiArray laid out as :func:`multiarray` lays out
    ``axes``; ValueError for any other layout (labels, sizes or length)."""
    prefix, shape = _multiarray_prefix(tuple(axes))
    if len(cdr) != len(prefix) + 8 * int(np.prod(shape)) or not cdr.startswith(prefix):
        raise ValueError(f"Float64MultiArray is not laid out as {[axis for axis, _ in axes]} "
                         f"{shape} (little-endian CDR)")
    return np.frombuffer(cdr, dtype="<f8", offset=len(prefix)).reshape(shape).copy()




# --- any table topic ---------------------------------------------------------------------------

_ENCODERS: dict[str, Callable[[topics.Topic, object, int], bytes]] = {
    "rosgraph_msgs/msg/Clock": lambda row, value, t_ns: clock_cdr(t_ns),
    "nav_msgs/msg/Odometry": lambda row, value, t_ns: odometry_cdr(value, t_ns),
    "geometry_msgs/msg/Vector3Stamped":
        lambda row, value, t_ns: vector3_stamped_cdr(value, t_ns, row.frame_id),
    "sensor_msgs/msg/Imu": lambda row, value, t_ns: imu_values_cdr(value, t_ns),
    "sensor_msgs/msg/JointState": lambda row, value, t_ns: joint_state_cdr(value, t_ns, row.labels),
    "std_msgs/msg/Float64MultiArray": lambda row, value, t_ns: multiarray_cdr(value, row.axes),
    "std_msgs/msg/String": lambda row, value, t_ns: serialize_message(String(data=str(value))),
}
"""Message type -> (row, value, stamp ns) -> CDR bytes, as the row's ``axes`` and ``frame_id``
lay the value out (topics.Topic)."""


def encode(topic: str | topics.Topic, value, t_ns: int) -> bytes:
    """``value`` as the serialized message of ``topic`` (a table topic's name, or a row of
    ``topics.rows``), stamped ``t_ns`` (where the type has a stamp): laid out by the row's
    ``axes`` and ``frame_id``."""
    row = topics.topic(topic) if isinstance(topic, str) else topic
    return _ENCODERS[row.type](row, value, t_ns)


# --- events -----------------------------------------------------------------------------------

def event_message(kind: str, node: str, t_s: float | None, **detail) -> String:
    """One JSON event: ``kind`` (ready, phase_start, phase_end, rejected_input, ...) at sim
    time ``t_s`` (s, exact float; None before the clock starts)."""
    body = {"kind": kind, "node": node, "t": t_s, **detail}
    return String(data=json.dumps(body, sort_keys=True))


def parse_event(msg: String) -> dict:
    return json.loads(msg.data)


# --- node plumbing shared by the four nodes ---------------------------------------------------

class GraphNode(Node):
    """A tailsitter node: table endpoints, events, the ready handshake, a clean finish.

    The node has a publisher for every table row that names it a publisher and publishes a
    value on one with :meth:`publish` (the message laid out as the row declares); subscribers
    are created through :meth:`subscription` (QoS from the topic table). Subclasses call
    :meth:`start_ready_check`, which polls until every endpoint has matched the peers the
    table expects among the ``graph_nodes`` parameter, and complete
    :attr:`finished` with an exit code to end the process. Once every parameter is declared,
    a node calls :meth:`declare_read_only` (awpid and wnn_id through ``live.LiveParameters``,
    which keeps their live parameters writable).
    """

    def __init__(self, name: str, **kwargs) -> None:
        super().__init__(name, automatically_declare_parameters_from_overrides=True, **kwargs)
        self.graph_nodes = tuple(self.param("graph_nodes", list(topics.GRAPH_NODES)))
        self.finished = Future()
        self.rejected_inputs = 0
        self.ready = False
        self.hurry = False  # set by SIGTERM (or a second signal): finish without waiting
        self._endpoints: dict[tuple[str, str], object] = {}
        for row in topics.published_by(name):
            self.publisher(row.name)
        self._events = self.publisher(topics.EVENTS)  # every node's, in the table or not
        self._ready_timer = None

    def param(self, name: str, default):
        """Value of parameter ``name``: the params-file / ``-p`` override, else ``default``
        (declared either way, so ``ros2 param list`` shows it)."""
        if not self.has_parameter(name):
            self.declare_parameter(name, default)
        return self.get_parameter(name).value

    def declare_read_only(self, live: Collection[str] = ()) -> None:
        """Declare every parameter read-only but ``live`` and ``use_sim_time`` (which rclpy
        handles), once the node has declared them all: ``ros2 param set`` then answers
        "Trying to set a read-only parameter". Those from the params file were declared
        automatically, writable; each is declared again with the same value."""
        keep = {*live, "use_sim_time"}
        for name in self.list_parameters([], 0).names:
            if name in keep or self.describe_parameter(name).read_only:
                continue
            value = self.get_parameter(name).value
            self.undeclare_parameter(name)
            self.declare_parameter(name, value, ParameterDescriptor(read_only=True))

    def publisher(self, topic_name: str):
        """The publisher of table topic ``topic_name`` (created once, QoS from the table; every
        row that names this node as a publisher has one from the start)."""
        pub = self._endpoints.get(("pub", topic_name))
        if pub is None:
            row = topics.topic(topic_name)
            pub = self.create_publisher(message_type(topic_name), topic_name, qos_profile(row.qos))
            self._endpoints[("pub", topic_name)] = pub
        return pub

    def publish(self, topic_name: str, value, t_ns: int) -> None:
        """Publish ``value`` (stamp ``t_ns``) on table topic ``topic_name`` as its row declares
        the message (:func:`encode`): what a node does with each signal it produces."""
        self._endpoints[("pub", topic_name)].publish(encode(topic_name, value, t_ns))

    def subscription(self, topic_name: str, callback: Callable, *, raw: bool = False):
        row = topics.topic(topic_name)
        sub = self.create_subscription(message_type(topic_name), topic_name, callback,
                                       qos_profile(row.qos), raw=raw)
        self._endpoints[("sub", topic_name)] = sub
        return sub

    def accepted_command(self, cdr: bytes) -> tuple[int, np.ndarray | None]:
        """(stamp ns, command) of a serialized actuators message (a raw subscription);
        command None when it is rejected (bad names or non-finite values: counted, a
        ``rejected_input`` event, a warning)."""
        decoded = self.decoded(topics.ACTUATORS, stamp_and_command_from_actuators_cdr, cdr)
        if decoded is None:
            return _stamp_or_zero(cdr), None
        stamp, command = decoded
        if not np.all(np.isfinite(command)):
            self._reject(topics.ACTUATORS, stamp, f"non-finite command {command.tolist()}")
            return stamp, None
        return stamp, command

    def decoded(self, topic_name: str, decode: Callable[[bytes], object], cdr: bytes):
        """``decode(cdr)`` of a raw subscription's message, or None when it cannot be decoded
        (a foreign publisher's truncated or garbled bytes, or other names than the project's:
        counted, a ``rejected_input`` event, a warning), so that bad input does not end the
        node."""
        try:
            return decode(cdr)
        except (ValueError, RuntimeError, struct.error) as exc:  # RuntimeError: rclpy's RMWError
            self._reject(topic_name, _stamp_or_zero(cdr), f"cannot decode: {exc}")
            return None

    def _reject(self, topic_name: str, stamp: int, why: str) -> None:
        self.rejected_inputs += 1
        self.event("rejected_input", stamp / NS_PER_S, topic=topic_name, reason=why,
                   count=self.rejected_inputs)
        self.get_logger().warning(f"rejected {topic_name} message stamped {stamp} ns: {why}")

    def event(self, kind: str, t_s: float | None = None, **detail) -> None:
        self._events.publish(event_message(kind, self.get_name(), t_s, **detail))

    def required_param(self, name: str):
        """Value of a parameter that has no default; ValueError naming it when missing."""
        if not self.has_parameter(name):
            raise ValueError(f"parameter {name!r} is required (set it in the params file)")
        return self.get_parameter(name).value

    def start_ready_check(self, period_s: float = 0.02) -> None:
        """Poll matching on a wall-clock timer until :meth:`unmatched` is empty, then
        publish a ``ready`` event and call :meth:`on_ready`."""
        self._ready_timer = self.create_timer(period_s, self._poll_ready, clock=steady_clock())

    def unmatched(self) -> list[str]:
        """Endpoints that have matched fewer peers than the topic table expects."""
        missing = []
        for (kind, name), need in topics.expected_matches(self.get_name(), self.graph_nodes).items():
            endpoint = self._endpoints.get((kind, name))
            if endpoint is None:
                continue
            have = (endpoint.get_subscription_count() if kind == "pub"
                    else endpoint.get_publisher_count())
            if have < need:
                missing.append(f"{kind} {name}: {have}/{need}")
        return missing

    def _poll_ready(self) -> None:
        if self.unmatched():
            return
        self.destroy_timer(self._ready_timer)
        self._ready_timer = None
        self.ready = True
        self.event("ready")
        print(f"{self.get_name()}: ready", flush=True)
        self.on_ready()

    def on_ready(self) -> None:
        """Called once every endpoint has matched; the default does nothing."""

    def finish(self, executor) -> None:
        """Called after spinning stops (signal or :attr:`finished`), with the executor still
        usable for a last drain; release resources here. The default lets a lagging reader
        take this node's last samples (up to ``topics.FINISH_ACK_TIMEOUT_S``, unless
        :attr:`hurry`) and says on stderr which topics it could not."""
        pending = wait_for_acks(list(self.publishers), topics.FINISH_ACK_TIMEOUT_S,
                                lambda: self.hurry)
        if pending:  # a reader (the recorder) still lags: the run's check names what it lost
            print(f"{self.get_name()}: not acknowledged within {topics.FINISH_ACK_TIMEOUT_S} s"
                  f"{' (cut short)' if self.hurry else ''}: {', '.join(pending)}",
                  file=sys.stderr, flush=True)

    def end(self, code: int) -> None:
        if not self.finished.done():
            self.finished.set_result(code)


def run(node_factory: Callable[[], GraphNode], args: list[str] | None = None) -> int:
    """Init rclpy, spin ``node_factory()`` until it ends or SIGINT/SIGTERM, finish, exit code.

    The executor is rclpy's ``EventsExecutor`` (about 1.8x the steps/s of the default one on
    the bare ring); ``TAILSITTER_EXECUTOR=single`` selects ``SingleThreadedExecutor``.

    rclpy's own signal handlers are disabled so that a signal only sets a flag: the node's
    :meth:`GraphNode.finish` still runs with a live context (the recorder drains and closes
    its bag) and the process exits without a traceback (code 0 on a signal). SIGINT asks for
    a graceful finish (lagging readers may catch up); SIGTERM, or a second signal, sets
    :attr:`GraphNode.hurry` and ends that wait.
    """
    rclpy.init(args=args if args is not None else sys.argv,
               signal_handler_options=SignalHandlerOptions.NO)
    stop = {"signal": None, "node": None}

    def on_signal(signum, _frame):
        if stop["node"] is not None and (signum == signal.SIGTERM or stop["signal"] is not None):
            stop["node"].hurry = True
        stop["signal"] = signum

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, on_signal)
    node = None
    try:
        try:
            node = stop["node"] = node_factory()
        except ValueError as exc:  # bad parameters: pydantic's message names the key
            print(f"configuration error: {exc}", file=sys.stderr, flush=True)
            return 2
        node.hurry = stop["signal"] == signal.SIGTERM  # a SIGTERM while it was being built
        if os.environ.get("TAILSITTER_EXECUTOR", "events") == "events":
            from rclpy.experimental import EventsExecutor
            executor = EventsExecutor()
        else:
            from rclpy.executors import SingleThreadedExecutor
            executor = SingleThreadedExecutor()
        executor.add_node(node)
        while stop["signal"] is None and not node.finished.done():
            executor.spin_until_future_complete(node.finished, timeout_sec=0.1)
        code = node.finished.result() if node.finished.done() else 0
        node.finish(executor)
        executor.shutdown()
        return code
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
