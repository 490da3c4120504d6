"""Bring your own node: the example fixed-gain PID (examples/fixed_pid_controller) flies a
short cruise in the awpid node's place through bringup (``--node awpid=...``), in lockstep,
recorded like any run, to a verdict; every recorded command is what its in-process core
(the CommandSource protocol) answers to the recorded measurements, bit for bit."""
import json

import numpy as np
import pytest

from examples.fixed_pid_controller.controller import from_phase
from tailsitter_bringup.analysis.bagread import read_run
from tailsitter_bringup.command_source import CommandOutput, CommandSource
from tailsitter_bringup.flight.config import load_phase
from tailsitter_bringup.flight.flight import initial_command
from tailsitter_sim import Simulator

pytestmark = pytest.mark.ros

NODE = "examples.fixed_pid_controller.node"


def test_the_example_controller_flies_the_cruise_through_bringup(tmp_path, bringup):
    run = bringup(tmp_path / "run", "--phase", "cruise", "--duration", "10",
                  "--node", f"awpid={NODE}")
    code = run.communicate(timeout_s=180)
    metrics = json.loads((run.out_dir / "metrics.json").read_text())
    assert metrics["steps"] == 1000 and metrics["verdict"] in ("success", "failed")
    assert code == 0 and metrics["verdict"] == "success", run.stderr[-3000:]
    assert "awpid: ready" in (run.out_dir / "logs" / "awpid.log").read_text()

    recorded = read_run(run.out_dir, progress=False)
    cfg = load_phase("cruise", overrides={"duration_s": 10.0})
    core = from_phase(cfg, initial_command(cfg, Simulator(cfg.vehicle, cfg.sim, 0)))
    assert isinstance(core, CommandSource)
    replies = [core.step(k / cfg.sim.rate_hz, x13, np.zeros((12, 4)), air)
               for k, (x13, air) in enumerate(zip(recorded.measured.values,
                                                  recorded.measured_air_data.values))]
    assert all(isinstance(out, CommandOutput) for out in replies)
    assert np.array_equal(recorded.actuators.values, [out.command for out in replies])
    assert np.array_equal(recorded.reference.values, [out.reference for out in replies])
    assert np.array_equal(recorded.actuators.t_ns, recorded.measured.t_ns)  # answered by stamp
