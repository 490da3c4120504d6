"""Benchmark (not a test): how fast the campaign runner flies, and what it costs on top.

``python -m tailsitter_bringup.campaign_bench [--duration S]`` flies one campaign of 200 short
flights (take-off and cruise, seeds 0-99, light turbulence, sensor noise, ``--duration`` s each)
on a local Ray with 1 worker and again with 2, and prints::

    campaign 1 worker: N runs/s
    campaign 2 workers: N runs/s
    scaling: R
    overhead: P1 % (1 worker), P2 % (2 workers)

The campaign is checked, Ray started, the campaign planned and flown in the command line's
order. A campaign's wall time runs from its first chunk of runs handed to Ray to its last row
written. Ray's start and the planning after it are printed apart, with the sum of all three
(what a user waits for once the campaign is checked). The workers import the flight code as they start, about when Ray's
start ends, so the planning overlaps their import; what of it outlasts the planning is inside
the campaign's wall time (the workers' start). A run's own wall time is runs.csv ``wall_time_s``: the
in-process runner's timer, which covers building the flight from its resolved configuration
(plant, controller, identifiers, recorder) and flying it to the end, in the worker; not
computing its metrics, making its row, Ray's dispatch or writing the row. Overhead is the
campaign's wall time against the runs' own wall times shared over the workers:
wall / (sum / workers) - 1. Where it goes: the first row's delay past its own flight (the
worker's start and that run's metrics), and the rest per run; when the worker processes
started, from the first chunk (Ray starts one per CPU while ``ray.init`` connects the driver,
so they start before it). It also prints the first run of each worker against the median run
(the numba kernels load from their cache files once per worker, inside that run's own wall
time) and the workers' numba cache hits and compilations, checks that both worker counts wrote
the same rows, and prints the CPU time the driver and Ray's own processes used against the
workers', in total and per process (less sensitive to other load than the wall times, and
what two cores must also find room for). Timings depend on the machine's load: quote them
with it.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import psutil
import yaml

from .campaign.driver import check, fly, plan, write_inputs
from .campaign.engine import ray_cluster
from .campaign.table import RUNS_FILE, read_rows, specification_rows

RUNS = 200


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
    ("driver") and every process it started."""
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


def fly_once(campaign_file: Path, out: Path, workers: int) -> dict:
    """Check the campaign, start a local Ray with ``workers`` CPUs, plan and fly the campaign
    (the command line's order), report timings and numba."""
    campaign = check(campaign_file, out, resume=False)
    start = time.perf_counter()
    with ray_cluster(workers=workers) as cpus:  # sets up Ray's loopback mode before ray is imported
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
    return {"workers": workers, "ray_start_s": ray_start, "planning_s": planning, "wall_s": wall, "runs": len(rows),
            "first_row_s": written[0][0], "first_row_own_s": written[0][1],
            "sum_run_wall_s": sum(walls), "slowest": walls[-workers:], "median_run_s": statistics.median(walls),
            "numba": by_pid, "rows": rows, "worker_cpu_s": worker_cpu,
            "other_cpu_s": sum(by_name.values()), "cpu_by_name": by_name,
            "worker_started_s": sorted(start - begin_epoch for pid, (_, _, start) in after.items() if pid in flew)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tailsitter_bringup.campaign_bench", description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=5.0, metavar="S", help="sim seconds per flight (default 5)")
    args = p.parse_args(argv)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} CPUs)")
    results = {}
    with tempfile.TemporaryDirectory(prefix="campaign-bench-") as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(yaml.safe_dump(bench_campaign(args.duration)))
        for workers in (1, 2):
            r = results[workers] = fly_once(path, Path(tmp) / f"out-{workers}", workers)
            numba = ", ".join(f"pid {pid}: {hits} from cache, {misses} compiled" for pid, (hits, misses) in r["numba"].items())
            print(f"{workers} worker(s): {r['runs']} runs of {args.duration:g} s in {r['wall_s']:.2f} s "
                  f"(apart: Ray's start {r['ray_start_s']:.2f} s, then planning and writing the inputs "
                  f"{r['planning_s']:.2f} s; {r['ray_start_s'] + r['planning_s'] + r['wall_s']:.2f} s in all); runs' own wall times: sum {r['sum_run_wall_s']:.2f} s, "
                  f"median {r['median_run_s'] * 1e3:.1f} ms, slowest {', '.join(f'{s:.2f}' for s in r['slowest'])} s "
                  f"(each worker's first run loads the numba cache); numba in workers: {numba}; CPU during the "
                  f"campaign: workers {r['worker_cpu_s']:.2f} s, driver and Ray's servers {r['other_cpu_s']:.2f} s "
                  f"({100 * r['other_cpu_s'] / r['worker_cpu_s']:.1f} % of the workers')")
    same = specification_rows(results[1]["rows"]) == specification_rows(results[2]["rows"])
    rate = {w: r["runs"] / r["wall_s"] for w, r in results.items()}
    overhead = {w: 100.0 * (r["wall_s"] / (r["sum_run_wall_s"] / w) - 1.0) for w, r in results.items()}
    for w, r in results.items():
        start = r["first_row_s"] - r["first_row_own_s"]
        per_run = (r["wall_s"] - start - r["sum_run_wall_s"] / w) / (r["runs"] / w)
        print(f"{w} worker(s), where the overhead goes: the first row was written {r['first_row_s']:.2f} s after the "
              f"first chunk was handed out, {start:.2f} s past its own flight (the worker's start, importing the "
              f"flight code, and that run's metrics: {100 * start / (r['sum_run_wall_s'] / w):.1f} points); "
              f"after it {per_run * 1e3:.1f} ms a run besides the flight (metrics, row, dispatch, tail); the "
              f"worker processes started {', '.join(f'{s:+.2f}' for s in r['worker_started_s'])} s from the first "
              f"chunk; CPU during the campaign: "
              + ", ".join(f"{name} {t:.2f} s" for name, t in sorted(r["cpu_by_name"].items(), key=lambda x: -x[1])
                          if t >= 0.005))
    print(f"rows identical with 1 and 2 workers: {'yes' if same else 'NO'}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"campaign 1 worker: {rate[1]:.1f} runs/s")
    print(f"campaign 2 workers: {rate[2]:.1f} runs/s")
    print(f"scaling: {rate[2] / rate[1]:.2f}")
    print(f"overhead: {overhead[1]:.1f} % (1 worker), {overhead[2]:.1f} % (2 workers)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
