"""report: from a run folder alone, every figure and table, RMS values equal to metrics.json."""
from __future__ import annotations

import copy
import dataclasses
import json
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml
from bagfactory import EXPECTED_FIGURES, PNG_MAGIC, write_run

from tailsitter_bringup.flight.config import load_phase
from tailsitter_bringup.flight.metrics import PAPER_TABLE7, FlightRecord, compute_metrics, write_metrics
from tailsitter_bringup.analysis.report import (
    ReportError, actuator_limits, load_run_config, main, make_report, rms_mismatches,
)
from tailsitter_sim.frames import x13_from_state12


WARMUP_S = 0.5  # the synthetic run lasts 2 s


def _run_folder(synthetic_run):
    """Resolved cruise config and a metrics.json computed in memory from the arrays that were
    recorded (not from the bag): what a run writes beside its bag."""
    config = load_phase("cruise", overrides={"criteria": {"identification_warmup_s": WARMUP_S}})
    (synthetic_run.path / "config.yaml").write_text(config.resolved_yaml())
    x13 = np.array([x13_from_state12(y) for y in synthetic_run.y12])
    rec = FlightRecord(
        t=synthetic_run.t, x_true=x13, x_meas=x13, commands=synthetic_run.delta,
        Va=np.linalg.norm(x13[:, 3:6], axis=1),
        reference=np.array([x13_from_state12(y) for y in synthetic_run.reference]),
        gains=synthetic_run.gains, estimates={config.identifiers.drive: synthetic_run.estimate},
        events=list(synthetic_run.events),
    )
    metrics = compute_metrics(rec, config.criteria, "cruise", "inprocess", 0, 0.25)
    write_metrics(metrics, synthetic_run.path)
    return json.loads((synthetic_run.path / "metrics.json").read_text())


@pytest.fixture(scope="module")
def synthetic_report(tmp_path_factory):
    """One report of one synthetic run folder (figures take seconds: made once per module)."""
    run = write_run(tmp_path_factory.mktemp("report") / "run")
    recorded = _run_folder(run)
    return run, recorded, make_report(run.path, run.path.parent / "out", progress=False)


def test_report_has_every_figure_and_table_and_the_runs_rms(synthetic_report):
    synthetic_run, recorded, report = synthetic_report
    assert report.mismatches == []
    assert report.metrics["tracking_rms"].keys() == recorded["tracking_rms"].keys()
    for key, value in recorded["tracking_rms"].items():
        assert math.isclose(report.metrics["tracking_rms"][key], value, rel_tol=1e-9), key
    assert report.metrics["identification_rms"]  # the drive identifier's, recomputed from the recording
    for name, rms in report.metrics["identification_rms"].items():
        for key, value in recorded["identification_rms"][name].items():
            assert math.isclose(rms[key], value, rel_tol=1e-9), (name, key)
    assert report.metrics["verdict"] == recorded["verdict"]

    text = report.path.read_text()
    assert {f.path.name for f in report.figures} == EXPECTED_FIGURES
    for f in report.figures:
        assert f"]({f.path.name})" in text and f.path.read_bytes()[:8] == PNG_MAGIC
    for criterion in recorded["criteria"]:
        assert f"| {criterion['name']} |" in text
    for key, paper in PAPER_TABLE7["cruise"].items():
        assert f"| {key} | rad | {recorded['tracking_rms'][key]:.4g} | {paper:.3f} (Fig. 15 " in text
    assert f"**Verdict: {recorded['verdict']}**" in text
    assert "Every RMS value recomputed from the bag equals the run's metrics.json" in text
    assert "rejected_input" in text


def test_a_different_metrics_json_is_named(synthetic_report):
    _, recorded, report = synthetic_report
    changed = copy.deepcopy(recorded)
    changed["tracking_rms"]["pn"] *= 1.001
    changed["identification_rms"]["rls"]["theta"] = None
    assert rms_mismatches(report.metrics, changed) == ["tracking_rms.pn", "identification_rms.rls.theta"]
    assert rms_mismatches(report.metrics, recorded) == []


@pytest.mark.parametrize("breakage", ["no_config", "bad_metrics", "bad_config"])
def test_bad_run_folder_is_rejected_naming_it(synthetic_run, breakage, capsys):
    _run_folder(synthetic_run)
    run_dir = synthetic_run.path
    if breakage == "no_config":
        (run_dir / "config.yaml").unlink()
    elif breakage == "bad_metrics":
        (run_dir / "metrics.json").write_text("{not json")
    else:
        (run_dir / "config.yaml").write_text("phase: cruise\nbogus_key: 1\n")
    assert main([str(run_dir), "--no-progress"]) == 2
    assert str(run_dir) in capsys.readouterr().err


@pytest.mark.parametrize("content, key", [
    ({"tracking_rms": [1, 2]}, "tracking_rms must be an object"),
    ({"tracking_rms": {"pn": "x"}}, "tracking_rms.pn must be a number"),
    ({"identification_rms": {"other": None}}, "identification_rms.other must be an object"),
    ({"identification_rms": [1]}, "identification_rms must be an object"),
])
def test_malformed_metrics_json_exits_2_naming_the_file_and_key(synthetic_run, content, key, capsys):
    _run_folder(synthetic_run)
    path = synthetic_run.path / "metrics.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), **content}))
    assert main([str(synthetic_run.path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {key}" in err, err


def test_missing_run_folder_exits_2(tmp_path):
    result = subprocess.run([sys.executable, "-m", "tailsitter_bringup.analysis.report", str(tmp_path / "nope")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert str(tmp_path / "nope") in result.stderr


def _resolved(phase: str, tmp_path):
    path = tmp_path / f"{phase}.yaml"
    path.write_text(load_phase(phase).resolved_yaml())
    return load_run_config(path)


def test_actuator_limits_are_the_vehicles_and_the_controllers(tmp_path):
    cruise = actuator_limits(_resolved("cruise", tmp_path))
    assert cruise["vehicle"]["delta_t"] == (0.0, 1.0)
    assert cruise["vehicle"]["delta_a"][0] == -cruise["vehicle"]["delta_a"][1] > -math.pi / 2
    assert cruise["controller"] == {name: tuple(ch.limits) for name, ch in zip(
        ("delta_a", "delta_e", "delta_t", "delta_r"), load_phase("cruise").controller.channels.ordered())}
    assert "controller" not in actuator_limits(_resolved("identification", tmp_path))


def test_resolved_config_is_read_only_where_the_report_needs_it(tmp_path):
    """A recording stays readable when the schema changes elsewhere; the report's own keys
    are still checked, naming the bad one."""
    data = yaml.safe_load(load_phase("cruise").resolved_yaml())
    data["controller"]["guidance"]["a_key_from_an_older_schema"] = 1.0
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(data))
    config = load_run_config(path)
    assert (config.phase, config.drive) == ("cruise", "rls")
    data["criteria"]["rms_roll_error"]["threshold"] = "low"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ReportError, match="criteria"):
        load_run_config(path)
    del data["identifiers"]
    data["criteria"]["rms_roll_error"]["threshold"] = 0.1
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ReportError, match="missing key identifiers.drive"):
        load_run_config(path)


def test_controller_limits_that_are_not_numbers_are_named(tmp_path):
    data = yaml.safe_load(load_phase("cruise").resolved_yaml())
    data["controller"]["channels"]["delta_e"]["limits"] = ["low", "high"]
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ReportError, match=r"config\.yaml: controller\.channels\.delta_e\.limits must be two numbers"):
        load_run_config(path)


def test_events_are_listed_one_row_per_kind(synthetic_run):
    from tailsitter_bringup.analysis.bagread import Event, read_run
    from tailsitter_bringup.analysis.report import _events_table

    run = read_run(synthetic_run.path, progress=False)
    guard = tuple(Event(0.01 * k, "identifier_guard:wnn", "{}") for k in range(500))
    rows = _events_table(dataclasses.replace(run, events=run.events + guard))
    assert "| identifier_guard:wnn | 500 | 0 | 4.99 | `{}` |" in rows
    assert sum(row.startswith("| rejected_input | 1 |") for row in rows) == 1


def test_a_recording_that_lost_commands_says_so(tmp_path):
    run = write_run(tmp_path / "lossy", lost_commands=range(50, 60))
    _run_folder(run)
    report = make_report(run.path, tmp_path / "out", progress=False)
    assert report.metrics["steps"] == 190
    assert ("**Incomplete recording:** 10 recorded states have no recorded answer "
            "(first at t = 0.5 s, last at t = 0.59 s)") in report.path.read_text()
