"""Dryden turbulence in the MIL-F-8785C turbulence frame: u_g along the mean wind, w_g vertical."""
import math

import numpy as np
import pytest

from tailsitter_sim import SimConfig, Simulator, trim_level
from tailsitter_sim.environment import low_altitude_dryden, turbulence_heading, turbulence_to_ned
from tailsitter_sim.frames import rotation_body_to_ned, x13_from_state12

SIGMA_U, _, SIGMA_W = low_altitude_dryden("light", 10.0)[0]  # 1.46 and 0.77 m/s


def _gusts_at_rest_on_the_ground(theta, steps=20_000, **config):
    """The gust in body axes of ``steps`` 10 Hz samples (2000 s) with the vehicle held on the ground at pitch theta.

    The ground holds the state, so the attitude is exact; the filters are discretised exactly,
    so their statistics do not depend on the 10 Hz period.
    """
    sim = Simulator("vbat", SimConfig(rate_hz=10.0, substeps=1, turbulence="light", **config), seed=3)
    sim.reset(x13_from_state12([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, theta, 0]))
    samples = []
    for _ in range(steps):
        sim.step([0, 0, 0, 0])
        samples.append(rotation_body_to_ned(sim.x13[6:10]).T @ sim.gust_ned)  # the gust in body axes
    assert sim.on_ground
    return np.array(samples)


def test_hover_vertical_gust_has_sigma_w():
    """On the tail (body x up) the body-x gust is -w_g: sigma_w, not sigma_u (light: 0.77 vs 1.46 m/s).

    L_w / V = 1.4 s, so 2000 s is ~1400 correlation times: sampling error ~3 %.
    """
    gust = _gusts_at_rest_on_the_ground(math.pi / 2)
    assert gust[:, 0].std() == pytest.approx(SIGMA_W, rel=0.08)
    assert np.hypot(gust[:, 1], gust[:, 2]).std() > SIGMA_W  # the horizontal pair carries sigma_u


def test_level_body_x_gust_has_sigma_u():
    """Level, heading north in calm air: body x is the turbulence x axis, sigma_u.

    L_u / V = 9.3 s, so 2000 s is ~215 correlation times: sampling error ~5 %.
    """
    gust = _gusts_at_rest_on_the_ground(0.0)
    assert gust[:, 0].std() == pytest.approx(SIGMA_U, rel=0.15)
    assert gust[:, 2].std() == pytest.approx(SIGMA_W, rel=0.08)


def test_u_g_follows_the_mean_wind_else_the_configured_heading():
    assert turbulence_heading((3.0, 3.0, 0.0), default_heading=1.0) == pytest.approx(math.pi / 4)
    assert turbulence_heading((0.0, 0.0, -1.0), default_heading=1.0) == 1.0
    np.testing.assert_allclose(turbulence_to_ned(math.pi / 2) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    east = Simulator("vbat", SimConfig(turbulence="light", wind_ned=(0.0, 2.0, 0.0)), seed=5)
    north = Simulator("vbat", SimConfig(turbulence="light"), seed=5)
    headed = Simulator("vbat", SimConfig(turbulence="light", turbulence_heading=math.pi / 2), seed=5)
    u_g, v_g, w_g = north.gust_ned
    np.testing.assert_allclose(east.gust_ned, [-v_g, u_g, w_g], atol=1e-15)  # same seed, frame turned
    np.testing.assert_array_equal(headed.gust_ned, east.gust_ned)


def test_turbulence_off_is_the_plant_in_the_steady_wind_bit_for_bit():
    wind = (1.0, -0.5, 0.2)
    sim = Simulator("vbat", SimConfig(wind_ned=wind, ground_contact=False), seed=0)
    trim = trim_level(sim.plant, 7.2, pd=-20)
    sim.reset(trim.x13, trim.delta)
    x = sim.x13.copy()  # reset renormalises the quaternion
    for _ in range(100):
        sim.step(trim.delta)
        for _ in range(sim.config.substeps):
            x = sim.plant.rk4_step(x, trim.delta, sim.substep_dt, wind)
    assert np.array_equal(sim.x13, x)
    assert np.array_equal(sim.gust_ned, np.zeros(3))


def test_gust_enters_in_ned_whatever_the_attitude():
    """The air data the plant sees is the steady wind plus the NED gust, at every attitude."""
    sim = Simulator("vbat", SimConfig(turbulence="moderate", ground_contact=False), seed=2)
    sim.reset(x13_from_state12([0, 0, -10, 1, 0, 0, 0, 0, 0, 0.3, 1.0, 2.0]))
    v_ned = rotation_body_to_ned(sim.x13[6:10]) @ sim.x13[3:6]
    Va, _, _ = sim.plant.air_data(sim.x13, gust_body=rotation_body_to_ned(sim.x13[6:10]).T @ sim.gust_ned)
    assert Va == pytest.approx(np.linalg.norm(v_ned - sim.gust_ned), rel=1e-14)
    assert Va == pytest.approx(sim.plant.air_data(sim.x13, wind_ned=sim.gust_ned)[0], rel=1e-14)
