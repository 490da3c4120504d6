"""--address: a campaign joins a Ray cluster started by hand (``ray start --head``, loopback)."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from campaign_harness import session_processes, stop_processes
from tailsitter_bringup.campaign.engine import LOOPBACK_ENV
from tailsitter_bringup.campaign.table import RUNS_FILE

RAY = Path(sys.executable).with_name("ray")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def head_port():
    """A one-CPU Ray head on loopback, started as a user would, stopped by its own PIDs (never
    ``ray stop``, which stops every Ray on the machine)."""
    port = free_port()
    env = {**os.environ, LOOPBACK_ENV: "0"}
    subprocess.run([str(RAY), "start", "--head", f"--port={port}", "--num-cpus=1", "--include-dashboard=false",
                    "--disable-usage-stats"], env=env, check=True, capture_output=True, timeout=180)
    try:
        yield port
    finally:
        procs = session_processes(port)
        assert procs, "found no process of the head started"
        assert not stop_processes(procs)
        assert not session_processes(port)


def test_campaign_joins_an_existing_cluster(head_port, tmp_path):
    path = tmp_path / "joined.yaml"
    path.write_text(yaml.safe_dump({"name": "joined", "phases": ["cruise"], "seeds": [0, 1],
                                    "overrides": {"duration_s": 1.0}}))
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "tailsitter_bringup.campaign", str(path), "--address",
                           f"127.0.0.1:{head_port}", "--out", str(out)], capture_output=True, timeout=300)
    assert done.returncode == 0, done.stderr.decode()[-2000:]
    lines = (out / RUNS_FILE).read_text().splitlines()
    assert len(lines) == 3 and (out / "summary.md").is_file()
    assert session_processes(head_port), "the campaign must leave the cluster running"
