"""One local Ray per test module (2 CPUs, loopback only), always shut down, and a check that no
process it started outlives it."""
from __future__ import annotations

import time

import psutil
import pytest

from campaign_harness import ray_processes
from tailsitter_bringup.campaign.engine import ray_cluster


def _alive(proc: psutil.Process) -> bool:
    try:
        return proc.is_running() and proc.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.fixture(scope="module")
def ray_cpus():
    """A local Ray with 2 CPUs for the module's tests; yields its CPU count. Shut down after
    the module, also when a test failed; then none of its processes may be left."""
    with ray_cluster(workers=2) as cpus:
        started = ray_processes()
        yield cpus
    deadline = time.monotonic() + 15.0
    while time.monotonic() < deadline and any(_alive(p) for p in started):
        time.sleep(0.2)
    left = [f"{p.pid} {p.name()}" for p in started if _alive(p)]
    assert not left, f"Ray processes left after shutdown: {left}"
