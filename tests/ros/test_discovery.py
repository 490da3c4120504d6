"""Discovery: a newcomer on the graph's domain sees the whole graph within 1 s, every time.

A probe (tailsitter_bringup.graph.probe) in its own process makes 20 fresh participants one
after the other, as 20 runs of ``ros2 node list`` would, with the test run's environment
(LOCALHOST discovery) with and without the project's Fast DDS profile exported; each must see
the four nodes and every topic of the table with its publishers and subscribers within 1 s.
Before the profile's settings (docs/ros.md, "Discovery") 1 to 2 of 20 did, some not in 6 s.
"""
import json
import os
import signal
import subprocess
import sys

import pytest
from ros_harness import DOMAIN_ID

from tailsitter_bringup.graph.domain import FASTDDS_PROFILE
from tailsitter_bringup.graph.probe import expected_graph

pytestmark = pytest.mark.ros

TRIES, WITHIN_S = 20, 1.0


def _probe(exported_profile: bool) -> list[dict]:
    env = {k: v for k, v in os.environ.items() if k != "FASTDDS_DEFAULT_PROFILES_FILE"}
    if exported_profile:
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = FASTDDS_PROFILE
    done = subprocess.run(
        [sys.executable, "-m", "tailsitter_bringup.graph.probe", "--domain-id", str(DOMAIN_ID),
         "--tries", str(TRIES), "--timeout", "5"],
        env=env, capture_output=True, text=True, timeout=TRIES * 10)  # killed on timeout
    tries = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(tries) == TRIES, done.stderr[-2000:]
    return tries


def test_a_newcomer_sees_the_whole_graph_within_a_second_every_time(tmp_path, bringup):
    run = bringup(tmp_path / "run", "--phase", "cruise", "--realtime", "--duration", "120")
    run.wait_for_log("sim", "progress")
    results = {exported: _probe(exported) for exported in (False, True)}
    run.popen.send_signal(signal.SIGINT)
    code = run.communicate(timeout_s=30)
    assert code == 130, f"exit {code}: {run.stderr[-2000:]}"
    for exported, tries in results.items():
        late = [t for t in tries if t["seen_s"] is None or t["seen_s"] > WITHIN_S]
        assert not late, (f"profile exported: {exported}; seen after "
                          f"{[t['seen_s'] for t in tries]} s; late ones missed {late}")


def test_the_probe_names_what_it_does_not_see(tmp_path):
    """No graph on the domain: every topic is missing, the try fails (exit 1) in --timeout."""
    done = subprocess.run(
        [sys.executable, "-m", "tailsitter_bringup.graph.probe", "--domain-id",
         str(DOMAIN_ID), "--timeout", "0.3"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    result = json.loads(done.stdout)
    assert result["seen_s"] is None and result["nodes_s"] is None
    assert result["missing"][0] == "nodes []"
    assert len(result["missing"]) == 1 + len(expected_graph())
