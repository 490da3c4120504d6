"""Air data as a measurement: Va, alpha, beta relative to the air (wind + gusts), seeded noise."""
import math

import numpy as np
import pytest
from pydantic import ValidationError

from tailsitter_sim import SimConfig, Simulator, trim_hover, trim_level
from tailsitter_sim.frames import rotation_body_to_ned, x13_from_state12

NOISY = {"enabled": True}


def _level(seed=0, **config):
    sim = Simulator("vbat", SimConfig(**config), seed=seed)
    trim = trim_level(sim.plant, 7.2, pd=-20)
    sim.reset(trim.x13, trim.delta)
    return sim, trim


def test_true_air_data_is_relative_to_the_wind_and_the_gust():
    sim, trim = _level(wind_ned=(0.0, 1.0, 0.0), turbulence="light")
    for _ in range(5):
        sim.step(trim.delta)
    expected = sim.plant.air_data(sim.x13, (0.0, 1.0, 0.0), rotation_body_to_ned(sim.x13[6:10]).T @ sim.gust_ned)
    np.testing.assert_allclose(sim.air_data(), expected, rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(sim.measured_air_data(), sim.air_data())  # noise off
    hover = Simulator("vbat", SimConfig(wind_ned=(3.0, 0.0, 0.0)), seed=0)
    hover.reset(trim_hover(hover.plant).x13)
    assert hover.air_data()[0] == pytest.approx(3.0, rel=1e-14)  # at rest in a 3 m/s wind: the pitot reads 3


def test_measured_air_data_is_drawn_once_per_step_with_the_configured_noise():
    sim, trim = _level(sensor_noise={"enabled": True, "airspeed": 0.3, "flow_angle": 0.01})
    assert np.array_equal(sim.measured_air_data(), sim.measured_air_data())
    errors = []
    for _ in range(2000):
        errors.append(sim.measured_air_data() - sim.air_data())
        sim.step(trim.delta)
    errors = np.array(errors)
    assert not np.array_equal(errors[0], errors[1])
    np.testing.assert_allclose(errors.std(axis=0), [0.3, 0.01, 0.01], rtol=0.08)  # 2000 samples: ~1.6 %
    assert np.all(np.abs(errors.mean(axis=0)) < 4 * np.array([0.3, 0.01, 0.01]) / math.sqrt(2000)), errors.mean(axis=0)


def test_air_data_noise_has_its_own_stream():
    """The state noise is the first spawned stream as before, so existing noisy runs keep their numbers."""
    a, _ = _level(seed=4, sensor_noise=NOISY)
    b, _ = _level(seed=4, sensor_noise={"enabled": True, "airspeed": 1.0, "flow_angle": 0.5})
    assert np.array_equal(a.measured_x13(), b.measured_x13())
    assert not np.array_equal(a.measured_air_data(), b.measured_air_data())
    state_stream = np.random.default_rng(np.random.SeedSequence(4).spawn(2)[0])
    expected_position = a.x13[0:3] + 0.02 * state_stream.standard_normal(15)[0:3]
    np.testing.assert_array_equal(a.measured_x13()[0:3], expected_position)


def test_measured_alpha_is_wrapped_to_the_plants_range():
    sim = Simulator("vbat", SimConfig(ground_contact=False, sensor_noise={"enabled": True, "flow_angle": 0.5}),
                    seed=0)
    sim.reset(x13_from_state12([0, 0, -10, -2, 0, 0, 0, 0, 0, 0, 0, 0]))  # flying backwards: alpha = pi
    alphas = []
    for _ in range(20):
        alphas.append(sim.measured_air_data()[1])
        sim.step([0, 0, 0, 0])
    assert np.all(np.abs(alphas) <= math.pi)
    assert min(alphas) < 0 < max(alphas)  # noise about pi lands on both sides of the cut


def test_air_data_noise_keys_are_validated():
    with pytest.raises(ValidationError, match="sensor_noise.airspeed"):
        SimConfig.model_validate({"sensor_noise": {"airspeed": -0.1}})
    with pytest.raises(ValidationError, match="sensor_noise.flow_angle"):
        SimConfig.model_validate({"sensor_noise": {"flow_angle": math.nan}})
