"""Faults: a node killed mid-run, the recorder killed (and its bag recovered), NaN commands."""
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from ros_harness import wait_until

from tailsitter_bringup.analysis.bagread import read_run
from tailsitter_bringup.flight.config import load_phase
from tailsitter_bringup.flight.runner import fly
from tailsitter_sim.ros import io as ros_io, topics

pytestmark = pytest.mark.ros


def _open(bag_dir):
    """Every message of the bag, read with rosbags; the counts per topic."""
    with AnyReader([bag_dir], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        n = sum(1 for _ in reader.messages())
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert n == sum(counts.values())
    return counts


def test_killed_node_stops_the_graph_and_names_it(tmp_path, bringup):
    run = bringup(tmp_path / "run", "--phase", "cruise", "--realtime", "--duration", "60")
    run.wait_for_log("sim", "progress")
    os.kill(run.node_pids()[topics.AWPID], signal.SIGKILL)
    code = run.communicate(timeout_s=15)  # bringup notices and stops the rest (how fast: the bench's business)
    assert code == 1
    assert "node awpid exited with code -9" in run.stderr
    assert "awpid: ready" in run.stderr  # its last output is shown
    for pid in run.node_pids().values():
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert _open(run.out_dir)[topics.STATE] > 50


def test_killed_recorder_is_recovered_missing_under_a_second(tmp_path, bringup, observer):
    latest = {"t": 0.0}
    observer.create_subscription(
        ros_io.message_type(topics.CLOCK), topics.CLOCK,
        lambda msg: latest.update(t=ros_io.stamp_ns(msg.clock) / ros_io.NS_PER_S),
        ros_io.qos_profile(topics.DATA_QOS))
    run = bringup(tmp_path / "run", "--phase", "cruise", "--realtime", "--duration", "60")
    wait_until(lambda: latest["t"] > 3.0, 60.0, "3 s of sim time")
    os.kill(run.node_pids()[topics.RECORDER], signal.SIGKILL)
    t_kill = latest["t"]  # real time: sim seconds are wall seconds
    assert run.communicate(timeout_s=15) == 1
    assert "node recorder exited with code -9" in run.stderr
    # bringup recovered the killed recorder's chunks into a valid bag (recover.recover)
    assert "into a valid bag" in run.stderr, run.stderr
    assert list(run.out_dir.glob("*.mcap.truncated"))
    recover = subprocess.run([sys.executable, "-m", "tailsitter_bringup.graph.recover", str(run.out_dir)],
                             capture_output=True, text=True, timeout=60)
    assert recover.returncode == 2 and "already a complete bag" in recover.stderr
    counts = _open(run.out_dir)
    stamps = read_run(run.out_dir, progress=False).state.t_ns
    assert counts[topics.STATE] == len(stamps) > 0
    assert np.array_equal(stamps, np.arange(len(stamps)) * 10_000_000)  # no gap inside
    assert t_kill - stamps[-1] / ros_io.NS_PER_S < 1.0


def test_nan_command_is_rejected_reported_and_the_flight_goes_on(tmp_path, bringup, observer):
    """A foreign node answers states with NaN commands stamped like the real ones."""
    from sensor_msgs.msg import JointState
    publisher = observer.create_publisher(JointState, topics.ACTUATORS,
                                          ros_io.qos_profile(topics.DATA_QOS))
    sent = []

    def answer_with_nan(msg):
        matched = publisher.get_subscription_count() >= 3  # sim, wnn_id and the recorder
        # three NaNs, as soon as the foreign publisher has matched (the graph does not wait
        # for it: a fixed sim time could pass before discovery under load)
        if matched and len(sent) < 3:
            publisher.publish(ros_io.actuators_message(
                [math.nan, 0.0, 0.5, 0.0], ros_io.stamp_ns(msg.header.stamp)))
            sent.append(ros_io.stamp_ns(msg.header.stamp))

    observer.create_subscription(ros_io.message_type(topics.STATE_MEASURED), topics.STATE_MEASURED,
                                 answer_with_nan, ros_io.qos_profile(topics.DATA_QOS))
    run = bringup(tmp_path / "run", "--phase", "cruise", "--duration", "20", "--seed", "1")
    assert run.communicate(timeout_s=120) == 0, run.stderr[-3000:]
    assert len(sent) == 3

    recorded = read_run(run.out_dir, progress=False)
    rejected = [e for e in recorded.events if e.kind == "rejected_input"]
    by_node = [json.loads(e.text)["node"] for e in rejected]
    assert sorted(by_node) == ["sim"] * 3 + ["wnn_id"] * 3  # both consumers refuse them
    assert all("non-finite" in e.text for e in rejected)
    # the flight went on, unchanged: every state equals the in-process flight
    expected = fly(load_phase("cruise", overrides={"duration_s": 20.0}), seed=1)
    assert np.array_equal(recorded.state.values, expected.x_true)
    metrics = (run.out_dir / "metrics.json").read_text()
    assert '"rejected_inputs": 3' in metrics


def test_stalled_recorder_catches_up_without_losing_a_step(tmp_path, bringup):
    """The recorder frozen for 2 s (SIGSTOP, every thread, DDS's included) while the
    lockstep graph runs on: every step is recorded. Before fastdds_profile.xml, Fast DDS's
    1 s shared-memory health check cut the recorder off from a whole writer process on
    about half of the runs (650-1059 samples of its topics lost)."""
    run = bringup(tmp_path / "run", "--phase", "cruise", "--duration", "15")
    run.wait_for_log("sim", "progress")
    recorder = run.node_pids()[topics.RECORDER]
    os.kill(recorder, signal.SIGSTOP)
    try:
        time.sleep(2.0)
    finally:
        os.kill(recorder, signal.SIGCONT)
    code = run.communicate(timeout_s=120)
    assert "the recording lost steps" not in run.stderr
    assert code == 0, run.stderr[-2000:]
    metrics = json.loads((run.out_dir / "metrics.json").read_text())
    assert metrics["steps"] == 1500
    counts = _open(run.out_dir)
    assert counts[topics.ACTUATORS] == counts[topics.AWPID_GAINS] == 1500
