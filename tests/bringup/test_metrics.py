"""metrics.compute_metrics on hand-made per-step arrays: criteria values, RMS, verdict, keys."""
import json
import math

import numpy as np
import pytest
from tailsitter_sim.frames import quaternion_from_euler

from tailsitter_bringup.flight.config import CriteriaConfig
from tailsitter_bringup.flight.metrics import FlightRecord, compute_metrics, write_metrics

DT = 0.01
UPRIGHT = quaternion_from_euler(0.0, math.pi / 2, 0.0)


def hover_record(h, north=None, tilt_rad=None, events=()):
    """Vertical flight at altitudes h (m) with optional north offsets and tilts about body y."""
    n = len(h)
    x = np.zeros((n, 13))
    x[:, 2] = -np.asarray(h)
    x[:, 0] = 0.0 if north is None else north
    tilts = np.zeros(n) if tilt_rad is None else np.asarray(tilt_rad)
    for k in range(n):
        x[k, 6:10] = quaternion_from_euler(0.0, math.pi / 2 - tilts[k], 0.0)
    vd = np.gradient(x[:, 2], DT)
    x[:, 3] = -vd  # body x is up: u = climb rate (small tilts)
    ref = x.copy()
    ref[:, 6:10] = UPRIGHT
    ref[:, 0] = 0.0
    return FlightRecord(t=np.arange(n) * DT, x_true=x, x_meas=x.copy(), commands=np.zeros((n, 4)),
                        Va=np.abs(x[:, 3]), reference=ref, gains=np.zeros((n, 4, 3)), events=list(events))


def by_name(metrics):
    return {c["name"]: c for c in metrics["criteria"]}


def test_takeoff_criteria_from_arrays():
    h = np.concatenate((np.linspace(0.0, 10.0, 1000), np.full(1000, 10.2)))
    north = np.concatenate((np.zeros(1500), np.full(500, 0.4)))
    tilt = np.zeros(2000)
    tilt[1200] = math.radians(4.0)
    rec = hover_record(h, north, tilt)
    criteria = CriteriaConfig(altitude_hold_error={"threshold": 0.5, "target_m": 10.0, "window_s": 5.0},
                              horizontal_drift={"threshold": 1.0}, tilt_after_liftoff={"threshold": 10.0})
    m = compute_metrics(rec, criteria, "takeoff", "inprocess", 0, 1.0)
    c = by_name(m)
    assert c["altitude_hold_error"]["value"] == pytest.approx(0.2)
    assert c["horizontal_drift"]["value"] == pytest.approx(0.4)
    assert c["tilt_after_liftoff"]["value"] == pytest.approx(4.0, abs=1e-6)
    assert m["verdict"] == "success"
    assert m["tracking_rms"]["pn"] == pytest.approx(math.sqrt(0.25 * 0.16))
    assert m["tracking_rms"]["theta"] == pytest.approx(math.radians(4.0) / math.sqrt(2000), rel=1e-6)


def test_the_tilt_allowance_follows_the_recorded_wind_estimate():
    h = np.linspace(0.0, 10.0, 1000)
    tilt = np.full(1000, math.radians(18.0))  # 18 deg all along
    rec = hover_record(h, tilt_rad=tilt)
    wind = np.zeros((1000, 3))
    k, margin = 0.3, 8.0
    speed = math.sqrt(9.81 * math.tan(math.radians(12.0)) / k)  # a wind that needs 12 deg of lean
    wind[:, 0] = speed
    wind[500:, 0] = 0.0  # ... gone for the second half: calm-air 10 deg there
    allowance = {"margin_deg": margin, "cap_deg": 25.0, "lean_coefficient_per_m": k}
    criteria = CriteriaConfig(tilt_after_liftoff={"threshold": 10.0, "wind": allowance})
    rec.signals["wind_estimate"] = wind
    c = by_name(compute_metrics(rec, criteria, "takeoff", "inprocess", 0, 1.0))["tilt_after_liftoff"]
    assert c["value"] == pytest.approx(18.0, abs=1e-6) and not c["passed"]  # calm half: 18 against 10
    wind[500:, 0] = speed  # the wind all along: 18 deg against 12 + 8 = 20 allowed
    c = by_name(compute_metrics(rec, criteria, "takeoff", "inprocess", 0, 1.0))["tilt_after_liftoff"]
    assert c["value"] == pytest.approx(18.0 - 20.0 + 10.0, abs=1e-6) and c["passed"]
    wind[:, 0] = 10.0  # a gale: the cap, 25 deg
    c = by_name(compute_metrics(rec, criteria, "takeoff", "inprocess", 0, 1.0))["tilt_after_liftoff"]
    assert c["value"] == pytest.approx(18.0 - 25.0 + 10.0, abs=1e-6)
    del rec.signals["wind_estimate"]
    with pytest.raises(ValueError, match="wind_estimate"):
        compute_metrics(rec, criteria, "takeoff", "inprocess", 0, 1.0)


def test_landing_touchdown_speed_tilt_and_bounce():
    h = np.concatenate((np.linspace(3.0, 0.0, 1001)[:-1], np.zeros(200), [0.05], np.zeros(99)))
    rec = hover_record(h)
    criteria = CriteriaConfig(touchdown_vertical_speed={"threshold": 0.5}, touchdown_tilt={"threshold": 10.0},
                              bounce_height={"threshold": 0.01})
    c = by_name(compute_metrics(rec, criteria, "landing", "inprocess", 0, 1.0))
    assert c["touchdown_vertical_speed"]["value"] == pytest.approx(0.3, rel=0.01)  # 3 m in 10 s
    assert c["touchdown_tilt"]["value"] == pytest.approx(0.0, abs=1e-6)
    assert c["bounce_height"]["value"] == pytest.approx(0.05)
    assert not c["bounce_height"]["passed"]


def test_a_crash_fails_the_verdict_whatever_the_criteria():
    rec = hover_record(np.full(100, 10.0), events=[(0.5, "crash")])
    m = compute_metrics(rec, CriteriaConfig(horizontal_drift={"threshold": 1.0}), "takeoff", "inprocess", 0, 1.0)
    assert m["verdict"] == "failed"
    assert by_name(m)["horizontal_drift"]["passed"]
    assert not by_name(m)["no_crash"]["passed"]


def test_metrics_json_has_the_design_keys(tmp_path):
    rec = hover_record(np.full(100, 10.0))
    rec.signals["estimates.wnn"] = np.zeros((100, 12))
    m = compute_metrics(rec, CriteriaConfig(identification_warmup_s=0.5, rms_altitude_error={"threshold": 0.5}), "cruise", "inprocess", 7, 0.5)
    data = json.loads(write_metrics(m, tmp_path).read_text())
    for key in ("phase", "backend", "seed", "verdict", "criteria", "tracking_rms", "identification_rms",
                "steps", "sim_time_s", "wall_time_s"):
        assert key in data
    assert set(data["criteria"][0]) == {"name", "value", "threshold", "unit", "passed"}
    names = ("pn", "pe", "pd", "u", "v", "w", "p", "q", "r", "phi", "theta", "psi")
    assert set(data["tracking_rms"]) == set(names) | {"Va", "h"}
    assert set(data["identification_rms"]["wnn"]) == set(names)
    assert data["identification_rms"]["wnn"]["pd"] == pytest.approx(10.0)  # y - 0 after the warm-up
    assert data["steps"] == 100 and data["sim_time_s"] == pytest.approx(1.0) and data["seed"] == 7
