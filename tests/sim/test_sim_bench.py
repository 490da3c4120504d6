"""The benchmark runs and ends with the line the README quotes (the figure itself is not asserted)."""
import re
import subprocess
import sys


def test_bench_prints_plant_steps_per_second_last():
    out = subprocess.run([sys.executable, "-m", "tailsitter_sim.bench", "--steps", "2000"],
                         check=True, capture_output=True, text=True, timeout=120)
    assert re.fullmatch(r"plant: \d+ steps/s", out.stdout.strip().splitlines()[-1])
