"""Fixtures for replay and report tests (bags from ``bagfactory``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bagfactory import Recorded, SyntheticRun, msg, odometry, qos, write_bag, write_run


@pytest.fixture
def short_bag(tmp_path: Path) -> tuple[Path, list[Recorded]]:
    """2 s of recording at 20 Hz: a stamped Odometry, a Float64MultiArray and String events."""
    topics = {
        "/tailsitter/state": ("nav_msgs/msg/Odometry", qos(depth=5)),
        "/tailsitter/awpid/gains": ("std_msgs/msg/Float64MultiArray", qos()),
        "/tailsitter/events": ("std_msgs/msg/String", qos(durability="TRANSIENT_LOCAL", depth=20)),
    }
    t0 = 1_000_000_000
    recorded: list[Recorded] = []
    for k in range(40):
        t = t0 + k * 50_000_000
        x13 = [0.1 * k, 0.0, -1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        recorded.append(Recorded("/tailsitter/state", t, odometry(t, x13)))
        if k % 4 == 0:
            recorded.append(Recorded("/tailsitter/awpid/gains", t + 1, msg(
                "std_msgs/msg/Float64MultiArray",
                layout=msg("std_msgs/msg/MultiArrayLayout", dim=[], data_offset=0),
                data=np.array([1.0, 0.1 * k, 0.01]),
            )))
    recorded.append(Recorded("/tailsitter/events", t0 + 2, msg("std_msgs/msg/String", data="phase_start")))
    recorded.append(Recorded("/tailsitter/events", t0 + 1_900_000_000, msg("std_msgs/msg/String", data="phase_end")))
    return write_bag(tmp_path / "short_run", topics, recorded), recorded


@pytest.fixture
def synthetic_run(tmp_path: Path) -> SyntheticRun:
    """2 s of a cruise-like run on every project topic (see bagfactory.write_run)."""
    return write_run(tmp_path / "synthetic_run")
