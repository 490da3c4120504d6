"""Benchmark (not a test): how fast the campaign runner flies, and what it costs on top.

``python -m tailsitter_bringup.campaign_bench [--duration S] [--mode local|head|both]`` flies one
campaign of 200 short flights (take-off and cruise, seeds 0-99, light turbulence, sensor noise,
``--duration`` s each) on 1 worker and again on 2, in two modes a user meets, and prints for
each mode::

    campaign 1 worker: N runs/s
    campaign 2 workers: N runs/s
    scaling: R
    overhead: P1 % (1 worker), P2 % (2 workers)

- **local Ray** (the command line without ``--address``): the campaign starts a local Ray with
  ``--workers`` CPUs and stops it at the end.
- **persistent Ray** (``--address``): the bench starts a head as docs/campaigns.md shows for
  many campaigns on one machine (``ray start --head --num-cpus N`` on loopback, with
  ``RAY_preload_python_modules`` set; one head per worker count, since the command line gives a
  cluster's campaign all its CPUs), flies the campaign on it once (the head's first job, printed
  apart: its raylet holds the driver's join until the first job's workers registered), then
  again (what every later campaign meets: counted), and stops the head, always (also on an
  error, Ctrl-C or SIGTERM: :func:`ray_head`). Ray starts a job's worker processes when its
  driver joins and ends them with the job, so a new campaign's workers start and import the
  flight code afresh whatever the head's age.

The campaign is checked, Ray started (or joined), the campaign planned and flown in the command
line's order. A campaign's wall time runs from its first chunk of runs handed to Ray to its last
row written. Ray's start (or the join) and the planning after it are printed apart, with the sum
of all three (what a user waits for once the campaign is checked). The workers import the flight
code as they start, about when Ray's start (or the join) ends, so the planning overlaps their
import; what of it outlasts the planning is inside the campaign's wall time (the workers' start).
A run's own wall time is runs.csv ``wall_time_s``: the in-process runner's timer, which covers
building the flight from its resolved configuration (plant, controller, identifiers, recorder)
and flying it to the end, in the worker; not computing its metrics, making its row, Ray's
dispatch or writing the row. Overhead is the campaign's wall time against the runs' own wall
times shared over the workers: wall / (sum / workers) - 1. Where it goes: the first row's delay
past its own flight (the worker's start and that run's metrics), and the rest per run; when the
worker processes started, from the first chunk. It also prints the first run of each worker
against the median run (the numba kernels load from their cache files once per worker, inside
that run's own wall time) and the workers' numba cache hits and compilations, checks that every
campaign wrote the same rows, and prints the CPU time the driver and Ray's own processes used
against the workers', in total and per process (less sensitive to other load than the wall
times, and what two cores must also find room for). Timings depend on the machine's load: quote
them with it.
"""
from __future__ import annotations

import argparse
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import psutil
import yaml

from .campaign.driver import check, fly, plan, write_inputs
from .campaign.engine import LOOPBACK_ENV, PRELOAD_MODULES, ray_cluster
from .campaign.table import RUNS_FILE, read_rows, specification_rows

RUNS = 200
PR_SET_CHILD_SUBREAPER = 36  # linux/prctl.h
HEAD_START_TIMEOUT_S = 180.0
STOP_GRACE_S = 3.0
"""How long the head's processes get to exit after SIGTERM before SIGKILL: the raylet, agents and
workers exit at once; the GCS server and one of Ray's Python servers kept running for more than
10 s after it, and a head the bench started holds nothing worth waiting for."""


def bench_campaign(duration_s: float) -> dict:
    return {"name": "bench", "phases": ["takeoff", "cruise"], "seeds": {"start": 0, "count": RUNS // 2},
            "turbulence": ["light"], "sensor_noise": [True], "overrides": {"duration_s": duration_s}}


def numba_cache_report() -> tuple[int, int, int]:
    """(pid, functions loaded from the cache, functions compiled) in this worker process: every
    numba-compiled function (cache=True) of the project's modules the flights imported."""
    kernels = {id(value): value for name, module in list(sys.modules.items()) if name.startswith("tailsitter_")
               for value in vars(module).values() if hasattr(getattr(value, "stats", None), "cache_hits")}
    hits = sum(bool(kernel.stats.cache_hits) for kernel in kernels.values())
    misses = sum(bool(kernel.stats.cache_misses) for kernel in kernels.values())
    return os.getpid(), hits, misses


def process_name(proc: psutil.Process) -> str:
    """A short name: ``ray::...`` for Ray's workers and agents, the script for Ray's Python
    servers (``log_monitor.py``, ``monitor.py``, ``dashboard.py``), else the executable's."""
    name = proc.name()
    if name == "python" or name.startswith("python3"):
        scripts = [arg for arg in proc.cmdline()[1:] if arg.endswith(".py")]
        name = os.path.basename(scripts[0]) if scripts else name
    return name


def processes() -> dict[int, tuple[str, float, float]]:
    """pid -> (name, user + system CPU s, start time s since the epoch) of this process
    ("driver") and every process it started (a head's too: :func:`adopt_orphans`)."""
    out = {}
    me = psutil.Process()
    for proc in [me, *me.children(recursive=True)]:
        try:
            times = proc.cpu_times()
            out[proc.pid] = ("driver" if proc.pid == me.pid else process_name(proc), times.user + times.system,
                             proc.create_time())
        except psutil.NoSuchProcess:
            pass
    return out


def adopt_orphans() -> None:
    """Make this process the Linux child subreaper of everything it starts: a process whose
    parent exits (the servers ``ray start`` leaves running, an agent whose raylet died) is
    re-parented to this process instead of init, so it stays among this process's children
    and is found and stopped with them."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_CHILD_SUBREAPER)")


def stop(procs: list[psutil.Process], grace_s: float = STOP_GRACE_S) -> list[psutil.Process]:
    """SIGTERM to every process, SIGKILL to those alive ``grace_s`` later; the processes
    still alive after that (none, normally). Never ``ray stop``, which stops every Ray on the
    machine."""
    for proc in procs:
        try:
            proc.terminate()
        except psutil.NoSuchProcess:
            pass
    _, alive = psutil.wait_procs(procs, timeout=grace_s)
    for proc in alive:
        try:
            proc.kill()
        except psutil.NoSuchProcess:
            pass
    return psutil.wait_procs(alive, timeout=5)[1]


def free_port() -> int:
    """A loopback TCP port nothing listens at (bound and closed again)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Head:
    """A Ray head this process started: its address (for ``--address``) and its processes."""

    address: str
    known: set[int]  # this process's descendants before the head started: not the head's

    def processes(self) -> list[psutil.Process]:
        """The head's processes: servers, agents and workers (this process is their subreaper)."""
        return [proc for proc in psutil.Process().children(recursive=True) if proc.pid not in self.known]


@contextmanager
def ray_head(cpus: int, temp_dir: Path) -> Iterator[Head]:
    """A persistent Ray on this machine as docs/campaigns.md starts one for many campaigns:
    ``ray start --head --num-cpus cpus`` on loopback with ``RAY_preload_python_modules`` set,
    its session files under ``temp_dir`` (so ``/tmp/ray`` and its current-cluster file stay as
    they are). Stopped on the way out, also after an error, Ctrl-C or SIGTERM: every process
    it started (this process adopts them: :func:`adopt_orphans`) is terminated, then killed.
    Started in a session of its own, so a terminal's Ctrl-C reaches the bench alone, which then
    stops the head. Nothing else may start processes from this process meanwhile (they would
    be taken for the head's)."""
    adopt_orphans()
    port = free_port()
    env = {**os.environ, LOOPBACK_ENV: "0", "RAY_preload_python_modules": ",".join(PRELOAD_MODULES)}
    head = Head(f"127.0.0.1:{port}", {proc.pid for proc in psutil.Process().children(recursive=True)})
    try:
        started = subprocess.run([str(Path(sys.executable).with_name("ray")), "start", "--head", f"--port={port}",
                                  f"--num-cpus={cpus}", f"--temp-dir={temp_dir}", "--include-dashboard=false",
                                  "--disable-usage-stats"], env=env, capture_output=True,
                                 timeout=HEAD_START_TIMEOUT_S, start_new_session=True)
        if started.returncode != 0:
            raise RuntimeError(f"ray start --head (session files in {temp_dir}) failed: "
                               f"{started.stderr.decode(errors='replace')[-2000:]}")
        yield head
    finally:
        left = stop(head.processes())
        if left:
            print(f"campaign_bench: processes of the Ray head left running: {[p.pid for p in left]}", file=sys.stderr)


def fly_once(campaign_file: Path, out: Path, workers: int, head: Head | None = None) -> dict:
    """Check the campaign, start a local Ray with ``workers`` CPUs (or join ``head``), plan and
    fly the campaign (the command line's order), report timings and numba."""
    campaign = check(campaign_file, out, resume=False)
    start = time.perf_counter()
    with ray_cluster(workers=None if head else workers, address=head and head.address) as cpus:  # loopback mode before ray's import
        import ray

        ray_start = time.perf_counter() - start
        p = plan(campaign_file, out, resume=False, checked=campaign)  # while the workers import the flight code
        write_inputs(p)
        planning = time.perf_counter() - start - ray_start
        written: list[tuple[float, float]] = []  # (s since begin, the run's own wall time s) per row
        before, begin, begin_epoch = processes(), time.perf_counter(), time.time()
        fly(p, cpus, progress=False,
            observe=lambda row: written.append((time.perf_counter() - begin, float(row["wall_time_s"]))))
        wall, after = time.perf_counter() - begin, processes()
        report = ray.remote(numba_cache_report).options(num_cpus=1)
        by_pid = {pid: (hits, misses) for pid, hits, misses in ray.get([report.remote() for _ in range(4 * cpus)])}
    rows = read_rows(out / RUNS_FILE, p.columns)
    used = {pid: (name, t - before.get(pid, (name, 0.0, 0.0))[1]) for pid, (name, t, _) in after.items()}
    flew = set(by_pid)  # the workers (numba_cache_report ran in each of them)
    by_name: dict[str, float] = {}  # the driver and Ray's own processes (servers and agents)
    for pid, (name, t) in used.items():
        if pid not in flew:
            by_name[name] = by_name.get(name, 0.0) + t
    worker_cpu = sum(t for pid, (_, t) in used.items() if pid in flew)
    walls = sorted(float(row["wall_time_s"]) for row in rows)
    return {"workers": cpus, "ray_start_s": ray_start, "planning_s": planning, "wall_s": wall, "runs": len(rows),
            "first_row_s": written[0][0], "first_row_own_s": written[0][1],
            "sum_run_wall_s": sum(walls), "slowest": walls[-cpus:], "median_run_s": statistics.median(walls),
            "numba": by_pid, "rows": rows, "worker_cpu_s": worker_cpu,
            "other_cpu_s": sum(by_name.values()), "cpu_by_name": by_name,
            "worker_started_s": sorted(start - begin_epoch for pid, (_, _, start) in after.items() if pid in flew)}


def overhead_pct(r: dict) -> float:
    """The campaign's wall time against its runs' own wall times shared over the workers, %."""
    return 100.0 * (r["wall_s"] / (r["sum_run_wall_s"] / r["workers"]) - 1.0)


def first_row_delay_s(r: dict) -> float:
    """How long after its own flight the first row was written: the worker's start, importing
    the flight code, and that run's metrics (s)."""
    return r["first_row_s"] - r["first_row_own_s"]


def report(results: dict[int, dict], duration_s: float, start_name: str) -> None:
    """The breakdown of one mode's campaigns, then its four lines."""
    for workers, r in results.items():
        numba = ", ".join(f"pid {pid}: {hits} from cache, {misses} compiled" for pid, (hits, misses) in r["numba"].items())
        print(f"{workers} worker(s): {r['runs']} runs of {duration_s:g} s in {r['wall_s']:.2f} s "
              f"(apart: {start_name} {r['ray_start_s']:.2f} s, then planning and writing the inputs "
              f"{r['planning_s']:.2f} s; {r['ray_start_s'] + r['planning_s'] + r['wall_s']:.2f} s in all); runs' own wall times: sum {r['sum_run_wall_s']:.2f} s, "
              f"median {r['median_run_s'] * 1e3:.1f} ms, slowest {', '.join(f'{s:.2f}' for s in r['slowest'])} s "
              f"(each worker's first run loads the numba cache); numba in workers: {numba}; CPU during the "
              f"campaign: workers {r['worker_cpu_s']:.2f} s, driver and Ray's servers {r['other_cpu_s']:.2f} s "
              f"({100 * r['other_cpu_s'] / r['worker_cpu_s']:.1f} % of the workers')")
    rate = {w: r["runs"] / r["wall_s"] for w, r in results.items()}
    overhead = {w: overhead_pct(r) for w, r in results.items()}
    for w, r in results.items():
        start = first_row_delay_s(r)
        per_run = (r["wall_s"] - start - r["sum_run_wall_s"] / w) / (r["runs"] / w)
        print(f"{w} worker(s), where the overhead goes: the first row was written {r['first_row_s']:.2f} s after the "
              f"first chunk was handed out, {start:.2f} s past its own flight (the worker's start, importing the "
              f"flight code, and that run's metrics: {100 * start / (r['sum_run_wall_s'] / w):.1f} points); "
              f"after it {per_run * 1e3:.1f} ms a run besides the flight (metrics, row, dispatch, tail); the "
              f"worker processes started {', '.join(f'{s:+.2f}' for s in r['worker_started_s'])} s from the first "
              f"chunk; CPU during the campaign: "
              + ", ".join(f"{name} {t:.2f} s" for name, t in sorted(r["cpu_by_name"].items(), key=lambda x: -x[1])
                          if t >= 0.005))
    print(f"campaign 1 worker: {rate[1]:.1f} runs/s")
    print(f"campaign 2 workers: {rate[2]:.1f} runs/s")
    print(f"scaling: {rate[2] / rate[1]:.2f}")
    print(f"overhead: {overhead[1]:.1f} % (1 worker), {overhead[2]:.1f} % (2 workers)")


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tailsitter_bringup.campaign_bench", description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=5.0, metavar="S", help="sim seconds per flight (default 5)")
    p.add_argument("--mode", choices=["local", "head", "both"], default="both",
                   help="local: a local Ray per campaign (the default of the command line); head: a persistent "
                        "`ray start --head` the campaign joins with --address; both (default)")
    args = p.parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)  # `kill PID`: stop as Ctrl-C does (the head is stopped)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} CPUs)")
    modes: dict[str, dict[int, dict]] = {"local": {}, "head": {}}
    first_on_head: dict[int, dict] = {}  # a head's first campaign (its raylet waits for the first job's workers)
    with tempfile.TemporaryDirectory(prefix="campaign-bench-") as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(yaml.safe_dump(bench_campaign(args.duration)))
        for workers in (1, 2):
            if args.mode in ("local", "both"):
                modes["local"][workers] = fly_once(path, Path(tmp) / f"local-{workers}", workers)
            if args.mode in ("head", "both"):
                with ray_head(workers, Path(tmp) / f"head-{workers}") as head:  # the first campaign, then the measured one
                    first_on_head[workers] = fly_once(path, Path(tmp) / f"head-{workers}-first", workers, head)
                    modes["head"][workers] = fly_once(path, Path(tmp) / f"head-{workers}-out", workers, head)
    rows = [specification_rows(r["rows"]) for results in (*modes.values(), first_on_head) for r in results.values()]
    same = all(r == rows[0] for r in rows)
    print(f"rows identical in every campaign (1 and 2 workers{', both modes' if args.mode == 'both' else ''}): "
          f"{'yes' if same else 'NO'}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    for mode, title in (("local", "local Ray (no --address: the campaign starts Ray with --workers CPUs and stops it)"),
                        ("head", "persistent Ray (`ray start --head --num-cpus N`, preload set; the campaign joins "
                                 "with --address)")):
        if modes[mode]:
            print(f"\n{title}:")
            for w, r in first_on_head.items() if mode == "head" else ():
                print(f"the head's first campaign, {w} worker(s), not counted below: {r['runs'] / r['wall_s']:.1f} "
                      f"runs/s, overhead {overhead_pct(r):.1f} %, first row "
                      f"{first_row_delay_s(r):.2f} s past its own flight, joining {r['ray_start_s']:.2f} s")
            report(modes[mode], args.duration, "Ray's start" if mode == "local" else "joining the head")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
