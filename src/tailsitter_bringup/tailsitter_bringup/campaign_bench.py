"""Benchmark (not a test): how fast the campaign runner flies, and what it costs on top.

``python -m tailsitter_bringup.campaign_bench [--duration S]`` flies one campaign of 200 short
flights (take-off and cruise, seeds 0-99, light turbulence, sensor noise, ``--duration`` s each)
on a local Ray with 1 worker and again with 2, and prints::

    campaign 1 worker: N runs/s
    campaign 2 workers: N runs/s
    scaling: R
    overhead: P1 % (1 worker), P2 % (2 workers)

A campaign's wall time runs from its first task submitted to its last row written (Ray's
start-up is printed apart). Overhead is that wall time against the runs' own wall times
(runs.csv ``wall_time_s``) shared over the workers: wall / (sum / workers) - 1. It also prints
the first run of each worker against the median run (the numba kernels load from their cache
files once per worker) and the workers' numba cache hits and compilations, and checks that both
worker counts wrote the same rows, and the CPU time the driver and Ray's own processes used
against the workers' (less sensitive to other load than the wall times, and what two cores must
also find room for). Timings depend on the machine's load: quote them with it.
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

from .campaign.driver import fly, plan, write_inputs
from .campaign.engine import ray_cluster
from .campaign.table import RUNS_FILE, read_rows, specification_rows

RUNS = 200
JIT_MODULES = ("tailsitter_sim.dynamics", "tailsitter_sim.stepping", "tailsitter_sim.frames",
               "tailsitter_awpid.pid", "tailsitter_wnn_id.wnn_kernels")
"""Modules whose numba-compiled functions (cache=True) the flights call."""


def bench_campaign(duration_s: float) -> dict:
    return {"name": "bench", "phases": ["takeoff", "cruise"], "seeds": {"start": 0, "count": RUNS // 2},
            "turbulence": ["light"], "sensor_noise": [True], "overrides": {"duration_s": duration_s}}


def numba_cache_report() -> tuple[int, int, int]:
    """(pid, functions loaded from the cache, functions compiled) in this worker process."""
    import importlib

    hits = misses = 0
    for name in JIT_MODULES:
        module = importlib.import_module(name)
        for value in vars(module).values():
            stats = getattr(value, "stats", None)
            if stats is not None and hasattr(stats, "cache_hits"):
                hits += bool(stats.cache_hits)
                misses += bool(stats.cache_misses)
    return os.getpid(), hits, misses


def cpu_seconds() -> dict[int, tuple[str, float]]:
    """pid -> (name, user + system CPU s) of this process and every process it started."""
    out = {}
    me = psutil.Process()
    for proc in [me, *me.children(recursive=True)]:
        try:
            times = proc.cpu_times()
            out[proc.pid] = ("driver" if proc.pid == me.pid else proc.name(), times.user + times.system)
        except psutil.NoSuchProcess:
            pass
    return out


def fly_once(campaign_file: Path, out: Path, workers: int) -> dict:
    """Start a local Ray with ``workers`` CPUs, fly the campaign, report timings and numba."""
    start = time.perf_counter()
    with ray_cluster(workers=workers) as cpus:  # sets up Ray's loopback mode before ray is imported
        import ray

        ray_start = time.perf_counter() - start
        p = plan(campaign_file, out, resume=False)
        write_inputs(p)
        before, begin = cpu_seconds(), time.perf_counter()
        fly(p, cpus, progress=False)
        wall, after = time.perf_counter() - begin, cpu_seconds()
        report = ray.remote(numba_cache_report).options(num_cpus=1)
        by_pid = {pid: (hits, misses) for pid, hits, misses in ray.get([report.remote() for _ in range(4 * cpus)])}
    rows = read_rows(out / RUNS_FILE, p.columns)
    used = {pid: (name, t - before.get(pid, (name, 0.0))[1]) for pid, (name, t) in after.items()}
    worker_cpu = sum(t for name, t in used.values() if name.startswith("ray::"))
    walls = sorted(float(row["wall_time_s"]) for row in rows)
    return {"workers": workers, "ray_start_s": ray_start, "wall_s": wall, "runs": len(rows),
            "sum_run_wall_s": sum(walls), "slowest": walls[-workers:], "median_run_s": statistics.median(walls),
            "numba": by_pid, "rows": rows, "worker_cpu_s": worker_cpu,
            "other_cpu_s": sum(t for name, t in used.values() if not name.startswith("ray::"))}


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
                  f"(Ray start {r['ray_start_s']:.1f} s apart); runs' own wall times: sum {r['sum_run_wall_s']:.2f} s, "
                  f"median {r['median_run_s'] * 1e3:.1f} ms, slowest {', '.join(f'{s:.2f}' for s in r['slowest'])} s "
                  f"(each worker's first run loads the numba cache); numba in workers: {numba}; CPU during the "
                  f"campaign: workers {r['worker_cpu_s']:.2f} s, driver and Ray's servers {r['other_cpu_s']:.2f} s "
                  f"({100 * r['other_cpu_s'] / r['worker_cpu_s']:.1f} % of the workers')")
    same = specification_rows(results[1]["rows"]) == specification_rows(results[2]["rows"])
    rate = {w: r["runs"] / r["wall_s"] for w, r in results.items()}
    overhead = {w: 100.0 * (r["wall_s"] / (r["sum_run_wall_s"] / w) - 1.0) for w, r in results.items()}
    print(f"rows identical with 1 and 2 workers: {'yes' if same else 'NO'}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"campaign 1 worker: {rate[1]:.1f} runs/s")
    print(f"campaign 2 workers: {rate[2]:.1f} runs/s")
    print(f"scaling: {rate[2] / rate[1]:.2f}")
    print(f"overhead: {overhead[1]:.1f} % (1 worker), {overhead[2]:.1f} % (2 workers)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
