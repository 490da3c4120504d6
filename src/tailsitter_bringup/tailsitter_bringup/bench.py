"""Benchmark (not a test): closed-loop steps per second.

``python -m tailsitter_bringup.bench --inprocess [--phase cruise] [--repeats 3]`` flies the
phase in process (plant, driving identifier, controller: runner.run_inprocess) ``repeats``
times and prints the best run, with the median cost of each component alone; the line
``inprocess CPU: N steps per CPU second`` (the flying thread's CPU time, which the machine's
load changes far less than the wall rate) and, last, ``inprocess: N steps/s`` (wall clock).
With ``--graph``, or with no flag, it then runs the ROS graph
(tailsitter_bringup.graph.graph_bench): the bare lockstep ring, the phase flown by the three
flight nodes alone, and a full lockstep run with the recorder, ending with ``bare ring: N
steps/s``, ``full graph: N steps/s``, ``ratio: R``. Timings depend on the machine's load: quote them with it.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np
from tailsitter_sim.frames import state12_from_x13

from .flight.config import PHASES, load_phase
from .flight.flight import Flight
from .flight.runner import run_inprocess


def component_costs(phase: str, calls: int = 2000) -> dict[str, float]:
    """Median microseconds of one sim step, one update per identifier and one controller step,
    each timed alone at the phase's initial state (the parts of a :class:`Flight`)."""
    flight = Flight(load_phase(phase), 0)
    sim, u0 = flight.sim, flight.u_prev
    x = sim.measured_x13()
    y = state12_from_x13(x)
    timed = {}
    for name, identifier in flight.identifiers.identifiers.items():
        timed[f"identifier {name}"] = lambda identifier=identifier: identifier.update(u0, y)
    if flight.cfg.controller is not None:
        sensitivity, air, force = np.zeros((12, 4)), sim.measured_air_data(), sim.imu()[1]
        timed["controller"] = lambda: flight.source.step(0.0, x, sensitivity, air, force)
    timed["sim step"] = lambda: sim.step(u0)
    costs = {}
    for label, call in timed.items():
        samples = []
        for _ in range(calls):
            start = time.perf_counter()
            call()
            samples.append(time.perf_counter() - start)
        costs[label] = 1e6 * statistics.median(samples)
    return costs


def inprocess_rate(phase: str, repeats: int) -> tuple[int, float, float]:
    """(steps, best steps/s, best steps per CPU second) of ``repeats`` in-process runs of the
    phase, seed 0. The CPU rate counts the flying thread's CPU time (``time.thread_time``):
    what a step costs on one core, which a loaded machine changes far less than the wall rate."""
    cfg = load_phase(phase)
    best, best_cpu = 0.0, 0.0
    steps = 0
    for _ in range(repeats):
        start = time.thread_time()
        metrics = run_inprocess(cfg, seed=0).metrics
        cpu_s = time.thread_time() - start
        steps = metrics["steps"]
        best = max(best, steps / metrics["wall_time_s"])
        best_cpu = max(best_cpu, steps / cpu_s)
    return steps, best, best_cpu


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tailsitter_bringup.bench", description=__doc__.splitlines()[0])
    p.add_argument("--inprocess", action="store_true", help="only the in-process closed loop (no ROS graph)")
    p.add_argument("--graph", action="store_true", help="also the ROS graph: bare ring, full graph, ratio (the default without --inprocess)")
    p.add_argument("--phase", choices=[ph for ph in PHASES if ph != "identification"], default="cruise")
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args(argv)
    for label, us in component_costs(args.phase).items():
        print(f"  {label:22s} {us:8.1f} us (median, alone)")
    steps, rate, cpu_rate = inprocess_rate(args.phase, args.repeats)
    print(f"{args.phase}: {steps} steps, best of {args.repeats} in-process runs")
    print(f"inprocess CPU: {cpu_rate:.0f} steps per CPU second (the flying thread's)")
    print(f"inprocess: {rate:.0f} steps/s")
    if args.graph or not args.inprocess:  # ends with bare ring / full graph / ratio lines
        from .graph.graph_bench import print_comparison

        print_comparison(args.phase)
    return 0


if __name__ == "__main__":
    sys.exit(main())
