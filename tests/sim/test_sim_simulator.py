"""The stateful simulator: ground contact, hover control authority, commands, noise, determinism."""
import math

import numpy as np
import pytest
from pydantic import ValidationError

from tailsitter_sim import SimConfig, Simulator, trim_hover, trim_level
from tailsitter_sim.environment import DrydenGust, low_altitude_dryden
from tailsitter_sim.frames import rotation_body_to_ned, x13_from_state12

ON_TAIL = [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, math.pi / 2, 0]  # the paper's Table 1


def _hovering(pd=-10.0, **config):
    sim = Simulator("vbat", SimConfig(**config), seed=0)
    trim = trim_hover(sim.plant, pd=pd)
    sim.reset(trim.x13, trim.delta)
    return sim, trim


def test_standing_on_the_tail_at_zero_throttle_for_10_s():
    sim = Simulator("vbat", SimConfig(), seed=0)
    sim.reset(x13_from_state12(ON_TAIL))
    events = [ev for _ in range(1000) for ev in sim.step([0.0, 0.0, 0.0, 0.0])]
    assert events == []
    assert abs(sim.x13[2]) < 0.01
    assert np.all(np.abs(sim.x13[3:6]) < 1e-3) and np.all(np.abs(sim.x13[10:13]) < 1e-3)
    np.testing.assert_allclose(sim.imu()[1], [9.81, 0, 0], atol=1e-12)  # the ground carries the weight


def test_lifts_off_above_hover_throttle_and_stays_below_it():
    sim = Simulator("vbat", SimConfig(), seed=0)
    hover = trim_hover(sim.plant).delta
    sim.reset(x13_from_state12(ON_TAIL))
    for _ in range(100):
        assert sim.step(hover * [1, 1, 0.99, 1]) == []
    events = [ev for _ in range(100) for ev in sim.step(hover * [1, 1, 1.01, 1])]
    assert [ev.kind for ev in events] == ["liftoff"]
    assert sim.x13[2] < -0.01  # climbing


@pytest.mark.parametrize("surface,rate,sign", [(0, 10, +1), (1, 11, -1), (3, 12, -1)])
def test_each_surface_moves_its_body_rate_in_hover(surface, rate, sign):
    """delta_a -> p (body x, vertical in hover), delta_e -> q (body y), delta_r -> r (body z)."""
    sim, trim = _hovering()
    command = trim.delta.copy()
    command[surface] += 0.05
    for _ in range(20):
        sim.step(command)
    rates = sim.x13[10:13]
    assert sign * rates[rate - 10] > 0.05  # rad/s after 0.2 s
    assert abs(rates[rate - 10]) > 5 * max(abs(rates[i]) for i in range(3) if i != rate - 10)


def test_non_finite_commands_are_rejected_held_counted_and_reported():
    a, _ = _hovering()
    b, trim = _hovering()
    good = trim.delta + [0.01, 0.0, 0.02, 0.0]
    a.step(good)
    b.step(good)
    bad = [good, [math.nan, 0, 0.5, 0], [0, math.inf, 0.5, 0], good]
    events = [a.step(cmd) for cmd in bad]
    for _ in bad:
        b.step(good)
    assert [ev.kind for ev in events[1]] == ["rejected_command"] and events[2][0].kind == "rejected_command"
    assert events[0] == [] and events[3] == []
    assert a.rejected_commands == 2
    assert np.array_equal(a.x13, b.x13)  # held, never integrated
    with pytest.raises(ValueError, match="command"):
        a.step([0.0, 0.0, 0.0])


def test_commands_are_clipped_to_the_vehicle_limits():
    a, _ = _hovering()
    b, _ = _hovering()
    a.step([2.0, -2.0, 1.5, 2.0])
    b.step([0.4, -0.4, 1.0, 0.4])
    assert np.array_equal(a.x13, b.x13)
    np.testing.assert_array_equal(a.command, [0.4, -0.4, 1.0, 0.4])


def test_first_order_actuator_lag():
    sim, trim = _hovering(actuator_lag={"delta_e": 0.05})
    target = trim.delta + [0.0, 0.1, 0.0, 0.0]
    sim.step(target)
    assert sim.delta[1] == pytest.approx(0.1 * (1 - math.exp(-0.01 / 0.05)), rel=1e-12)
    assert sim.delta[0] == target[0]  # no lag on the others


def test_touchdown_settles_without_bounce():
    sim, trim = _hovering(pd=-0.5)
    command = trim.delta * [1, 1, 0.97, 1]  # sink slowly
    events = []
    while not events:
        events = sim.step(command)
        assert sim.t < 10
    assert [ev.kind for ev in events] == ["touchdown"]
    assert 0 < events[0].values["vertical_speed"] < 1.5
    for _ in range(200):
        assert sim.step(command) == []
        assert sim.x13[2] == 0.0 and np.all(sim.x13[3:6] == 0.0)


def test_fast_or_tilted_ground_contact_is_a_crash():
    sim = Simulator("vbat", SimConfig(), seed=0)
    sim.reset(x13_from_state12([0, 0, -10, 0, 0, 0, 0, 0, 0, 0, math.pi / 2, 0]))
    events = [ev for _ in range(300) for ev in sim.step([0, 0, 0, 0])]
    assert [ev.kind for ev in events] == ["crash"]
    assert events[0].values["vertical_speed"] > 1.5
    assert sim.crashed
    x_after = sim.x13.copy()
    sim.step([0, 0, 1, 0])
    assert np.array_equal(sim.x13, x_after)  # a crash ends the flight

    level = Simulator("vbat", SimConfig(), seed=0)
    level.reset(x13_from_state12([0, 0, -0.05, 7.2, 0, 0, 0, 0, 0, 0, 0, 0]))
    kinds = [ev.kind for _ in range(100) for ev in level.step([0, 0, 0, 0])]
    assert kinds == ["crash"] and level.crashed  # belly landing: not upright


def test_reset_rejects_states_in_or_moving_on_the_ground():
    sim = Simulator("vbat", SimConfig(), seed=0)
    with pytest.raises(ValueError, match="below the ground"):
        sim.reset(x13_from_state12([0, 0, 1, 0, 0, 0, 0, 0, 0, 0, math.pi / 2, 0]))
    with pytest.raises(ValueError, match="at rest"):
        sim.reset(x13_from_state12([0, 0, 0, 5, 0, 0, 0, 0, 0, 0, math.pi / 2, 0]))  # Table 5 as printed
    with pytest.raises(ValueError, match="x13"):
        sim.reset(np.full(13, np.nan))
    Simulator("vbat", SimConfig(ground_contact=False)).reset(x13_from_state12([0, 0, 10, 7.2, 0, 0, 0, 0, 0, 0, 0, 0]))


def test_sim_config_names_bad_keys():
    with pytest.raises(ValidationError, match="rate"):
        SimConfig.model_validate({"rate": 100})
    with pytest.raises(ValidationError, match="turbulence"):
        SimConfig(turbulence="strong")
    with pytest.raises(ValidationError, match="sensor_noise.position"):
        SimConfig.model_validate({"sensor_noise": {"position": -1}})


def _noisy_run(seed, steps=200):
    sim = Simulator("vbat", SimConfig(turbulence="moderate", sensor_noise={"enabled": True}), seed=seed)
    trim = trim_level(sim.plant, 7.2, pd=-20)
    sim.reset(trim.x13, trim.delta)
    log = []
    for _ in range(steps):
        log.append(np.concatenate((sim.x13, sim.measured_x13(), *sim.imu())))
        sim.step(trim.delta)
    return np.array(log)


def test_same_seed_same_numbers_bit_for_bit_and_seeds_differ():
    a, b, c = _noisy_run(7), _noisy_run(7), _noisy_run(8)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_measured_state_is_drawn_once_per_step():
    sim = Simulator("vbat", SimConfig(sensor_noise={"enabled": True, "position": 0.5}), seed=1)
    sim.reset(x13_from_state12([0, 0, -10, 7, 0, 0, 0, 0, 0, 0, 0, 0]))
    m1, m2 = sim.measured_x13(), sim.measured_x13()
    assert np.array_equal(m1, m2)
    assert not np.array_equal(m1[0:3], sim.x13[0:3])
    assert np.linalg.norm(m1[6:10]) == pytest.approx(1.0, abs=1e-14)
    sim.step([0, 0, 0.4, 0])
    assert not np.array_equal(sim.measured_x13(), m1)
    quiet = Simulator("vbat", SimConfig(), seed=1)
    assert np.array_equal(quiet.measured_x13(), quiet.x13)


def test_free_fall_imu_reads_zero_specific_force():
    sim = Simulator("vbat", SimConfig(ground_contact=False), seed=0)
    sim.reset(x13_from_state12([0, 0, -10, 0, 0, 0, 0.1, 0.2, 0.3, 0, 0, 0]))
    gyro, accel = sim.imu()
    np.testing.assert_array_equal(gyro, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(accel, 0.0, atol=1e-12)  # at rest in the air: no aero, no thrust


def _doublet_final(substeps):
    """2 s of aggressive doublets on every input, from hover trim."""
    sim, trim = _hovering(substeps=substeps, ground_contact=False)
    for k in range(200):
        sign = 1 if (k // 25) % 2 == 0 else -1
        sim.step(trim.delta + sign * 0.3 * np.array([1, 1, 0.5, 1]))
    return sim.x13


def _converged(x, reference):
    """Integration error limits: 1e-4 m, 1e-5 quaternion, 1e-5 rad/s (1/200 of the gyro sigma)."""
    return (np.abs(x[0:3] - reference[0:3]).max() < 1e-4 and np.abs(x[6:10] - reference[6:10]).max() < 1e-5
            and np.abs(x[10:13] - reference[10:13]).max() < 1e-5)


def test_default_substeps_is_the_smallest_that_converges():
    default = SimConfig().substeps
    reference = _doublet_final(64)
    assert _converged(_doublet_final(default), reference)
    assert default == 1 or not _converged(_doublet_final(default // 2), reference)


def test_dryden_gusts_have_the_specified_intensity():
    sigma, L = low_altitude_dryden("moderate", 10.0)
    assert sigma[2] == pytest.approx(0.1 * 30 * 0.514444, rel=1e-12)  # sigma_w = 0.1 W20
    assert L[2] == pytest.approx(10.0, rel=1e-12)  # L_w = h
    gust = DrydenGust("moderate", 10.0, 7.2, 0.01, np.random.default_rng(0))
    samples = np.array([gust.sample() for _ in range(100_000)])
    assert samples[:, 2].std() == pytest.approx(sigma[2], rel=0.05)  # L_w/V = 1.4 s: ~700 correlation times
    assert low_altitude_dryden("severe", 10.0)[0][2] > low_altitude_dryden("light", 10.0)[0][2]


def test_steady_wind_enters_as_airspeed():
    wind = (0.0, 3.0, 0.0)  # air moving east at 3 m/s
    sim = Simulator("vbat", SimConfig(wind_ned=wind, ground_contact=False), seed=0)
    sim.reset(x13_from_state12([0, 0, -10, 0, 0, 0, 0, 0, 0, 0, 0, 0]))
    Va, alpha, beta = sim.plant.air_data(sim.x13, wind_ned=wind)
    assert Va == pytest.approx(3.0) and beta == pytest.approx(-math.pi / 2)  # relative flow from the left
    for _ in range(10):
        sim.step([0, 0, 0, 0])
    assert (rotation_body_to_ned(sim.x13[6:10]) @ sim.x13[3:6])[1] > 0  # pushed downwind
