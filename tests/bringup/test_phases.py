"""Closed-loop phase runs in process (plant + WNN identifier + AWPID): verdicts and determinism.

The full phases are marked slow (20-50 s of sim time each); short segments run always.
"""
import numpy as np
import pytest

from tailsitter_bringup.flight.config import load_phase
from tailsitter_bringup.flight.metrics import PAPER_TABLE7
from tailsitter_bringup.flight.runner import run_inprocess

TURBULENT = {"sim": {"turbulence": "light", "sensor_noise": {"enabled": True}}}


def criteria(metrics):
    return {c["name"]: c for c in metrics["criteria"]}


def test_cruise_segment_holds_the_trim():
    m = run_inprocess(load_phase("cruise", overrides={"duration_s": 3.0}), seed=0).metrics
    assert m["verdict"] == "success"
    assert m["tracking_rms"]["h"] < 0.05 and m["tracking_rms"]["Va"] < 0.05


def test_takeoff_segment_lifts_off_and_follows_the_climb():
    result = run_inprocess(load_phase("takeoff", overrides={"duration_s": 5.0}), seed=0)
    h = -result.record.x_true[:, 2]
    assert ("liftoff" in [name for _, name in result.record.events])
    assert h[-1] > 1.5  # climbing at up to 1 m/s after a 0.5 m/s^2 ramp
    assert result.metrics["tracking_rms"]["h"] < 0.1


def test_same_seed_same_numbers():
    cfg = load_phase("takeoff", overrides={"duration_s": 2.0, **TURBULENT})
    a, b = run_inprocess(cfg, seed=3), run_inprocess(cfg, seed=3)
    np.testing.assert_array_equal(a.record.x_true, b.record.x_true)
    np.testing.assert_array_equal(a.record.commands, b.record.commands)
    c = run_inprocess(cfg, seed=4)
    assert not np.array_equal(a.record.x_true, c.record.x_true)


def test_identification_phase_reports_every_identifier():
    m = run_inprocess(load_phase("identification"), seed=0).metrics
    assert set(m["identification_rms"]) == {"wnn", "wnn_sp", "rls"}
    assert m["tracking_rms"] == {}
    assert all(np.isfinite(v) for row in m["identification_rms"].values() for v in row.values())


@pytest.mark.slow
@pytest.mark.parametrize("phase", ["takeoff", "cruise", "landing"])
def test_phase_succeeds_nominal(phase):
    m = run_inprocess(load_phase(phase), seed=0).metrics
    assert m["verdict"] == "success", criteria(m)
    for name, paper in PAPER_TABLE7[phase].items():  # issue 4's target: half of Table 7
        assert m["tracking_rms"][name] <= paper / 2, (name, m["tracking_rms"][name], paper)


@pytest.mark.slow
def test_mission_succeeds_nominal():
    """Issue 14's nominal target: seed 0 meets every criterion of the mission, and the modes
    with a paper counterpart report their tracking RMS beside it."""
    m = run_inprocess(load_phase("mission"), seed=0).metrics
    assert m["verdict"] == "success", criteria(m)
    assert len(m["criteria"]) == 11 and all(c["passed"] for c in m["criteria"])
    assert set(m["segment_tracking_rms"]) == {"takeoff", "fixed_wing", "landing"}


# Seeds 1-4 of light turbulence + noise; the known misses stay failing in their verdicts
# (README, Flight results; docs/control.md, Limits). strict: the day one passes, its test
# fails until the mark is removed.
MISSES: dict[tuple[str, int], str] = {}  # none today (the cruise's seed 4 passes since the air-data estimator)


def _turbulent_case(phase, seed):
    reason = MISSES.get((phase, seed))
    marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
    return pytest.param(phase, seed, marks=marks, id=f"{phase}-{seed}")


@pytest.mark.slow
@pytest.mark.parametrize("phase, seed", [_turbulent_case(phase, seed) for phase in ("takeoff", "cruise", "landing")
                                         for seed in range(5)])
def test_phase_succeeds_in_light_turbulence_with_sensor_noise(phase, seed):
    m = run_inprocess(load_phase(phase, overrides=TURBULENT), seed=seed).metrics
    failed = [name for name, c in criteria(m).items() if not c["passed"]]
    assert failed == [], criteria(m)
