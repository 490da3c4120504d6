"""Benchmark: RK4 plant steps per second on one core.

    python -m tailsitter_sim.bench [--steps N] [--vehicle vbat] [--compare-interpreted]

Times ``Plant.rk4_step`` (the public call, argument checks included) from the vbat's cruise
trim with all inputs moving, best of three runs, after the JIT has been loaded. With
``--compare-interpreted`` it also runs the very same scalar kernels with numba disabled
(``NUMBA_DISABLE_JIT=1``, a subprocess) to show what the JIT buys. The last line is
``plant: N steps/s``.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np

from .plant import Plant
from .simulator import SimConfig, Simulator
from .trim import trim_level


def plant_steps_per_second(vehicle: str, steps: int, repeats: int = 3) -> float:
    plant = Plant(vehicle)
    trim = trim_level(plant, 7.2 if vehicle == "vbat" else 25.0)
    deltas = trim.delta + 0.02 * np.sin(np.arange(steps)[:, None] * np.array([0.01, 0.013, 0.007, 0.011]))
    plant.rk4_step(trim.x13, trim.delta, 0.005)  # load or compile the kernels
    best = float("inf")
    for _ in range(repeats):
        x = trim.x13.copy()
        start = time.perf_counter()
        for k in range(steps):
            x = plant.rk4_step(x, deltas[k], 0.005)
        best = min(best, time.perf_counter() - start)
    return steps / best


def simulator_steps_per_second(vehicle: str, steps: int) -> float:
    sim = Simulator(vehicle, SimConfig(), seed=0)
    trim = trim_level(sim.plant, 7.2 if vehicle == "vbat" else 25.0, pd=-100.0)
    sim.reset(trim.x13, trim.delta)
    sim.step(trim.delta)
    start = time.perf_counter()
    for _ in range(steps):
        sim.step(trim.delta)
    return steps / (time.perf_counter() - start)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000, help="RK4 steps per timed run")
    parser.add_argument("--vehicle", default="vbat", help="shipped vehicle name or YAML path")
    parser.add_argument("--compare-interpreted", action="store_true",
                        help="also time the same kernels with numba disabled (slow: uses steps/100)")
    args = parser.parse_args(argv)
    if args.compare_interpreted:
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        out = subprocess.run([sys.executable, "-m", "tailsitter_sim.bench", "--steps", str(max(args.steps // 100, 100)),
                              "--vehicle", args.vehicle], env=env, check=True, capture_output=True, text=True)
        print(f"interpreted (NUMBA_DISABLE_JIT=1) {out.stdout.strip().splitlines()[-1]}")
    sim_rate = simulator_steps_per_second(args.vehicle, max(args.steps // 20, 100))
    print(f"simulator (SimConfig defaults, {SimConfig().substeps} substeps): {sim_rate:,.0f} output steps/s")
    print(f"plant: {plant_steps_per_second(args.vehicle, args.steps):.0f} steps/s")


if __name__ == "__main__":
    main()
