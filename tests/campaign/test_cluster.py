"""--address: a campaign joins a Ray cluster started by hand (``ray start --head``, loopback);
the benchmark's own head (campaign_bench.ray_head) is stopped whole on Ctrl-C and SIGTERM."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import psutil
import pytest
import yaml

from campaign_harness import session_processes, sigint_default, stop_processes
from tailsitter_bringup.campaign.engine import LOOPBACK_ENV
from tailsitter_bringup.campaign.table import RUNS_FILE
from tailsitter_bringup.campaign_bench import free_port

RAY = Path(sys.executable).with_name("ray")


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


BENCH_HEAD = """
import signal, sys, time
from pathlib import Path
from tailsitter_bringup.campaign_bench import _interrupt, ray_head
signal.signal(signal.SIGTERM, _interrupt)  # as campaign_bench.main does
with ray_head(1, Path(sys.argv[1])) as head:
    print(" ".join(str(proc.pid) for proc in head.processes()), flush=True)
    time.sleep(300)
"""


@pytest.mark.parametrize("interrupt", ["ctrl-c", "sigterm"])
def test_the_benchmark_stops_every_process_of_its_ray_head_when_interrupted(interrupt):
    """campaign_bench's head (``ray start --head`` in a session of its own) interrupted as a
    user would: a terminal's Ctrl-C (the bench's process group) or ``kill PID``. Afterwards no
    process of the head runs: not the ones it had (servers, agents), not any with its session
    folder on its command line."""
    with tempfile.TemporaryDirectory(prefix="bench-head-") as short:  # a socket path has 107 bytes at most
        head: list[psutil.Process] = []
        try:
            head, err, returncode = _interrupted_bench_head(Path(short), interrupt)
            assert returncode != 0 and b"KeyboardInterrupt" in err, err.decode()[-2000:]
            assert b"left running" not in err
            assert not [p.pid for p in head if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
            assert not _by_folder(short)
        finally:  # a failed stop leaves nothing running either
            stop_processes([p for p in head if p.is_running()] + _by_folder(short))


def _by_folder(folder: str) -> list[psutil.Process]:
    """The processes with ``folder`` (the head's session folder) on their command line."""
    return [p for p in psutil.process_iter(["cmdline"]) if any(folder in arg for arg in p.info["cmdline"] or [])]


def _interrupted_bench_head(temp_dir: Path, interrupt: str) -> tuple[list[psutil.Process], bytes, int]:
    """The head's processes once it was up, the bench's stderr and exit code."""
    proc = subprocess.Popen([sys.executable, "-c", BENCH_HEAD, str(temp_dir)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True, preexec_fn=sigint_default)
    try:
        pids = [int(pid) for pid in proc.stdout.readline().split()]  # once the head is up
        head = [psutil.Process(pid) for pid in pids]
        if not {p.name() for p in head} >= {"gcs_server", "raylet"}:
            proc.kill()
            pytest.fail(f"no head: {[p.name() for p in head]} {proc.communicate(timeout=60)[1].decode()[-2000:]}")
        if interrupt == "ctrl-c":
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return head, err, proc.returncode
