"""Replay: every message of a short bag arrives, in order, with its recorded bytes and stamps,
with a /clock following the recorded times, at about the requested rate; bad input exits 2."""
from __future__ import annotations

import subprocess
import sys
import threading
import time

import pytest
from bagfactory import TYPESTORE, qos
from replay_harness import replay_and_listen

from tailsitter_bringup.analysis.bagread import BagError
from tailsitter_bringup.analysis.replay import ReplayOptions, qos_profile, replay

RATE = 4.0


def _cdr(msg) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(msg, msg.__msgtype__))


def _same_content(received: list[bytes], recorded, topic) -> bool:
    """Received CDR equals the recorded CDR up to DDS's trailing alignment padding."""
    typename = next(m.msg.__msgtype__ for m in recorded if m.topic == topic)
    return [_cdr(TYPESTORE.deserialize_cdr(raw, typename)) for raw in received] == [
        _cdr(m.msg) for m in recorded if m.topic == topic]


@pytest.mark.ros
def test_replay_delivers_every_message_in_order_at_about_the_rate(short_bag):
    from nav_msgs.msg import Odometry
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64MultiArray, String

    bag, recorded = short_bag
    types = {"/tailsitter/state": Odometry, "/tailsitter/awpid/gains": Float64MultiArray,
             "/tailsitter/events": String, "/clock": Clock}
    received: dict[str, list[tuple[float, bytes]]] = {t: [] for t in types}
    graph_qos = []

    def read_graph(node):
        if not graph_qos:
            graph_qos.extend(i.qos_profile for i in node.get_publishers_info_by_topic("/tailsitter/events"))

    replay_and_listen(bag, ["--rate", str(RATE), "--wait-for-subscribers"], types,
                      lambda topic, raw: received[topic].append((time.monotonic(), raw)), read_graph)

    for topic in ("/tailsitter/state", "/tailsitter/awpid/gains", "/tailsitter/events"):
        assert _same_content([raw for _, raw in received[topic]], recorded, topic), topic
    stamps = [deserialize_message(raw, Odometry).header.stamp for _, raw in received["/tailsitter/state"]]
    assert [s.sec * 10**9 + s.nanosec for s in stamps] == [
        m.t_ns for m in recorded if m.topic == "/tailsitter/state"]
    clock_ns = [(c.clock.sec * 10**9 + c.clock.nanosec)
                for c in (deserialize_message(raw, Clock) for _, raw in received["/clock"])]
    assert clock_ns == sorted({m.t_ns for m in recorded}), "one /clock per recorded log time, in order"
    # recorded QoS offered again (durability transient_local on events)
    assert graph_qos and graph_qos[0].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert graph_qos[0].reliability == ReliabilityPolicy.RELIABLE
    # paced: 1.95 s of recording at RATE; generous sanity bound only (timings belong in benchmarks)
    state_wall = [w for w, _ in received["/tailsitter/state"]]
    expected = 1.95 / RATE
    assert 0.5 * expected < state_wall[-1] - state_wall[0] < 10 * expected


def test_recorded_qos_maps_to_rclpy_profile():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    profile = qos_profile([qos("BEST_EFFORT", "TRANSIENT_LOCAL", depth=3)])
    assert (profile.history, profile.depth) == (HistoryPolicy.KEEP_LAST, 3)
    assert profile.reliability == ReliabilityPolicy.BEST_EFFORT
    assert profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert profile.deadline.nanoseconds == 0, "rosbag2's infinite duration means unset"
    mixed = qos_profile([qos("RELIABLE", "TRANSIENT_LOCAL"), qos("BEST_EFFORT", "VOLATILE")])
    assert (mixed.reliability, mixed.durability) == (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
    assert qos_profile([]).reliability == ReliabilityPolicy.RELIABLE


def test_unknown_topic_is_rejected_naming_it(short_bag):
    bag, _ = short_bag
    with pytest.raises(BagError, match="/nope"):
        replay(ReplayOptions(run_dir=bag, topics=("/nope",)))


def test_corrupt_bag_is_rejected(tmp_path, short_bag):
    bag, _ = short_bag
    mcap = next(bag.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:200])
    with pytest.raises(BagError, match=str(bag)):
        replay(ReplayOptions(run_dir=bag, rate=1000.0), stop=threading.Event())


@pytest.mark.parametrize("make", ["missing", "not_a_bag"])
def test_bad_run_dir_exits_2(tmp_path, make):
    run_dir = tmp_path / make
    if make == "not_a_bag":
        run_dir.mkdir()
    result = subprocess.run([sys.executable, "-m", "tailsitter_bringup.analysis.replay", str(run_dir)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert str(run_dir) in result.stderr


def test_start_and_duration_select_the_recorded_window(short_bag):
    from tailsitter_bringup.analysis.bagread import iter_raw, open_bag
    from tailsitter_bringup.analysis.replay import play_window

    bag, recorded = short_bag
    options = ReplayOptions(run_dir=bag, start_s=0.5, duration_s=0.5)
    with open_bag(bag) as reader:
        start_ns, stop_ns = play_window(reader.start_time, options)
        played = [ns for _, ns, _ in iter_raw(reader, reader.connections, start_ns, stop_ns)]
    t0 = min(m.t_ns for m in recorded)
    assert played == sorted(m.t_ns for m in recorded if t0 + 5e8 <= m.t_ns < t0 + 1e9)
    assert played, "the window is not empty"


@pytest.mark.ros
def test_loop_plays_again_until_stopped(short_bag):
    bag, recorded = short_bag
    stop = threading.Event()
    result: list[int] = []
    worker = threading.Thread(target=lambda: result.append(
        replay(ReplayOptions(run_dir=bag, rate=20.0, loop=True), stop)))
    worker.start()
    try:
        time.sleep(1.0)  # 2 s of recording at rate 20: ~0.1 s per pass
    finally:
        stop.set()
        worker.join(timeout=30)
    assert result and result[0] > 2 * len(recorded)


def test_a_type_without_python_package_is_rejected_naming_it(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_KILTED)
    store.register(get_types_from_msg("float64 value", "nowhere_msgs/msg/Gadget"))
    with Writer(tmp_path / "custom", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/gadget", "nowhere_msgs/msg/Gadget", typestore=store)
        gadget = store.types["nowhere_msgs/msg/Gadget"](value=1.0)
        writer.write(conn, 1, store.serialize_cdr(gadget, "nowhere_msgs/msg/Gadget"))
    with pytest.raises(BagError, match="nowhere_msgs/msg/Gadget"):
        replay(ReplayOptions(run_dir=tmp_path / "custom"))


@pytest.mark.parametrize("flag, value", [("--start", "nan"), ("--start", "-1"), ("--start", "1e300"),
                                         ("--duration", "inf"), ("--duration", "0"),
                                         ("--rate", "nan"), ("--rate", "0"), ("--delay", "inf")])
def test_a_bad_number_exits_2_naming_its_flag(short_bag, capsys, flag, value):
    from tailsitter_bringup.analysis.replay import main

    bag, _ = short_bag
    with pytest.raises(SystemExit) as exit_info:
        main([str(bag), flag, value])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert f"{flag} must be" in err and "Traceback" not in err


@pytest.mark.parametrize("loop", [False, True])
def test_a_window_without_messages_is_rejected_naming_the_span(short_bag, loop):
    bag, _ = short_bag
    stop = threading.Event()
    safety = threading.Timer(5.0, stop.set)  # without the check, --loop would spin forever
    safety.start()
    try:
        with pytest.raises(BagError, match=r"--start 100 selects no message.*spans 0 to 1\.95 s"):
            replay(ReplayOptions(run_dir=bag, rate=1000.0, start_s=100.0, loop=loop), stop)
        with pytest.raises(BagError, match=r"--start 0\.5 --duration 1e-12 selects no message"):
            replay(ReplayOptions(run_dir=bag, rate=1000.0, start_s=0.5, duration_s=1e-12, loop=loop), stop)
    finally:
        safety.cancel()


def test_a_bag_without_messages_is_rejected_saying_so(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    with Writer(tmp_path / "empty", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        writer.add_connection("/events", "std_msgs/msg/String", typestore=get_typestore(Stores.ROS2_KILTED))
    with pytest.raises(BagError, match="--start 0 selects no message.*the recording holds no message"):
        replay(ReplayOptions(run_dir=tmp_path / "empty"))


def test_the_player_takes_the_graphs_transport(short_bag):
    """Started as ``python -m`` in the test run's plain environment (LOCALHOST, no profile), the
    player runs like bringup's nodes: UDP on 127.0.0.1 only, no shared memory. On plain settings
    a first `ros2 topic echo` missed it in 4 of 10 replays (docs/report.md)."""
    from ros_harness import shared_memory_maps, udp_addresses, wait_until

    bag, _ = short_bag
    proc = subprocess.Popen([sys.executable, "-m", "tailsitter_bringup.analysis.replay", str(bag),
                             "--loop"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_until(lambda: proc.poll() is None and udp_addresses(proc.pid), 30, "the player's sockets")
        time.sleep(0.5)  # its participant has made every socket and mapping by now
        addresses, mapped = udp_addresses(proc.pid), shared_memory_maps(proc.pid)
    finally:
        proc.kill()
        proc.wait(timeout=10)
    assert set(addresses) == {"127.0.0.1"}
    assert mapped == []
