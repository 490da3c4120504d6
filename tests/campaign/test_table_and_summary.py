"""runs.csv columns and writing, and the summary's statistics, without Ray."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from tailsitter_bringup.campaign.runset import RunSpec
from tailsitter_bringup.campaign.schema import Campaign
from tailsitter_bringup.campaign.summary import (bootstrap_interval, load_runs, main_rms_table, miss_table,
                                                  recovery_table,
                                                  paired_tables, success_table, summary_markdown, wilson)
from tailsitter_bringup.campaign.table import (RunsTable, TableMismatch, columns, error_row, read_rows,
                                                result_row)
from tailsitter_bringup.flight.config import load_phase
from tailsitter_bringup.flight.runner import run_inprocess

SPEC = RunSpec("cruise", 0, "none", True, "nominal", "default", "abc")


@pytest.mark.parametrize("phase", ["identification", "takeoff", "cruise", "landing"])
def test_columns_from_the_config_are_the_keys_of_its_metrics(phase):
    cfg = load_phase(phase, overrides={"duration_s": 0.05})
    metrics = run_inprocess(cfg, 0).metrics
    cols = columns([cfg])
    row = result_row(SPEC, metrics, "host", cols)  # raises if a metrics value had no column
    assert set(row) == set(cols)
    assert row["verdict"] in ("success", "failed")


def test_a_metrics_value_without_a_column_is_an_error_not_a_lost_value():
    cfg = load_phase("cruise", overrides={"duration_s": 0.05})
    metrics = run_inprocess(cfg, 0).metrics
    metrics["tracking_rms"]["new_variable"] = 1.0
    with pytest.raises(ValueError, match="no column for: tracking_rms.new_variable"):
        result_row(SPEC, metrics, "host", columns([cfg]))


def test_rows_are_whole_lines_and_a_torn_last_line_is_dropped(tmp_path):
    cols = ["run_id", "phase", "seed", "turbulence", "sensor_noise", "perturbation", "variant", "config",
            "verdict", "error", "host"]
    path = tmp_path / "runs.csv"
    with RunsTable(path, cols) as table:
        table.append(error_row(SPEC, "ValueError: first\nline, with a comma", "h"))
        table.append(error_row(RunSpec("cruise", 1, "none", True, "nominal", "default", "abc"), "x" * 900))
    with open(path, "ab") as f:
        f.write(b"torn,row,without")  # what a kill in the middle of a write would leave
    rows = read_rows(path, cols)
    assert [r["seed"] for r in rows] == ["0", "1"]
    assert rows[0]["error"] == "ValueError: first line, with a comma"
    assert len(rows[1]["error"]) == 500 and rows[1]["error"].endswith("...")
    assert path.read_bytes().endswith(b"\n")  # the torn line is cut off the file
    with pytest.raises(TableMismatch, match="not in this campaign: \\['host'\\]"):
        read_rows(path, cols[:-1])


def test_wilson_interval_matches_newcombe_1998():
    # Newcombe, Statistics in Medicine 17 (1998) 857-872, Table I, method 3 (score, no correction)
    for (k, n), (low, high) in {(81, 263): (0.2553, 0.3662), (15, 148): (0.0624, 0.1605),
                                (0, 20): (0.0, 0.1611), (1, 29): (0.0061, 0.1718)}.items():
        got = wilson(k, n)
        assert got == pytest.approx((low, high), abs=6e-5), (k, n, got)
    assert all(math.isnan(x) for x in wilson(0, 0))


def test_bootstrap_interval_is_seeded_and_covers_the_statistic():
    values = np.random.default_rng(5).normal(1.0, 0.5, 200)
    first, again = bootstrap_interval(values, np.median), bootstrap_interval(values, np.median)
    assert first == again
    assert first[0] < np.median(values) < first[1]
    assert all(math.isnan(x) for x in bootstrap_interval(values[:1], np.median))


def _frame(rows: list[dict]) -> pd.DataFrame:
    base = {"phase": "cruise", "turbulence": "none", "sensor_noise": True, "perturbation": "nominal",
            "variant": "a", "error": ""}
    return pd.DataFrame([{**base, **row} for row in rows])


def test_misses_are_counted_by_failed_criterion_and_a_crash_only_as_a_crash():
    ok = {"criterion.rms_a.passed": True, "criterion.rms_b.passed": True, "criterion.no_crash.passed": True}
    df = _frame([
        {"seed": 0, "verdict": "success", **ok},
        {"seed": 1, "verdict": "failed", **ok, "criterion.rms_a.passed": False},
        {"seed": 2, "verdict": "failed", **ok, "criterion.rms_a.passed": False, "criterion.rms_b.passed": False},
        {"seed": 3, "verdict": "failed", "criterion.rms_a.passed": False, "criterion.rms_b.passed": False,
         "criterion.no_crash.passed": False},
        {"seed": 4, "verdict": "error", "error": "ValueError: x"},
    ])
    for name in ("rms_a", "rms_b", "no_crash"):
        df[f"criterion.{name}.value"] = 0.0
    misses = miss_table(df).iloc[0]
    assert (misses["misses"], misses["crash"], misses["rms_a"], misses["rms_b"]) == (3, 1, 2, 1)
    rate = success_table(df).iloc[0]
    assert (rate["flown"], rate["success"], rate["errors"]) == (4, 1, 1)
    assert (rate["ci_low"], rate["ci_high"]) == wilson(1, 4)


def test_paired_comparison_on_known_differences():
    rows = []
    for seed in range(10):
        rows.append({"seed": seed, "variant": "a", "verdict": "success" if seed < 5 else "failed",
                     "tracking_rms.Va": 1.0 + seed})
        rows.append({"seed": seed, "variant": "b", "verdict": "success" if seed < 8 else "failed",
                     "tracking_rms.Va": 0.5 + seed})
    rows.append({"seed": 10, "variant": "a", "verdict": "success", "tracking_rms.Va": 1.0})  # unpaired: left out
    rates, rms = paired_tables(_frame(rows), ["a", "b"])
    assert rates.iloc[0]["pairs"] == 10
    assert rates.iloc[0]["difference"] == pytest.approx(0.3)  # b succeeds on 3 seeds more
    assert rms.iloc[0]["median_difference"] == pytest.approx(-0.5)
    assert rms.iloc[0]["ci_low"] == pytest.approx(-0.5) and rms.iloc[0]["ci_high"] == pytest.approx(-0.5)


def test_main_tracking_rms_is_the_paired_ratio_of_the_tilt_norm_over_pairs_that_both_succeeded():
    rows = []
    for seed in range(10):  # b's tilt is 0.6 of a's on every seed: pitch and psi both scaled
        for variant, scale in (("a", 1.0), ("b", 0.6)):
            rows.append({"seed": seed, "variant": variant, "phase": "takeoff",
                         "verdict": "failed" if (variant, seed) == ("b", 9) else "success",
                         "tracking_rms.theta": 0.03 * scale * (1 + seed), "tracking_rms.psi": 0.04 * scale * (1 + seed),
                         "tracking_rms.phi": 1.0})  # heading: not part of the hover's main RMS
    main = main_rms_table(_frame(rows), ["a", "b"]).iloc[0]
    assert main["pairs"] == 9 and main["variables"] == "theta+psi"  # seed 9's b failed: left out
    assert main["median_ratio"] == pytest.approx(0.6) and main["ci_high"] == pytest.approx(0.6)
    assert main["reference_median"] == pytest.approx(0.05 * 5)  # sqrt(0.03^2 + 0.04^2) * (1 + 4)


def test_recovery_is_the_share_of_the_detuned_gap_won_back_paired_by_seed():
    rows = []
    for seed in range(12):  # tilt norm: tuned 0.05 (1 + s/10), detuned 0.09 (...), adapted 0.06 (...)
        for variant, norm in (("tuned", 0.05), ("detuned", 0.09), ("adapted", 0.06)):
            scale = norm / 0.05 * (1 + seed / 10)
            rows.append({"seed": seed, "variant": variant, "phase": "takeoff",
                         "verdict": "error" if (variant, seed) == ("adapted", 11) else "failed" if seed == 0 else "success",
                         "tracking_rms.theta": 0.03 * scale, "tracking_rms.psi": 0.04 * scale, "tracking_rms.phi": 1.0})
    table = recovery_table(_frame(rows), {"tuned": "tuned", "detuned": "detuned", "adapted": "adapted"})
    main = table[table["variable"] == "main"].iloc[0]
    assert main["seeds"] == 11  # seed 11's adapted run is an error row: left out; failed runs count
    assert main["recovery"] == pytest.approx(0.75)  # (0.09 - 0.06) / (0.09 - 0.05), every seed alike
    assert main["ci_low"] == pytest.approx(0.75) and main["ci_high"] == pytest.approx(0.75)
    assert main["successes"] == "10 / 10 / 10"
    assert table[table["variable"] == "theta"].iloc[0]["recovery"] == pytest.approx(0.75)
    assert set(table["variable"]) == {"main", "theta", "psi"}  # the hover's main variables only


def test_summary_of_a_written_table(tmp_path):
    cfg = load_phase("cruise", overrides={"duration_s": 0.05})
    cols = columns([cfg])
    metrics = run_inprocess(cfg, 0).metrics
    path = tmp_path / "runs.csv"
    with RunsTable(path, cols) as table:
        table.append(result_row(SPEC, metrics, "h", cols))
        table.append(error_row(RunSpec("cruise", 1, "none", True, "nominal", "default", "abc"), "boom"))
    df = load_runs(path)
    assert df["seed"].tolist() == [0, 1] and df["sensor_noise"].tolist() == [True, True]
    assert math.isnan(df.loc[1, "criterion.rms_airspeed_error.value"])
    campaign = Campaign.model_validate({"name": "t", "phases": ["cruise"], "seeds": [0, 1], "sensor_noise": [True]})
    text = summary_markdown(df, campaign, 2)
    assert "2 of 2 runs in runs.csv" in text and "1 error" in text
    assert "| cruise  | none         | true           | nominal        | default   | 1       |" in text


def test_the_criterion_figures_draw_each_criterions_bound_upper_or_lower():
    from tailsitter_bringup.campaign.figures import thresholds
    limits = thresholds([load_phase("mission")])
    assert limits["mission", "transition_min_height"] == 5.0  # a lower bound (MinimumCriterion)
    assert limits["mission", "landing_distance_from_pad"] == 1.0
