"""Replay and report on a real short recording of the ROS graph (recorder, sim, wnn_id, awpid)."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from bagfactory import EXPECTED_FIGURES, PNG_MAGIC
from replay_harness import replay_and_listen

from tailsitter_bringup.bagread import iter_raw, open_bag
from tailsitter_bringup.figures import UNITS
from tailsitter_bringup.processes import clean_shm_zombies
from tailsitter_sim import topics


pytestmark = pytest.mark.ros
DURATION_S = 2.5  # s; the cruise phase's identification warm-up is 2 s
REPO = Path(__file__).resolve().parents[2]


def _kill_nodes(pids_file: Path) -> None:
    """SIGKILL every node of a bringup that had to be stopped (they run in their own
    sessions), and remove the shared memory that leaves behind."""
    pids = json.loads(pids_file.read_text()) if pids_file.exists() else {}
    for name, pid in pids.items():
        if name != "domain_id":
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    clean_shm_zombies()


@pytest.fixture(scope="module")
def recorded_cruise(tmp_path_factory):
    """A short lockstep cruise run through the graph, with ``bringup.py --report``, on this
    test run's domain. bringup stops its nodes by PID; on a timeout it gets SIGINT (its clean
    stop), then SIGKILL, and so does every node it started (``logs/pids.json``)."""
    out = tmp_path_factory.mktemp("graph") / "cruise"
    proc = subprocess.Popen([sys.executable, str(REPO / "bringup.py"), "--phase", "cruise",
                             "--duration", str(DURATION_S), "--out", str(out), "--report",
                             "--domain-id", os.environ["ROS_DOMAIN_ID"]],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        stdout, stderr = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)
            _kill_nodes(out / "logs" / "pids.json")
    assert proc.returncode in (0, 1), stderr
    assert (out / "report" / "report.md").is_file(), stdout + stderr
    return out, json.loads((out / "metrics.json").read_text())


def test_report_of_a_recorded_run_equals_its_metrics(recorded_cruise):
    """bringup.py --report: every figure and table; the RMS values recomputed from the bag
    equal metrics.json (the tool's own comparison, itself tested in test_report.py)."""
    run_dir, metrics = recorded_cruise
    text = (run_dir / "report" / "report.md").read_text()
    assert "Every RMS value recomputed from the bag equals the run's metrics.json" in text
    assert f"**Verdict: {metrics['verdict']}**" in text
    for key, value in metrics["tracking_rms"].items():
        assert f"| {key} | {UNITS[key]} | {value:.4g} |" in text, key
    assert all(f"| {c['name']} |" in text for c in metrics["criteria"])
    embedded = set(re.findall(r"\]\(([^)]+\.png)\)", text))
    assert embedded == EXPECTED_FIGURES
    assert all((run_dir / "report" / name).read_bytes()[:8] == PNG_MAGIC for name in embedded)


def test_replay_of_a_recorded_run_delivers_every_state_in_order(recorded_cruise):
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message

    run_dir, _ = recorded_cruise
    with open_bag(run_dir) as reader:
        wanted = [c for c in reader.connections if c.topic == topics.STATE]
        recorded_ns = [ns for _, ns, _ in iter_raw(reader, wanted)]
    stamps: list[int] = []
    replay_and_listen(run_dir, ["--rate", "3", "--topics", topics.STATE, "--wait-for-subscribers"],
                      {topics.STATE: Odometry},
                      lambda _, raw: stamps.append(_ns(deserialize_message(raw, Odometry).header.stamp)))
    assert stamps == recorded_ns, "every recorded state, in order, with its recorded stamp"
    assert len(stamps) >= DURATION_S * 100


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec
