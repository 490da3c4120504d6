"""Helpers of the campaign tests: the smoke campaign, this process's Ray, a Ray head's processes, a child's SIGINT."""
from __future__ import annotations

import signal
from pathlib import Path

import psutil

from tailsitter_bringup.campaign_bench import stop

SMOKE = Path(__file__).parents[2] / "src/tailsitter_bringup/tailsitter_bringup/campaigns/smoke.yaml"


def ray_processes() -> list[psutil.Process]:
    """Every process this test process started (Ray's GCS, raylet, agents, workers)."""
    return psutil.Process().children(recursive=True)


def session_processes(gcs_port: int) -> list[psutil.Process]:
    """The processes of the Ray session whose GCS listens on ``gcs_port`` (its servers, agents
    and workers), found by the session name on their command lines."""
    gcs = [p for p in psutil.process_iter(["name", "cmdline"]) if p.info["name"] == "gcs_server"
           and f"--gcs_server_port={gcs_port}" in (p.info["cmdline"] or [])]
    if not gcs:
        return []
    session = next(a for a in gcs[0].info["cmdline"] if a.startswith("--session-name=")).split("=", 1)[1]
    found: dict[int, psutil.Process] = {}
    for proc in psutil.process_iter(["cmdline"]):
        if any(session in arg for arg in proc.info["cmdline"] or []):
            found[proc.pid] = proc
            found.update((child.pid, child) for child in proc.children(recursive=True))
    return list(found.values())


def stop_processes(procs: list[psutil.Process]) -> list[psutil.Process]:
    """SIGTERM, then SIGKILL after 10 s; the processes still alive after that (none, normally)."""
    return stop(procs, grace_s=10.0)


def sigint_default() -> None:
    """SIGINT at its default in a child (``preexec_fn``), as a shell starts a foreground job: a
    suite started in the background (``cmd &``, nohup) passes SIGINT ignored to its children,
    and a Python that starts with SIGINT ignored keeps ignoring it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
