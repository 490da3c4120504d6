"""Campaigns on a real local Ray (one per module, conftest.ray_cpus): loopback only, the same
rows whatever the worker count, order or resumption, error rows for a run that raises and for
a worker that dies (also in the middle of its chunk of runs), Ctrl-C through the CLI."""
from __future__ import annotations

import dataclasses
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest
import yaml

from campaign_harness import SMOKE, ray_processes, sigint_default
from tailsitter_bringup.campaign.driver import fly, plan, run_campaign, summarise, write_inputs
from tailsitter_bringup.campaign.engine import (CHUNKS_PER_CPU, MAX_CHUNK_RUNS, QUEUED_PER_CPU, TASK_NAME, chunk_size,
                                                fly_rows, run_all)
from tailsitter_bringup.campaign.runset import RunSet
from tailsitter_bringup.campaign.table import RUNS_FILE, read_rows, specification_rows

LOOPBACK_ADDRESSES = {"127.0.0.1", "::ffff:127.0.0.1", "::1"}


def rows_of(out: Path) -> list[dict[str, str]]:
    return read_rows(out / RUNS_FILE, plan(out / "campaign.yaml", out, resume=True).columns)


def campaign_file(tmp_path: Path, name: str, **keys) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"name": name, **keys}))
    return path


@pytest.fixture(scope="module")
def smoke_rows(ray_cpus, tmp_path_factory) -> list[dict[str, str]]:
    """The smoke campaign flown once on 2 workers: the reference rows."""
    out = tmp_path_factory.mktemp("smoke") / "out"
    run_campaign(SMOKE, out, cpus=ray_cpus)
    return read_rows(out / RUNS_FILE, plan(SMOKE, out, resume=True).columns)


def test_local_ray_keeps_all_its_traffic_on_loopback(ray_cpus):
    import ray

    logs = Path(ray._private.worker._global_node.get_logs_dir_path())  # this session's, not session_latest
    addresses = set()
    for path in logs.rglob("*"):
        if path.is_file():
            addresses |= set(re.findall(rb"\b(?:\d{1,3}\.){3}\d{1,3}\b", path.read_bytes()))
    assert addresses == {b"127.0.0.1"}, addresses
    sockets = []
    for proc in ray_processes():
        try:
            sockets += [(proc.name(), c) for c in proc.net_connections(kind="inet")]
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    listening = [(name, c.laddr) for name, c in sockets if c.status == psutil.CONN_LISTEN]
    assert listening, "found no listening socket of Ray's: the check would prove nothing"
    assert all(addr.ip in LOOPBACK_ADDRESSES for _, addr in listening), listening
    assert all(c.raddr.ip in LOOPBACK_ADDRESSES for _, c in sockets if c.raddr), sockets


def test_the_workers_import_the_flight_code_before_their_first_task(ray_cpus):
    """Before any flight of the module (this test comes before the first that flies): a probe
    pickled by value, which imports nothing of the project itself, finds the engine imported in
    every worker it reaches."""
    import ray

    def imported(module: str) -> tuple[int, tuple[bool, bool]]:  # nested: cloudpickle sends it by value
        import os
        import sys
        import time

        time.sleep(0.2)  # hold the worker, so that the probes spread over the CPUs
        stepping = sys.modules.get("tailsitter_sim.stepping")  # numba compiles at the first call only
        return os.getpid(), (module in sys.modules, stepping is not None and not stepping.advance.signatures)

    found = dict(ray.get([ray.remote(imported).remote(fly_rows.__module__) for _ in range(2 * ray_cpus)]))
    assert found and all(imported for imported, _ in found.values()), found
    # a worker that has flown has the engine imported whatever the preload does: the check holds
    # only before any flight
    assert all(unflown for _, unflown in found.values()), f"a worker had flown before the probe: {found}"


def test_smoke_campaign_rows_and_outputs(smoke_rows):
    assert len(smoke_rows) == 32
    assert {row["verdict"] for row in smoke_rows} <= {"success", "failed"}
    assert any(row["verdict"] == "success" for row in smoke_rows)
    assert all(int(row["steps"]) == 200 and row["host"] for row in smoke_rows)


def test_same_rows_in_another_order_and_after_a_resume(ray_cpus, smoke_rows, tmp_path):
    reversed_out = tmp_path / "reversed"
    p = plan(SMOKE, reversed_out, resume=False)
    p = dataclasses.replace(p, runset=RunSet(list(reversed(p.runset.runs)), p.runset.configs))
    write_inputs(p)
    fly(p, ray_cpus, progress=False)
    assert specification_rows(read_rows(reversed_out / RUNS_FILE, p.columns)) == specification_rows(smoke_rows)

    resumed = tmp_path / "resumed"
    run_campaign(SMOKE, resumed, cpus=ray_cpus)
    lines = (resumed / RUNS_FILE).read_bytes().splitlines(keepends=True)
    (resumed / RUNS_FILE).write_bytes(b"".join(lines[:12]) + lines[12][:40])  # 11 rows and a torn one
    p = plan(SMOKE, resumed, resume=True)
    assert len(p.done) == 11 and len(p.todo) == 21
    fly(p, ray_cpus, progress=False)
    assert specification_rows(rows_of(resumed)) == specification_rows(smoke_rows)


def test_a_run_that_raises_is_an_error_row(ray_cpus, tmp_path):
    path = campaign_file(tmp_path, "raises", phases=["takeoff"], seeds=[0, 1], overrides={"duration_s": 0.5},
                         variants={"ok": {}, "underground": {"overrides": {"initial_state": {"pd": 0.5}}}})
    run_campaign(path, tmp_path / "out", cpus=ray_cpus)
    rows = rows_of(tmp_path / "out")
    errors = [row for row in rows if row["verdict"] == "error"]
    assert sorted(row["variant"] for row in errors) == ["underground", "underground"]
    assert all(row["error"] == "ValueError: x13 pd = 0.5 m is below the ground (pd <= 0 with ground contact)"
               and row["steps"] == "" for row in errors)
    assert all(row["verdict"] != "error" for row in rows if row["variant"] == "ok")
    summary = (tmp_path / "out" / "summary.md").read_text()
    assert "2 error" in summary


def kill_a_flying_worker() -> int | None:
    """SIGKILL one worker process that is flying a chunk; its pid (None: none was flying)."""
    for proc in ray_processes():
        try:
            if proc.name() == f"ray::{TASK_NAME}":
                proc.kill()
                return proc.pid
        except psutil.NoSuchProcess:
            pass
    return None


def test_a_worker_that_dies_is_an_error_row(ray_cpus, tmp_path):
    path = campaign_file(tmp_path, "dies", phases=["cruise"], seeds=[0, 1], overrides={"duration_s": 300.0})
    killed: list[int] = []

    def kill_one_flying_worker() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            for proc in ray_processes():
                try:
                    if proc.name() == f"ray::{TASK_NAME}":
                        time.sleep(0.3)
                        proc.kill()
                        killed.append(proc.pid)
                        return
                except psutil.NoSuchProcess:
                    pass
            time.sleep(0.05)

    killer = threading.Thread(target=kill_one_flying_worker)
    killer.start()
    try:
        run_campaign(path, tmp_path / "out", cpus=ray_cpus)
    finally:
        killer.join()
    assert killed
    verdicts = sorted(row["verdict"] for row in rows_of(tmp_path / "out"))
    errors = [row["error"] for row in rows_of(tmp_path / "out") if row["verdict"] == "error"]
    assert len(errors) == 1 and "Worker" in errors[0], verdicts
    assert "error" in verdicts and verdicts.count("error") == 1


def _ctrl_c(proc: subprocess.Popen) -> None:
    os.killpg(proc.pid, signal.SIGINT)  # a terminal's Ctrl-C: the whole process group


def _sigterm(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGTERM)  # `kill PID`, a process manager: the driver alone


@pytest.mark.parametrize("interrupt", [_ctrl_c, _sigterm], ids=["ctrl-c", "sigterm"])
def test_cli_interrupt_keeps_the_finished_rows_and_resume_completes_the_same_table(interrupt, ray_cpus, tmp_path):
    """A 1-worker CLI campaign interrupted with Ctrl-C or SIGTERM exits 130 leaving whole rows;
    --resume on 2 workers flies only the rest, and the table equals the campaign flown in one go."""
    path = campaign_file(tmp_path, "interrupted", phases=["cruise"], seeds={"start": 0, "count": 12},
                         sensor_noise=[True], overrides={"duration_s": 10.0})  # ~0.1 s a run: interruptible
    reference = tmp_path / "reference"
    run_campaign(path, reference, cpus=ray_cpus)

    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "tailsitter_bringup.campaign", str(path), "--workers", "1",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, preexec_fn=sigint_default)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / RUNS_FILE).exists() and len((out / RUNS_FILE).read_bytes().splitlines()) > 4:
                break
            time.sleep(0.02)
        interrupt(proc)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err.decode()[-2000:]
    assert b"--resume" in err
    finished = rows_of(out)
    assert 4 <= len(finished) < 12
    assert (out / RUNS_FILE).read_bytes().endswith(b"\n")
    p = plan(path, out, resume=True)
    assert len(p.todo) == 12 - len(finished)
    fly(p, ray_cpus, progress=False)
    summarise(p)
    assert specification_rows(rows_of(out)) == specification_rows(rows_of(reference))


def test_a_worker_killed_in_the_middle_of_its_chunk_costs_only_the_run_it_was_flying(ray_cpus, tmp_path):
    """A worker killed while it flies the second run of its chunk: the rows of the runs that
    finished are kept, the run in flight is the one error row, the chunk's runs it had not
    started fly in a later chunk; every other row equals the campaign flown without a kill."""
    path = campaign_file(tmp_path, "killed", phases=["cruise"], seeds={"start": 0, "count": 40},
                         overrides={"duration_s": 4.0})
    reference = tmp_path / "reference"
    run_campaign(path, reference, cpus=ray_cpus)
    p = plan(path, tmp_path / "out", resume=False)
    runs = p.runset.runs
    first_chunks, left = [], list(runs)
    for _ in range(QUEUED_PER_CPU * ray_cpus):  # the chunks handed out first, in order
        n = chunk_size(len(left), ray_cpus)
        first_chunks.append([spec.run_id for spec in left[:n]])
        left = left[n:]
    assert min(map(len, first_chunks)) >= 4, first_chunks  # a kill after one row lands inside a chunk

    rows: list[dict[str, str]] = []
    killed: list[int] = []

    def on_row(row: dict[str, str]) -> None:
        rows.append(row)
        deadline = time.monotonic() + 30
        while not killed and time.monotonic() < deadline:  # after the first row, while chunks fly
            pid = kill_a_flying_worker()
            if pid is not None:
                killed.append(pid)

    run_all(runs, p.runset.configs, p.columns, ray_cpus, on_row)
    assert killed
    ids = [row["run_id"] for row in rows]
    assert sorted(ids) == sorted(spec.run_id for spec in runs)  # every run has exactly one row
    errors = [row for row in rows if row["verdict"] == "error"]
    assert len(errors) == 1 and "Worker" in errors[0]["error"], errors
    chunk = next((c for c in first_chunks if errors[0]["run_id"] in c), None)
    assert chunk is not None, "the kill came after the first chunks: the test flew too slowly to check them"
    assert chunk.index(errors[0]["run_id"]) < len(chunk) - 1  # its chunk had runs not yet started
    flown = [row for row in rows if row["verdict"] != "error"]
    expected = {row["run_id"]: row for row in specification_rows(rows_of(reference))}
    assert specification_rows(flown) == [expected[row["run_id"]] for row in specification_rows(flown)]


@pytest.mark.parametrize("runs,cpus", [(200, 1), (200, 2), (32, 2), (5000, 8), (1, 4)])
def test_guided_chunks_cover_every_run_once_and_end_with_single_runs(runs, cpus):
    sizes, left = [], runs
    while left:
        sizes.append(chunk_size(left, cpus))
        left -= sizes[-1]
    assert sum(sizes) == runs and all(1 <= n <= MAX_CHUNK_RUNS for n in sizes)
    assert sizes == sorted(sizes, reverse=True)  # big first, so the tail is short
    tail = min(cpus * CHUNKS_PER_CPU - 1, runs)  # the last runs go out one by one
    assert sizes[-tail:] == [1] * tail
    assert len(sizes) < runs or runs <= cpus * CHUNKS_PER_CPU  # fewer tasks than runs
