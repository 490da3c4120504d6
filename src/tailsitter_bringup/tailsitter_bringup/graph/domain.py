"""Choose a ROS_DOMAIN_ID for one graph run so that concurrent runs on a machine never collide.

The domain is reserved with an exclusive ``flock`` on a file per domain (released when the
run ends, also when it is killed). Bringup uses domains 1..100; the test suite's conftest uses
120..219, so a test run and a user's run never share one either. Every graph bringup starts
keeps its traffic on this machine: :func:`graph_environment` gives the nodes the project's
Fast DDS profile ``fastdds_profile.xml`` (UDP on the loopback interface only; the file says
why), or the caller's own profile with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``.
"""
from __future__ import annotations

import fcntl
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import IO

FIRST_DOMAIN, LAST_DOMAIN = 1, 100
LOCK_DIR = os.path.join(tempfile.gettempdir(), "tailsitter-bringup-domains")
FASTDDS_PROFILE = str(Path(__file__).with_name("fastdds_profile.xml"))
MAX_DOMAIN_ID = 232  # the largest id the DDS port mapping allows on Linux


@dataclass
class DomainReservation:
    """A reserved domain; keep it alive for the length of the run, then :meth:`release`."""

    domain_id: int
    _handle: IO | None = None

    def release(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None


def _try_lock(domain_id: int) -> IO | None:
    os.makedirs(LOCK_DIR, exist_ok=True)
    handle = open(os.path.join(LOCK_DIR, f"{domain_id}.lock"), "w")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        return None
    return handle


def reserve_domain(requested: int | None = None, *, first: int = FIRST_DOMAIN,
                   last: int = LAST_DOMAIN) -> DomainReservation:
    """``requested`` as given (validated, locked if free), else the first free domain in
    ``first``..``last`` (bringup's 1..100) starting at a PID-dependent offset. ValueError names
    a bad or exhausted choice."""
    if requested is not None:
        if not 0 <= requested <= MAX_DOMAIN_ID:
            raise ValueError(f"--domain-id {requested}: must be in 0..{MAX_DOMAIN_ID}")
        return DomainReservation(requested, _try_lock(requested))
    span = last - first + 1
    start = os.getpid() % span
    for i in range(span):
        domain_id = first + (start + i) % span
        handle = _try_lock(domain_id)
        if handle is not None:
            return DomainReservation(domain_id, handle)
    raise ValueError(f"no free ROS domain in {first}..{last} (locks in {LOCK_DIR}); "
                     "pass --domain-id")


def runs_project_profile(env: dict[str, str]) -> bool:
    """Whether a process with environment ``env`` runs the project's profile as bringup gives
    it (no shared memory: nothing of it is left in /dev/shm when it is SIGKILLed)."""
    profile = env.get("FASTDDS_DEFAULT_PROFILES_FILE")
    return (profile is not None and os.path.realpath(profile) == os.path.realpath(FASTDDS_PROFILE)
            and env.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "SYSTEM_DEFAULT")


def graph_environment(domain_id: int, base: dict[str, str] | None = None) -> dict[str, str]:
    """Environment for the node processes: the domain and localhost-only traffic.

    With the project's Fast DDS profile (the default), ROS_AUTOMATIC_DISCOVERY_RANGE is
    SYSTEM_DEFAULT, so rmw_fastrtps applies the profile as it is (the profile itself keeps
    every locator on 127.0.0.1; LOCALHOST would add rmw_fastrtps's own shared-memory
    transport, whose health checks stall a newcomer's discovery and the sim, see
    fastdds_profile.xml). When the caller's environment names another profile, that one is
    used with LOCALHOST, which keeps any profile's traffic on this machine."""
    env = dict(os.environ if base is None else base)
    env.setdefault("FASTDDS_DEFAULT_PROFILES_FILE", FASTDDS_PROFILE)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
    if not runs_project_profile(env):
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.pop("ROS_STATIC_PEERS", None)
    env["PYTHONUNBUFFERED"] = "1"
    return env
