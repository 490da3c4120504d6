"""report: from a run folder alone, every figure and table, RMS values equal to metrics.json."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from tailsitter_bringup.config import load_phase
from tailsitter_bringup.metrics import FlightRecord, compute_metrics, write_metrics
from tailsitter_bringup.report import PAPER_TABLE7, make_report
from tailsitter_sim.frames import x13_from_state12

from test_figures import EXPECTED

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
        gains=synthetic_run.gains, estimates={"wnn": synthetic_run.estimate},
        events=list(synthetic_run.events),
    )
    metrics = compute_metrics(rec, config.criteria, "cruise", "inprocess", 0, 0.25)
    write_metrics(metrics, synthetic_run.path)
    return json.loads((synthetic_run.path / "metrics.json").read_text())


def test_report_has_every_figure_and_table_and_the_runs_rms(synthetic_run, tmp_path):
    recorded = _run_folder(synthetic_run)
    report = make_report(synthetic_run.path, tmp_path / "out", progress=False)
    assert report.mismatches == []
    for table in ("tracking_rms",):
        assert report.metrics[table].keys() == recorded[table].keys()
        for key, value in recorded[table].items():
            assert math.isclose(report.metrics[table][key], value, rel_tol=1e-9), key
    for key, value in recorded["identification_rms"]["wnn"].items():
        assert math.isclose(report.metrics["identification_rms"]["wnn"][key], value, rel_tol=1e-9), key
    assert report.metrics["verdict"] == recorded["verdict"]

    text = report.path.read_text()
    assert {f.path.name for f in report.figures} == EXPECTED
    for f in report.figures:
        assert f"]({f.path.name})" in text and f.path.is_file()
    for criterion in recorded["criteria"]:
        assert f"| {criterion['name']} |" in text
    for paper in (p for p in PAPER_TABLE7 if p.phase == "cruise"):
        assert f"| {paper.key} | rad | {recorded['tracking_rms'][paper.key]:.4g} | {paper.rms:.3f} " in text
    assert f"**Verdict: {recorded['verdict']}**" in text
    assert "rejected_input" in text


def test_a_different_metrics_json_is_reported(synthetic_run, tmp_path):
    recorded = _run_folder(synthetic_run)
    recorded["tracking_rms"]["pn"] *= 1.001
    (synthetic_run.path / "metrics.json").write_text(json.dumps(recorded))
    report = make_report(synthetic_run.path, tmp_path / "out", progress=False)
    assert report.mismatches == ["tracking_rms.pn"]
    assert "**Differs from metrics.json:** tracking_rms.pn" in report.path.read_text()


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "tailsitter_bringup.report", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("breakage", ["missing_folder", "no_config", "bad_metrics", "bad_config"])
def test_bad_run_folder_exits_2_naming_it(synthetic_run, breakage):
    _run_folder(synthetic_run)
    run_dir = synthetic_run.path
    if breakage == "missing_folder":
        run_dir = run_dir.parent / "nope"
    elif breakage == "no_config":
        (run_dir / "config.yaml").unlink()
    elif breakage == "bad_metrics":
        (run_dir / "metrics.json").write_text("{not json")
    else:
        (run_dir / "config.yaml").write_text("phase: cruise\nbogus_key: 1\n")
    result = _cli(run_dir, "--no-progress")
    assert result.returncode == 2, result.stderr
    assert str(run_dir) in result.stderr
