"""Benchmark (not a test): ``python -m tailsitter_wnn_id.bench``.

Times one online update (screening, estimate, learning, guard) of each 12-output identifier
with its default configuration on a seeded random walk, after 200 warm-up updates; prints
the median and 90th percentile in microseconds of the thread's CPU time (the cost on one
core, insensitive to waiting for a shared CPU) and the median wall time. The last line is
``wnn update: N us``: the CPU-time median of the paper-faithful network.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from .factory import make_identifier


def time_updates(name: str, updates: int, clock, seed: int = 0) -> np.ndarray:
    """``clock`` (ns) time of each of ``updates`` calls of ``update``, microseconds."""
    rng = np.random.default_rng(seed)
    n = updates + 200
    ys = np.cumsum(0.01 * rng.standard_normal((n, 12)), axis=0)
    us = 0.5 + 0.02 * rng.standard_normal((n, 4))
    ident = make_identifier(name, None, seed)
    for k in range(200):
        ident.update(us[k], ys[k])
    times = np.empty(updates)
    for k in range(updates):
        start = clock()
        ident.update(us[200 + k], ys[200 + k])
        times[k] = clock() - start
    return times / 1e3


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tailsitter_wnn_id.bench", description=__doc__.split("\n")[0])
    parser.add_argument("--updates", type=int, default=5000, help="timed updates per identifier")
    args = parser.parse_args(argv)
    results = {}
    for name in ("rls", "wnn_sp", "wnn"):
        cpu = time_updates(name, args.updates, time.thread_time_ns)
        wall = time_updates(name, args.updates, time.perf_counter_ns)
        results[name] = float(np.median(cpu))
        print(f"{name:7s} CPU median {results[name]:7.1f} us  p90 {np.percentile(cpu, 90):7.1f} us"
              f"   wall median {np.median(wall):7.1f} us")
    print(f"wnn update: {results['wnn']:.0f} us")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
