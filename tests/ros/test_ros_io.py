"""Message conversions (exact float64 round trips), the topic table and parameter flattening."""
import math

import numpy as np
import pytest
import yaml
from pydantic import BaseModel

from tailsitter_sim import signals
from tailsitter_sim.ros import topics
from tailsitter_sim.ros.params import flatten, params_file_text, unflatten

ros_io = pytest.importorskip("tailsitter_sim.ros.io")
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

RNG = np.random.default_rng(5)


def _through_cdr(msg):
    return deserialize_message(serialize_message(msg), type(msg))


def test_x13_odometry_round_trip_is_exact_through_cdr():
    x13 = RNG.normal(size=13)
    x13[6:10] /= np.linalg.norm(x13[6:10])
    msg = _through_cdr(ros_io.odometry_from_x13(x13, 1_230_000_000))
    assert msg.pose.pose.orientation.w == x13[6] and msg.pose.pose.orientation.x == x13[7]
    assert msg.header.frame_id == topics.WORLD_FRAME and msg.child_frame_id == topics.BODY_FRAME
    assert ros_io.stamp_ns(msg.header.stamp) == 1_230_000_000
    assert np.array_equal(ros_io.x13_from_odometry(msg), x13)


def test_arrays_keep_shape_labels_and_bits():
    sensitivity = RNG.normal(size=(12, 4))
    msg = _through_cdr(ros_io.multiarray(sensitivity, signals.SENSITIVITY_AXES))
    assert msg.layout.dim[0].label.startswith("output=pn,pe,pd,")
    assert msg.layout.dim[1].label == "input=delta_a,delta_e,delta_t,delta_r"
    assert [d.stride for d in msg.layout.dim] == [48, 4]
    assert np.array_equal(ros_io.array_from_multiarray(msg), sensitivity)
    with pytest.raises(ValueError, match="does not match"):
        ros_io.multiarray(np.zeros(3), signals.Y12_AXES)


def test_actuators_by_name_and_bad_names_named():
    command = np.array([0.01, -0.02, 0.6, 1e-17])
    msg = _through_cdr(ros_io.actuators_message(command, 10_000_000))
    assert list(msg.name) == ["delta_a", "delta_e", "delta_t", "delta_r"]
    assert np.array_equal(ros_io.command_from_actuators(msg), command)
    msg.name = ["delta_e", "delta_a", "delta_t", "delta_r"]
    assert np.array_equal(ros_io.command_from_actuators(msg), command[[1, 0, 2, 3]])
    msg.name = ["a", "b", "c", "d"]
    with pytest.raises(ValueError, match="names"):
        ros_io.command_from_actuators(msg)
    nan = ros_io.actuators_message([math.nan, 0, 0, 0], 0)
    assert math.isnan(ros_io.command_from_actuators(nan)[0])


def test_clock_imu_and_actuators_cdr_are_rclpys_messages():
    """The same message as rclpy's (rclpy does not zero CDR padding, so not always its bytes)."""
    for _ in range(20):
        t_ns = int(RNG.integers(0, 10**12))
        e = RNG.normal(size=4)
        rates, force, command = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=4)
        assert ros_io.clock_cdr(t_ns) == serialize_message(ros_io.clock_message(t_ns))
        assert _same_message(ros_io.imu_cdr(e, rates, force, t_ns),
                             ros_io.imu_message(e, rates, force, t_ns))
        cdr = ros_io.actuators_cdr(command, t_ns)
        assert _same_message(cdr, ros_io.actuators_message(command, t_ns))
        stamp, back = ros_io.stamp_and_command_from_actuators_cdr(cdr)
        assert stamp == t_ns and np.array_equal(back, command)


def test_actuators_cdr_of_another_layout_goes_through_the_names():
    """A foreign publisher's order, extra fields or bad names: parsed by name or refused."""
    command = np.array([0.01, -0.02, 0.6, 1e-17])
    msg = ros_io.actuators_message(command, 42)
    msg.name = ["delta_e", "delta_a", "delta_t", "delta_r"]
    stamp, back = ros_io.stamp_and_command_from_actuators_cdr(serialize_message(msg))
    assert stamp == 42 and np.array_equal(back, command[[1, 0, 2, 3]])
    msg.velocity = [0.0] * 4
    assert np.array_equal(ros_io.stamp_and_command_from_actuators_cdr(serialize_message(msg))[1],
                          command[[1, 0, 2, 3]])
    msg.name = ["a", "b", "c", "d"]
    with pytest.raises(ValueError, match="names"):
        ros_io.stamp_and_command_from_actuators_cdr(serialize_message(msg))
    nan = ros_io.actuators_cdr([math.nan, 0, 0, 0], 0)
    assert math.isnan(ros_io.stamp_and_command_from_actuators_cdr(nan)[1][0])


def test_table_types_and_expected_matches():
    for row in topics.TOPICS:
        assert row.name == "/clock" or row.name.startswith("/tailsitter/")
        ros_io.message_type(row.name)  # every type has a class
    needs = topics.expected_matches(topics.AWPID, topics.GRAPH_NODES)
    assert needs[("pub", topics.ACTUATORS)] == 3
    assert needs[("sub", topics.WNN_SENSITIVITY)] == 1
    ring = topics.expected_matches(topics.SIM, (topics.SIM, topics.WNN_ID, topics.AWPID))
    assert ring[("pub", topics.STATE)] == 0 and ring[("pub", topics.STATE_MEASURED)] == 2
    with pytest.raises(KeyError, match="not in the tailsitter topic table"):
        topics.topic("/tailsitter/nope")


class Gains(BaseModel):
    kp: float
    ki: float = 0.0


class Channel(BaseModel):
    gains: Gains
    limits: tuple[float, float]
    names: list[str] = ["a"]
    waypoints: list[Gains] = []
    note: str | None = None


def test_flatten_unflatten_round_trip():
    section = Channel(gains=Gains(kp=1, ki=2.5), limits=(-0.3, 0.3),
                      waypoints=[Gains(kp=1.0), Gains(kp=2.0, ki=1.0)])
    flat = flatten(section, "controller")
    assert flat["controller.gains.kp"] == 1.0 and isinstance(flat["controller.gains.kp"], float)
    assert flat["controller.limits"] == [-0.3, 0.3]
    assert flat["controller.waypoints.1.ki"] == 1.0
    assert "controller.note" not in flat
    assert Channel.model_validate(unflatten(flat, "controller")) == section
    text = params_file_text({"awpid": flat})
    loaded = yaml.safe_load(text)["/awpid"]["ros__parameters"]
    assert loaded["controller"]["gains"]["kp"] == 1.0


def test_unflatten_names_a_gap_in_indices():
    with pytest.raises(ValueError, match="indices"):
        unflatten({"c.w.0.kp": 1.0, "c.w.2.kp": 1.0}, "c")


@pytest.mark.parametrize("seed", range(5))
def test_odometry_cdr_fast_path_equals_rclpy(seed):
    rng = np.random.default_rng(seed)
    x13 = rng.normal(size=13) * 10.0 ** rng.integers(-300, 300, size=13)
    t_ns = int(rng.integers(0, 2**40))
    cdr = ros_io.odometry_cdr(x13, t_ns)
    assert _same_message(cdr, ros_io.odometry_from_x13(x13, t_ns))
    stamp, decoded = ros_io.x13_from_odometry_cdr(cdr)
    assert stamp == t_ns and np.array_equal(decoded, x13)
    other = ros_io.odometry_from_x13(x13, t_ns)
    other.header.frame_id, other.child_frame_id = "odom", "a_much_longer_child_frame"
    stamp, decoded = ros_io.x13_from_odometry_cdr(serialize_message(other))
    assert stamp == t_ns and np.array_equal(decoded, x13)


def test_cdr_stamp_of_every_stamped_type():
    t_ns = 123_456_789_012
    for msg in (ros_io.clock_message(t_ns), ros_io.odometry_from_x13(np.zeros(13), t_ns),
                ros_io.vector3_stamped(np.zeros(3), t_ns, topics.WORLD_FRAME),
                ros_io.actuators_message(np.zeros(4), t_ns),
                ros_io.imu_message(np.ones(4), np.zeros(3), np.zeros(3), t_ns)):
        assert ros_io.cdr_stamp_ns(serialize_message(msg)) == t_ns, type(msg).__name__
    with pytest.raises(ValueError, match="little-endian"):
        ros_io.cdr_stamp_ns(b"\x00\x00" + bytes(10))


@pytest.mark.parametrize("phase", ["identification", "takeoff", "cruise", "landing"])
def test_every_shipped_phase_section_survives_the_parameter_mapping(phase):
    """What a node rebuilds from its ROS parameters is the section the runner uses."""
    from tailsitter_bringup.flight.config import load_phase
    cfg = load_phase(phase)
    sections = [cfg.sim, cfg.controller, cfg.excitation, *cfg.identifiers.run.values()]
    for section in (s for s in sections if s is not None):
        rebuilt = type(section).model_validate(unflatten(flatten(section, "x"), "x"))
        assert rebuilt == section, type(section).__name__


def test_every_identifier_kind_has_its_estimate_topic():
    """topics.IDENTIFIER_NAMES (ROS-free, in tailsitter_sim) lists tailsitter_wnn_id's kinds."""
    from tailsitter_wnn_id.factory import CONFIG_MODELS

    assert set(topics.IDENTIFIER_NAMES) == set(CONFIG_MODELS)
    assert all(topics.topic(topics.identifier_estimate(n)).publishers == (topics.WNN_ID,)
               for n in CONFIG_MODELS)
    with pytest.raises(KeyError, match="no estimate topic"):
        topics.identifier_estimate("kalman")


def _same_message(cdr: bytes, msg) -> bool:
    """``cdr`` decodes to ``msg`` and equals rclpy's bytes of it but for alignment padding
    (which rclpy leaves uninitialised and the templates zero; for a JointState rclpy's buffer
    also ends in 8 bytes past the message)."""
    ours, theirs = deserialize_message(cdr, type(msg)), serialize_message(msg)
    padding = [i for i, (a, b) in enumerate(zip(cdr, theirs)) if a != b]
    return ours == msg and len(cdr) <= len(theirs) and all(cdr[i] == 0 for i in padding)


def test_vector3_stamped_cdr_equals_rclpy_bit_for_bit():
    """euler and air data go out as CDR bytes made without rclpy: the same message, exact
    back, the same bytes but for zeroed padding."""
    t_ns = 12_340_000_000
    air_data = np.array([19.87654321, -0.0123, 1e-17])
    cdr = ros_io.encode(topics.AIR_DATA, air_data, t_ns)
    assert _same_message(cdr, ros_io.vector3_stamped(air_data, t_ns, topics.BODY_FRAME))
    assert _same_message(ros_io.encode(topics.EULER, air_data, t_ns),
                         ros_io.vector3_stamped(air_data, t_ns, topics.WORLD_FRAME))
    assert _same_message(ros_io.encode(topics.WIND_ESTIMATE, air_data, t_ns),  # NED, map_ned
                         ros_io.vector3_stamped(air_data, t_ns, topics.WORLD_FRAME))
    stamp, decoded = ros_io.values_from_vector3_stamped_cdr(cdr)
    assert stamp == t_ns and np.array_equal(decoded, air_data)
    long_frame = serialize_message(ros_io.vector3_stamped(air_data, t_ns, "a_longer_frame_id"))
    assert np.array_equal(ros_io.values_from_vector3_stamped_cdr(long_frame)[1], air_data)


def test_multiarray_cdr_equals_rclpy_bit_for_bit():
    """Sensitivity, errors, estimates and gains go out as CDR bytes made without rclpy."""
    sensitivity = RNG.normal(size=(12, 4))
    cdr = ros_io.multiarray_cdr(sensitivity, signals.SENSITIVITY_AXES)
    assert cdr == serialize_message(ros_io.multiarray(sensitivity, signals.SENSITIVITY_AXES))
    decoded = ros_io.array_from_multiarray_cdr(cdr, signals.SENSITIVITY_AXES)
    assert np.array_equal(decoded, sensitivity)
    gains = ros_io.multiarray_cdr(np.ones((4, 3)), signals.GAIN_AXES)
    with pytest.raises(ValueError, match="not laid out as"):
        ros_io.array_from_multiarray_cdr(gains, signals.SENSITIVITY_AXES)
    with pytest.raises(ValueError, match="does not match"):
        ros_io.multiarray_cdr(np.zeros(3), signals.Y12_AXES)


class _Unacked:
    """A publisher whose reader never acknowledges: ``wait_for_all_acked`` sleeps its timeout
    and returns False."""

    def __init__(self, name: str = "/never_acked") -> None:
        self.topic_name, self.timeouts_s = name, []

    def wait_for_all_acked(self, timeout):
        import time
        self.timeouts_s.append(timeout.nanoseconds / 1e9)
        time.sleep(timeout.nanoseconds / 1e9)
        return False


def test_wait_for_acks_polls_until_the_deadline_or_give_up():
    import time
    pubs = [_Unacked(f"/t{i}") for i in range(4)]
    start = time.monotonic()
    assert ros_io.wait_for_acks(pubs, 0.35) == ["/t0", "/t1", "/t2", "/t3"]
    assert time.monotonic() - start < 5.0  # ends at its deadline (an unacked wait never would)
    # one pass over all publishers takes ACK_POLL_S, so a give-up is seen that fast
    assert all(t <= ros_io.ACK_POLL_S / 4 + 1e-9 for p in pubs for t in p.timeouts_s)
    flags = iter([False, False, True])
    quick = _Unacked()
    assert ros_io.wait_for_acks([quick], 60.0, lambda: next(flags)) == ["/never_acked"]
    assert len(quick.timeouts_s) == 2  # gave up at the third poll, long before the deadline


def test_accepted_command_rejects_what_it_cannot_decode_and_the_node_lives_on():
    """Truncated or garbled actuators bytes from a foreign publisher are a rejected input (the
    raw subscription would otherwise raise rclpy's RMWError out of the callback)."""
    import os

    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = ros_io.GraphNode("accept_check", context=context)
    try:
        good = ros_io.actuators_cdr([0.1, 0.2, 0.3, 0.4], 5)
        stamp, command = node.accepted_command(good)
        assert stamp == 5 and command.tolist() == [0.1, 0.2, 0.3, 0.4]
        for bad in (good[:60], good[:8], b"", good[:12] + b"\xff" * 40):
            assert node.accepted_command(bad)[1] is None
        assert node.rejected_inputs == 4
    finally:
        node.destroy_node()
        context.shutdown()


def test_undecodable_state_sensitivity_and_air_data_are_rejected_inputs():
    """A foreign publisher's garbled bytes on a hot-path topic are counted and reported (the
    decoders' ValueError or struct.error used to end wnn_id or awpid)."""
    import os

    import numpy as np
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = ros_io.GraphNode("decode_check", context=context)
    try:
        state = ros_io.odometry_cdr(np.arange(13.0), 7)
        assert node.decoded(topics.STATE_MEASURED, ros_io.x13_from_odometry_cdr, state)[0] == 7
        sensitivity = ros_io.multiarray_cdr(np.zeros((12, 4)), signals.SENSITIVITY_AXES)
        cases = [(topics.STATE_MEASURED, ros_io.x13_from_odometry_cdr, state[:40]),
                 (topics.STATE_MEASURED, ros_io.x13_from_odometry_cdr, b"\x01\x00" + state[2:]),
                 (topics.WNN_SENSITIVITY,
                  lambda cdr: ros_io.array_from_multiarray_cdr(cdr, signals.SENSITIVITY_AXES),
                  sensitivity[:-8]),
                 (topics.AIR_DATA_MEASURED, ros_io.values_from_vector3_stamped_cdr, b"")]
        for topic, decode, bad in cases:
            assert node.decoded(topic, decode, bad) is None, topic
        assert node.rejected_inputs == len(cases)
    finally:
        node.destroy_node()
        context.shutdown()


def test_the_project_actuators_layout_is_read_without_rclpy(monkeypatch):
    def no_rclpy(*_args):
        raise AssertionError("fell back to rclpy")

    monkeypatch.setattr(ros_io, "deserialize_message", no_rclpy)
    stamp, command = ros_io.stamp_and_command_from_actuators_cdr(
        ros_io.actuators_cdr([0.5, -0.25, 0.75, 0.0], 123))
    assert stamp == 123 and command.tolist() == [0.5, -0.25, 0.75, 0.0]


def test_bringups_fastdds_profile_is_read_without_parser_errors():
    """A typo in fastdds_profile.xml would only print XMLPARSER errors and fall back to Fast
    DDS's defaults (with SYSTEM_DEFAULT discovery: multicast on every interface)."""
    import os
    import subprocess
    import sys

    from tailsitter_bringup.graph.domain import graph_environment
    env = graph_environment(int(os.environ["ROS_DOMAIN_ID"]))
    assert env["FASTDDS_DEFAULT_PROFILES_FILE"].endswith("fastdds_profile.xml")
    node = subprocess.run([sys.executable, "-c", "import rclpy; rclpy.init(); "
                           "rclpy.create_node('profile_check').destroy_node(); print('created')"],
                          env=env, capture_output=True, text=True, timeout=60)
    assert node.returncode == 0 and "created" in node.stdout, node.stderr
    assert "XMLPARSER" not in node.stdout + node.stderr, node.stdout + node.stderr


def _reference_message(row: topics.Topic, value, t_ns: int):
    """The message a node of your own builds by hand for ``row`` (the for-your-own-node
    constructors), to check the table-driven :func:`ros_io.encode` against."""
    if row.type == "rosgraph_msgs/msg/Clock":
        return ros_io.clock_message(t_ns)
    if row.type == "nav_msgs/msg/Odometry":
        return ros_io.odometry_from_x13(value, t_ns)
    if row.type == "geometry_msgs/msg/Vector3Stamped":
        return ros_io.vector3_stamped(value, t_ns, row.frame_id)
    if row.type == "sensor_msgs/msg/Imu":
        return ros_io.imu_message(value[:4], value[4:7], value[7:], t_ns)
    if row.type == "sensor_msgs/msg/JointState":
        return ros_io.actuators_message(value, t_ns)
    if row.type == "std_msgs/msg/Float64MultiArray":
        return ros_io.multiarray(value, row.axes)
    raise AssertionError(f"no reference message for {row.type}")


def test_every_per_step_topic_is_published_as_its_row_declares():
    """GraphNode.publish lays a value out by the table row alone (type, axes, frame): for every
    per-step topic the same message as the hand-built one, exact, with the row's frame."""
    for row in topics.TOPICS:
        if row.type == "std_msgs/msg/String":  # not per step: the events (GraphNode.event), the mode (below)
            continue
        shape = tuple(len(names) for _, names in row.axes)
        value, t_ns = RNG.normal(size=shape), int(RNG.integers(0, 10**12))
        decoded = deserialize_message(ros_io.encode(row.name, value, t_ns), ros_io.message_type(row.name))
        assert decoded == _reference_message(row, value, t_ns), row.name
        if row.type == "geometry_msgs/msg/Vector3Stamped":
            assert decoded.header.frame_id == row.frame_id
    with pytest.raises(ValueError, match="does not match"):
        ros_io.encode(topics.AWPID_GAINS, np.zeros((3, 4)), 0)
    with pytest.raises(ValueError, match="joints"):
        ros_io.encode(topics.ACTUATORS, np.zeros(3), 0)


def test_a_string_topic_needs_no_code_of_its_own():
    """A String row (a mode, say) publishes its value's text: declaring the row is enough."""
    cdr = ros_io.encode(topics.MODE, "hover", 0)
    assert deserialize_message(cdr, ros_io.message_type(topics.MODE)).data == "hover"
