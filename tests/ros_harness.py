"""Helpers of the tests that start a ROS graph (tests/ros, tests/report): a bringup subprocess
stopped by PID, waiting, calling a service of a running node.

Every graph a test starts uses the ROS_DOMAIN_ID that tests/conftest.py reserved for this
pytest run and localhost-only discovery. ``bringup`` starts ``python bringup.py ...`` and,
whatever the test's outcome, stops it and every node it started (``logs/pids.json``) by PID.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from tailsitter_bringup.graph.processes import clean_shm_zombies

REPO = Path(__file__).resolve().parents[1]
DOMAIN_ID = int(os.environ["ROS_DOMAIN_ID"])


def _kill(pid: int) -> bool:
    """SIGKILL ``pid``; False if it was already gone."""
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        return False
    return True


class Bringup:
    """One ``bringup.py`` process and its run folder."""

    def __init__(self, out_dir: Path, *args: str) -> None:
        self.out_dir = out_dir
        self.command = [sys.executable, str(REPO / "bringup.py"), "--out", str(out_dir),
                        "--domain-id", str(DOMAIN_ID), *args]
        self.popen = subprocess.Popen(self.command, cwd=REPO, stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True)
        self.stdout = self.stderr = ""

    def node_pids(self) -> dict[str, int]:
        path = self.out_dir / "logs" / "pids.json"
        if not path.exists():
            return {}
        return {k: v for k, v in json.loads(path.read_text()).items() if k != "domain_id"}

    def wait_for_log(self, node: str, text: str, timeout_s: float = 60.0) -> None:
        """Until ``text`` appears in the node's log (bringup must still be running)."""
        log = self.out_dir / "logs" / f"{node}.log"
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if log.exists() and text in log.read_text():
                return
            if self.popen.poll() is not None:
                self.communicate(5)
                raise AssertionError(f"bringup exited {self.popen.returncode} before {node} "
                                     f"logged {text!r}:\n{self.stderr}")
            time.sleep(0.05)
        raise AssertionError(f"{node} did not log {text!r} within {timeout_s} s")

    def communicate(self, timeout_s: float) -> int:
        out, err = self.popen.communicate(timeout=timeout_s)
        self.stdout += out
        self.stderr += err
        return self.popen.returncode

    def kill_all(self) -> None:
        """SIGKILL whatever is left of the run (a failed test), and the shared memory that
        leaves in /dev/shm."""
        killed = [_kill(pid) for pid in self.node_pids().values()]
        if self.popen.poll() is None:
            killed.append(_kill(self.popen.pid))
            self.popen.communicate()
        if any(killed):
            clean_shm_zombies()


def wait_until(predicate, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


def call_service(node, service_type, name: str, request, timeout_s: float = 10.0):
    """The answer of service ``name`` to ``request``, from ``node`` (an observer spun in a
    thread), as ``ros2 param`` / ``ros2 service call`` ask it."""
    client = node.create_client(service_type, name)
    try:
        assert client.wait_for_service(timeout_sec=timeout_s), f"service {name} not available"
        future = client.call_async(request)
        wait_until(future.done, timeout_s, f"an answer from {name}")
        return future.result()
    finally:
        node.destroy_client(client)
