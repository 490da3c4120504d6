"""Fixtures of the ROS 2 integration tests (see tests/ros_harness.py): ``bringup``, ``observer``."""
from __future__ import annotations

from pathlib import Path

import pytest
from ros_harness import DOMAIN_ID, Bringup


@pytest.fixture
def bringup():
    """``bringup(out_dir, *args) -> Bringup``; all processes are killed by PID at teardown."""
    started: list[Bringup] = []

    def start(out_dir: Path, *args: str) -> Bringup:
        run = Bringup(out_dir, *args)
        started.append(run)
        return run

    yield start
    for run in started:
        run.kill_all()


@pytest.fixture
def observer():
    """An rclpy node in this process (own context, this run's domain), spun in a thread."""
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN_ID)
    node = rclpy.create_node("test_observer", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield node
    finally:
        stop.set()
        thread.join(timeout=5)
        executor.shutdown()
        node.destroy_node()
        context.shutdown()
