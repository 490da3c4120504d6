"""A full cruise through bringup: exit 0, a bag both readers open, one message per step on
every step topic, and states, commands and metrics (computed from the recording alone) equal
to the in-process run, bit for bit."""
import json

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from tailsitter_bringup.analysis.bagread import read_run
from tailsitter_bringup.flight.config import load_phase, phase_file
from tailsitter_bringup.flight.metrics import write_metrics
from tailsitter_bringup.flight.runner import run_inprocess
from tailsitter_sim.ros import topics

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STEP_TOPICS = (topics.CLOCK, topics.STATE, topics.STATE_MEASURED, topics.EULER, topics.IMU,
               topics.AIR_DATA, topics.AIR_DATA_MEASURED, topics.ACTUATORS, topics.WNN_ESTIMATE,
               topics.WNN_SENSITIVITY, topics.WNN_ERROR, topics.identifier_estimate("wnn"),
               topics.REFERENCE, topics.AWPID_GAINS, topics.WIND_ESTIMATE)
RUN_ONLY_KEYS = ("backend", "wall_time_s", "realtime", "domain_id", "late_commands",
                 "rejected_inputs")


def test_cruise_graph_equals_inprocess(tmp_path, bringup):
    run = bringup(tmp_path / "run", "--phase", "cruise", "--seed", "3")
    code = run.communicate(timeout_s=240)
    assert code == 0, run.stderr[-3000:]
    assert "phase cruise (ros, seed 3): SUCCESS" in run.stdout

    reference = run_inprocess(load_phase("cruise"), seed=3)
    steps = reference.record.steps
    assert steps == 3000

    with AnyReader([run.out_dir], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert all(c.msgtype == topics.topic(c.topic).type for c in reader.connections)
    assert {t: counts[t] for t in STEP_TOPICS} == {t: steps for t in STEP_TOPICS}
    with open(next(run.out_dir.glob("*.mcap")), "rb") as f:
        mcap_counts = {}
        for _, channel, _ in make_reader(f).iter_messages():
            mcap_counts[channel.topic] = mcap_counts.get(channel.topic, 0) + 1
    assert mcap_counts == {t: n for t, n in counts.items() if n}

    recorded = read_run(run.out_dir, progress=False)
    assert np.array_equal(recorded.state.values, reference.record.x_true)
    assert np.array_equal(recorded.measured.values, reference.record.x_meas)
    assert np.array_equal(recorded.actuators.values, reference.record.commands)
    assert np.array_equal(recorded.reference.values, reference.record.reference)
    assert np.array_equal(recorded.wind_estimate.values, reference.record.wind_estimate)

    graph_metrics = json.loads((run.out_dir / "metrics.json").read_text())
    inprocess_metrics = json.loads(write_metrics(reference.metrics, tmp_path).read_text())
    assert graph_metrics["backend"] == "ros" and graph_metrics["late_commands"] == 0
    assert _run_independent(graph_metrics) == _run_independent(inprocess_metrics)


def _run_independent(metrics: dict) -> dict:
    """metrics.json without what differs by how the run was made (backend, wall time, ...)."""
    assert metrics["identifier_counters"], "counters recorded"
    return {k: v for k, v in metrics.items() if k not in RUN_ONLY_KEYS}


def test_identification_graph_equals_inprocess(tmp_path, bringup):
    """Open loop: awpid sends the seeded excitation instead of the controller's command."""
    run = bringup(tmp_path / "run", "--phase", "identification", "--duration", "3")
    assert run.communicate(timeout_s=180) == 0, run.stderr[-3000:]
    reference = run_inprocess(load_phase("identification", overrides={"duration_s": 3.0}), seed=0)
    recorded = read_run(run.out_dir, progress=False)
    assert np.array_equal(recorded.state.values, reference.record.x_true)
    assert np.array_equal(recorded.actuators.values, reference.record.commands)
    assert recorded.reference is None and recorded.gains is None  # no controller, no reference
    graph_metrics = json.loads((run.out_dir / "metrics.json").read_text())
    inprocess_metrics = json.loads(write_metrics(reference.metrics, tmp_path).read_text())
    assert _run_independent(graph_metrics) == _run_independent(inprocess_metrics)


def test_perturbed_cruise_with_faults_and_parameter_changes_graph_equals_inprocess(tmp_path, bringup):
    """The sim node applies the perturbation and the faults, awpid and wnn_id the phase's
    parameter_schedule, at the same step boundaries as the in-process runner: the recording
    equals the in-process run bit for bit, fault and parameter events included."""
    data = yaml.safe_load(phase_file("cruise")[0])
    data["sim"]["faults"] = [{"t": 0.8, "kind": "thrust_scale", "value": 0.7},
                             {"t": 1.2, "kind": "surface_stuck", "channel": "delta_r", "value": 0.05}]
    kp = 1.4 * data["controller"]["channels"]["delta_e"]["gains"]["kp"]
    data["parameter_schedule"] = [
        {"t": 1.0, "node": "awpid", "name": "controller.channels.delta_e.gains.kp", "value": kp},
        {"t": 0.455, "node": "wnn_id", "name": "identifiers.run.wnn.mu_w", "value": 0.5}]
    path = tmp_path / "cruise_faults.yaml"
    path.write_text(yaml.safe_dump(data))
    run = bringup(tmp_path / "run", "--config", str(path), "--duration", "2", "--perturb", "mass_scale=1.1")
    assert run.communicate(timeout_s=180) == 0, run.stderr[-3000:]
    cfg = load_phase(path, overrides={"duration_s": 2.0, "sim": {"perturbation": {"mass_scale": 1.1}}})
    reference = run_inprocess(cfg, seed=0)
    recorded = read_run(run.out_dir, progress=False)
    assert np.array_equal(recorded.state.values, reference.record.x_true)
    assert np.array_equal(recorded.actuators.values, reference.record.commands)
    faults = [e.body for e in recorded.events if e.kind == "fault"]
    assert [(e["step"], e["detail"].split(",")[0]) for e in faults] == [
        (80, "thrust_scale 0.7 (k_motor 28.45 m/s)"), (120, "surface_stuck delta_r at 0.05 rad")]
    changes = [e.body for e in recorded.events if e.kind == topics.PARAMETER_EVENT]
    assert [(e["node"], e["origin"], e["step"], e["name"], e["value"]) for e in changes] == [
        ("wnn_id", "identifier", 46, "identifiers.run.wnn.mu_w", 0.5),
        ("awpid", "controller", 100, "controller.channels.delta_e.gains.kp", kp)]
    assert recorded.gains.values[100, 3] == pytest.approx(kp, rel=1e-6)  # delta_e kp, adapted once
    graph_metrics = json.loads((run.out_dir / "metrics.json").read_text())
    inprocess_metrics = json.loads(write_metrics(reference.metrics, tmp_path).read_text())
    assert _run_independent(graph_metrics) == _run_independent(inprocess_metrics)


def test_mission_graph_equals_inprocess(tmp_path, bringup):
    """The mission's first 30 s (take-off, front transition, into the route) through the graph:
    every mode change on /tailsitter/mode in order, and the recording equal to the in-process run."""
    run = bringup(tmp_path / "run", "--phase", "mission", "--duration", "30")
    code = run.communicate(timeout_s=300)
    assert code == 1, run.stderr[-3000:]  # exit 1: cut at 30 s, the mission has not landed
    assert "phase mission (ros, seed 0): FAILED" in run.stdout
    reference = run_inprocess(load_phase("mission", overrides={"duration_s": 30.0}), seed=0)
    modes = [name[len("mode:"):] for _, name in reference.record.events if name.startswith("mode:")]
    assert modes == ["takeoff", "front_transition", "fixed_wing"]
    with AnyReader([run.out_dir], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        connections = [c for c in reader.connections if c.topic == topics.MODE]
        published = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages(connections)]
    assert published == modes
    recorded = read_run(run.out_dir, progress=False)
    assert np.array_equal(recorded.state.values, reference.record.x_true)
    assert np.array_equal(recorded.actuators.values, reference.record.commands)
    graph_metrics = json.loads((run.out_dir / "metrics.json").read_text())
    inprocess_metrics = json.loads(write_metrics(reference.metrics, tmp_path).read_text())
    assert _run_independent(graph_metrics) == _run_independent(inprocess_metrics)
