"""Trim: the vbat's level trim is the paper's cruise point and holds; hover trim balances weight."""
import math

import numpy as np
import pytest

from tailsitter_sim import Plant, TrimError, trim_hover, trim_hover_in_wind, trim_level
from tailsitter_sim.frames import rotation_body_to_ned

VBAT = Plant("vbat")


def test_vbat_level_trim_is_the_papers_cruise_point():
    trim = trim_level(VBAT, 7.2)
    assert math.degrees(trim.alpha) == pytest.approx(1.386, abs=0.01)
    assert 0 < trim.delta[2] < 1
    assert np.all(np.abs(trim.delta[[0, 1, 3]]) < VBAT.delta_max[[0, 1, 3]])
    assert trim.residual < 1e-9
    assert VBAT.air_data(trim.x13)[0] == pytest.approx(7.2, rel=1e-12)


def test_holding_the_trim_inputs_10_s_stays_on_the_trimmed_path():
    trim = trim_level(VBAT, 7.2)
    v_ned = rotation_body_to_ned(trim.x13[6:10]) @ trim.x13[3:6]
    assert abs(v_ned[2]) < 1e-12  # level path
    # drift measured 1.6e-12 m; an acceleration of 1e-9 m/s^2 (the residual bound above) would
    # drift 5e-8 m in 10 s, while throttle off by 1e-3 drifts 0.10 m and delta_e off by 1e-4 0.016 m
    x, dt = trim.x13.copy(), 0.005
    for k in range(1, 2001):
        x = VBAT.rk4_step(x, trim.delta, dt)
        assert np.linalg.norm(x[0:3] - (trim.x13[0:3] + v_ned * k * dt)) < 1e-6
    assert np.linalg.norm(x[0:3] - (trim.x13[0:3] + v_ned * 10.0)) < 1e-6


def test_vbat_hover_trim():
    trim = trim_hover(VBAT)
    weight = 1.5 * 9.81
    thrust_at_trim = 0.5 * 1.225 * 0.038 * (34.0 * trim.delta[2]) ** 2
    assert thrust_at_trim == pytest.approx(weight, rel=1e-9)
    assert 0 < trim.delta[2] < 1 / math.sqrt(1.5)  # thrust-to-weight >= 1.5 at full throttle
    assert trim.delta[0] > 0  # ailerons hold off the (negative) propeller roll torque
    assert trim.residual < 1e-2  # the rudder's small slipstream side force is left (2e-3 m/s^2)


def test_trim_errors():
    with pytest.raises(ValueError, match="Va"):
        trim_level(VBAT, 0.0)
    with pytest.raises(TrimError):
        trim_hover(Plant("aerosonde"))  # no slipstream surfaces: no roll authority at rest
    with pytest.raises(TrimError, match="limits"):
        trim_level(VBAT, 40.0)  # needs more than full throttle


def test_hover_in_wind_holds_position_and_leans_more_the_stronger_the_wind():
    plant = Plant("vbat")
    calm = trim_hover_in_wind(plant, 0.0)
    np.testing.assert_allclose(calm.delta, trim_hover(plant).delta, atol=1e-9)
    assert calm.alpha == pytest.approx(0.0, abs=1e-9)
    leans = []
    for wind in (2.0, 4.0, 6.0):
        trim = trim_hover_in_wind(plant, wind)
        d = plant.derivatives(trim.x13, trim.delta, (-wind, 0.0, 0.0))
        np.testing.assert_allclose(d[[3, 5, 10, 11, 12]], 0.0, atol=1e-8)  # held: no force in the lean's plane, no moment
        assert trim.delta[1] < 0.0  # the elevator holds the wind's pitching moment
        leans.append(trim.alpha)
    assert 0.0 < leans[0] < leans[1] < leans[2] < 0.8
