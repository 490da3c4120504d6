"""The live graph: topics, types and endpoints (what ``ros2 topic list/info`` show), parameters
read from another node, and Ctrl-C (SIGINT to bringup) leaving a valid bag."""
import os
import signal

import pytest
import yaml
from rcl_interfaces.srv import GetParameters, ListParameters
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from tailsitter_bringup.flight.config import load_phase
from tailsitter_bringup.graph.probe import expected_graph, observed_graph
from tailsitter_sim.ros import topics

from ros_harness import call_service, wait_until

pytestmark = pytest.mark.ros


def test_live_graph_topics_parameters_and_ctrl_c(tmp_path, bringup, observer):
    run = bringup(tmp_path / "run", "--phase", "cruise", "--realtime", "--duration", "60")
    run.wait_for_log("sim", "progress")

    # every topic of the table, with its type, its publishers and its subscribers
    expected = expected_graph()
    try:
        wait_until(lambda: observed_graph(observer) == expected, 15.0, "the graph of the topic table")
    finally:
        seen = observed_graph(observer)
        assert {k: v for k, v in seen.items() if v != expected[k]} == {}
    measured = observer.get_publishers_info_by_topic(topics.STATE_MEASURED)[0].qos_profile
    events = observer.get_publishers_info_by_topic(topics.EVENTS)[0].qos_profile
    assert measured.reliability == ReliabilityPolicy.RELIABLE
    assert events.durability == DurabilityPolicy.TRANSIENT_LOCAL

    # parameters, read from this node through the standard parameter services
    cfg = load_phase("cruise")
    names = call_service(observer, ListParameters, "/awpid/list_parameters", ListParameters.Request())
    assert "controller.channels.delta_e.gains.kp" in names.result.names
    assert "controller.guidance.airspeed_mps" in names.result.names
    answer = call_service(observer, GetParameters, "/awpid/get_parameters", GetParameters.Request(
        names=["controller.channels.delta_e.gains.kp", "use_sim_time", "rate_hz"]))
    kp, use_sim_time, rate = answer.values
    assert kp.double_value == cfg.controller.channels.delta_e.gains.kp
    assert use_sim_time.bool_value is True and rate.double_value == cfg.sim.rate_hz
    answer = call_service(observer, GetParameters, "/wnn_id/get_parameters",
                   GetParameters.Request(names=["identifiers.drive", "realtime"]))
    assert answer.values[0].string_value == cfg.identifiers.drive and answer.values[1].bool_value is True
    answer = call_service(observer, GetParameters, "/sim/get_parameters",
                   GetParameters.Request(names=["sim.rate_hz", "steps"]))
    assert answer.values[0].double_value == 100.0 and answer.values[1].integer_value == 6000

    # Ctrl-C: bringup stops every node and exits (communicate fails the test after 30 s),
    # leaving a valid bag; how fast is the graph bench's business, not an assert's
    pids = run.node_pids()
    run.popen.send_signal(signal.SIGINT)
    code = run.communicate(timeout_s=30)
    assert code == 130, run.stderr
    for name, pid in pids.items():
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    meta = yaml.safe_load((run.out_dir / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["message_count"] > 0
    with AnyReader([run.out_dir], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts[topics.STATE] > 50
        assert sum(1 for _ in reader.messages()) == sum(counts.values())
