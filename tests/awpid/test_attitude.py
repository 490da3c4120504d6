"""Scalar quaternion fast path against tailsitter_sim.frames, errors at theta = 90 deg, hover tilt."""
import math

import numpy as np
import pytest
from tailsitter_sim.frames import euler_from_quaternion, quaternion_from_euler, rotation_body_to_ned

from tailsitter_awpid.attitude import (attitude_error, attitude_errors, multiply, rotate, rotate_inverse, tilt_from_up,
                                      yaw_of)
from tailsitter_awpid.config import HoverOuterLoop
from tailsitter_awpid.guidance import hover_attitude, hover_demand, upright
from tailsitter_awpid.wind import WindEstimate

CALM = WindEstimate((0.0, 0.0, 0.0), (0.0, 0.0))

RNG = np.random.default_rng(3)


def random_quaternion():
    q = RNG.normal(size=4)
    return tuple(q / np.linalg.norm(q))


def test_fast_path_agrees_with_frames():
    for _ in range(50):
        e, e_ref, v = random_quaternion(), random_quaternion(), tuple(RNG.normal(size=3))
        R = rotation_body_to_ned(e)
        np.testing.assert_allclose(rotate(e, v), R @ v, atol=1e-12)
        np.testing.assert_allclose(rotate_inverse(e, v), R.T @ v, atol=1e-12)
        rv = np.array(attitude_error(e, e_ref))
        angle = np.linalg.norm(rv)
        assert angle <= math.pi + 1e-12  # the short way
        q = (math.cos(angle / 2), *(math.sin(angle / 2) * rv / angle))  # rotating e by rv in body axes ...
        reached = np.array(multiply(e, q))
        np.testing.assert_allclose(reached * np.sign(reached @ e_ref), e_ref, atol=1e-10)  # ... gives e_ref
        if abs(euler_from_quaternion(e)[1]) < 1.2:
            assert yaw_of(e) == pytest.approx(euler_from_quaternion(e)[2], abs=1e-12)


def test_compiled_errors_of_a_record_equal_the_fast_path_bit_for_bit():
    e = np.array([random_quaternion() for _ in range(300)])
    e_ref = np.array([random_quaternion() for _ in range(300)])
    e_ref[:3] = e[:3]  # no error: the s < 1e-12 branch
    e_ref[3:6] = -e[3:6]  # the same attitude, the other sign
    expected = np.array([attitude_error(tuple(a), tuple(b)) for a, b in zip(e, e_ref)])
    assert np.array_equal(attitude_errors(e, e_ref), expected)
    with pytest.raises(ValueError, match="attitude_errors"):
        attitude_errors(e[:, :3], e_ref[:, :3])


def test_small_errors_equal_euler_errors_in_level_flight():
    e = tuple(quaternion_from_euler(0.0, 0.0, 0.0))
    e_ref = tuple(quaternion_from_euler(0.01, -0.02, 0.03))
    np.testing.assert_allclose(attitude_error(e, e_ref), [0.01, -0.02, 0.03], atol=1e-3)


def test_error_is_smooth_at_theta_90_deg():
    e = tuple(quaternion_from_euler(0.0, math.pi / 2, 0.0))
    e_ref = tuple(quaternion_from_euler(0.0, math.pi / 2 - 0.05, 0.0))
    np.testing.assert_allclose(attitude_error(e, e_ref), [0.0, -0.05, 0.0], atol=1e-9)
    # a turn about the vertical in hover is a rotation about body x: the roll component
    turned = tuple(quaternion_from_euler(0.0, math.pi / 2, 0.1))
    np.testing.assert_allclose(np.abs(attitude_error(e, turned)), [0.1, 0.0, 0.0], atol=1e-9)


def test_tilt_from_up_maps_up_onto_b():
    b = np.array([0.2, -0.1, -1.0])
    b /= np.linalg.norm(b)
    np.testing.assert_allclose(rotate(tilt_from_up(tuple(b)), (0.0, 0.0, -1.0)), b, atol=1e-12)


def test_hover_outer_loop_tilts_thrust_toward_the_position_error():
    gains = (1.0, 0.0)
    up = upright(0.0)
    level = hover_attitude(9.81, up, hover_demand(gains, 9.81, (0.0, 0.0), (0.0, 0.0), 0.3))
    np.testing.assert_allclose(level, quaternion_from_euler(0.0, math.pi / 2, 0.0), atol=1e-12)
    x_axis = rotate(hover_attitude(9.81, up, hover_demand(gains, 9.81, (100.0, 0.0), (0.0, 0.0), 0.3)),
                    (1.0, 0.0, 0.0))
    assert x_axis[0] > 0 and abs(x_axis[1]) < 1e-12  # toward north
    assert math.acos(-x_axis[2]) == pytest.approx(0.3)  # limited to max_tilt_rad


def test_cruise_stall_limiter_caps_the_pitch_reference():
    from tailsitter_awpid.guidance import make_guidance
    from tailsitter_bringup.flight.config import load_phase

    cfg = load_phase("cruise").controller.guidance
    guidance = make_guidance(cfg, 9.81, 0.01)
    Va = cfg.airspeed_mps
    guidance.reference(0.0, (0.0, 0.0, -10.0), (Va, 0.0, 0.0), tuple(quaternion_from_euler(0, 0, 0)), Va, 0.0, CALM)
    # nose 0.1 rad up and level over ground, but the vane reads alpha 0.3 rad (an updraft):
    # the limiter uses the air data, not the ground velocity (whose alpha is 0.1)
    theta, alpha = 0.1, 0.3
    e = tuple(quaternion_from_euler(0.0, theta, 0.0))
    ref = guidance.reference(0.01, (0.0, 0.0, -9.0), (Va, 0.0, 0.0), e, Va, alpha, CALM)  # 1 m low: nose up wanted
    theta_ref = euler_from_quaternion(ref.e)[1]
    assert theta_ref == pytest.approx(theta + cfg.max_alpha_rad - alpha)


def test_cruise_airspeed_deficit_lowers_the_pitch_reference():
    from tailsitter_awpid.guidance import make_guidance
    from tailsitter_bringup.flight.config import load_phase

    cfg = load_phase("cruise").controller.guidance
    level = tuple(quaternion_from_euler(0, 0, 0))
    pitch = []
    for Va in (cfg.airspeed_mps, cfg.airspeed_mps - 0.5):
        guidance = make_guidance(cfg, 9.81, 0.01)
        ref = guidance.reference(0.0, (0.0, 0.0, -10.0), (cfg.airspeed_mps, 0.0, 0.0), level, Va, 0.0, CALM)
        pitch.append(euler_from_quaternion(ref.e)[1])
    kinetic = (cfg.airspeed_mps ** 2 - (cfg.airspeed_mps - 0.5) ** 2) / (2 * 9.81)  # m of energy short
    integral = cfg.ki_speed * 0.01 * -0.5  # the speed integrator's first step
    assert pitch[1] - pitch[0] == pytest.approx(-cfg.kp_balance * cfg.speed_weight * kinetic + integral)  # TECS balance


def test_scalar_euler_quaternion_matches_the_sims():
    from tailsitter_awpid.attitude import from_euler

    for angles in [(0.0, 0.0, 0.0), (0.1, -0.2, 0.3), (0.0, math.pi / 2, 0.7), (-1.0, 0.4, -2.5)]:
        np.testing.assert_allclose(from_euler(*angles), quaternion_from_euler(*angles), rtol=0, atol=1e-15)


def test_cruise_pitch_offset_is_low_passed():
    from tailsitter_awpid.guidance import make_guidance
    from tailsitter_bringup.flight.config import load_phase

    cfg = load_phase("cruise").controller.guidance
    assert cfg.pitch_filter_s > 0
    Va, level = cfg.airspeed_mps, tuple(quaternion_from_euler(0, 0, 0))
    guidance = make_guidance(cfg, 9.81, 0.01)
    guidance.reference(0.0, (0.0, 0.0, -10.0), (Va, 0.0, 0.0), level, Va, 0.0, CALM)  # on the reference: offset 0
    ref = guidance.reference(0.01, (0.0, 0.0, -9.5), (Va, 0.0, 0.0), level, Va, 0.0, CALM)  # 0.5 m low
    gain = 0.01 / (cfg.pitch_filter_s + 0.01)
    balance = cfg.kp_balance * (2 - cfg.speed_weight) * 0.5  # 0.5 m of potential energy short
    assert balance < cfg.max_pitch_offset_rad
    assert euler_from_quaternion(ref.e)[1] == pytest.approx(cfg.theta_trim_rad + gain * balance)


def test_the_former_cruise_kind_shares_the_pitch_between_height_and_speed():
    from tailsitter_awpid.config import CruiseGuidance
    from tailsitter_awpid.guidance import make_guidance

    cfg = CruiseGuidance(kind="cruise", airspeed_mps=7.2, theta_trim_rad=0.0, kp_h=0.3, kd_h=0.15, kp_Va=0.15,
                         max_pitch_offset_rad=0.3, max_alpha_rad=0.12, kp_psi=0.5, max_bank_rad=0.3)
    level = tuple(quaternion_from_euler(0, 0, 0))
    ref = make_guidance(cfg, 9.81, 0.01).reference(0.0, (0.0, 0.0, -10.0), (7.2, 0.0, 0.0), level, 6.2, 0.0, CALM)
    assert euler_from_quaternion(ref.e)[1] == pytest.approx(-0.15 * 1.0)  # 1 m/s short: nose down


def test_hover_heading_turns_the_belly_toward_the_demand_line_at_a_bounded_rate():
    from tailsitter_awpid.guidance import steer_heading

    dt = 0.01

    def steer(heading, line, dt):
        return steer_heading(heading, line, math.hypot(*line), 0.5, 1.0, dt)  # threshold 0.5 m/s^2, 1 rad/s

    # demand toward the east, belly north: turn +dt * rate toward +90 deg
    assert steer(0.0, (0.0, 2.0), dt) == pytest.approx(0.01)
    # demand toward the south-east (135 deg): the belly's line is nearer at -45 deg -> turn negative
    assert steer(0.0, (-1.0, 1.0), dt) == pytest.approx(-0.01)
    # already on the line (facing away from the demand is as good): no turn beyond the error
    assert steer(math.pi / 2, (0.0, -2.0), dt) == pytest.approx(math.pi / 2)
    assert steer(0.0, (2.0, 0.004), dt) == pytest.approx(math.atan2(0.004, 2.0))  # small: all of it
    # below the threshold the heading holds
    assert steer(0.3, (0.0, 0.4), dt) == 0.3


def test_the_heading_turns_only_with_a_steering_rate():
    from tailsitter_awpid.config import LandingGuidance
    from tailsitter_awpid.guidance import make_guidance

    def heading_after(rate_rps):
        outer = HoverOuterLoop(kp_pos=4.0, kd_pos=3.5, max_tilt_rad=0.4, heading_rate_rps=rate_rps)
        cfg = LandingGuidance(kind="landing", descent_rate_mps=0.5, flare_altitude_m=3.0,
                              touchdown_rate_mps=0.3, climb_accel_mps2=3.0, motor_cut_altitude_m=0.0,
                              motor_cut_confirm_steps=5, outer=outer)
        guidance = make_guidance(cfg, 9.81, 0.01)
        e = upright(0.0)
        for k in range(50):  # 5 m east of the hold point: a large demand toward the west
            guidance.reference(0.01 * k, (0.0, 5.0 if k else 0.0, -30.0), (0.0, 0.0, 0.0), e, 0.0, 0.0, CALM)
        return guidance.heading

    assert heading_after(0.0) == 0.0
    assert abs(heading_after(1.0)) == pytest.approx(0.49, abs=0.02)  # 1 rad/s for 0.49 s


def test_landing_stands_up_below_the_upright_altitude():
    from tailsitter_awpid.config import LandingGuidance
    from tailsitter_awpid.guidance import make_guidance

    outer = HoverOuterLoop(kp_pos=4.0, kd_pos=3.5, max_tilt_rad=0.4)
    cfg = LandingGuidance(kind="landing", descent_rate_mps=0.5, flare_altitude_m=3.0, touchdown_rate_mps=0.3,
                          climb_accel_mps2=3.0, motor_cut_altitude_m=0.0, motor_cut_confirm_steps=5,
                          upright_altitude_m=0.3, upright_max_tilt_rad=0.1, outer=outer)

    def tilt_at(h):  # 5 m off the hold point: the lean limit applies
        guidance = make_guidance(cfg, 9.81, 0.01)
        guidance.reference(0.0, (0.0, 0.0, -h), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, CALM)
        ref = guidance.reference(0.01, (5.0, 0.0, -h), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, CALM)
        return math.acos(-rotate(ref.e, (1.0, 0.0, 0.0))[2])

    assert tilt_at(1.0) == pytest.approx(0.4)
    assert tilt_at(0.2) == pytest.approx(0.1)


def test_the_cruise_speed_integrator_pitches_up_for_a_lasting_surplus_and_stops_at_its_limit():
    from tailsitter_awpid.guidance import _pitch_offset, make_guidance
    from tailsitter_bringup.flight.config import load_phase

    def offset(guidance, Va):  # the pitch offset (rad) on the reference altitude, level: a step of the integral
        return _pitch_offset(guidance.parameters, guidance.state, 0.0, 0.0, Va)

    cfg = load_phase("cruise").controller.guidance
    assert cfg.ki_speed > 0
    without = make_guidance(cfg.model_copy(update={"ki_speed": 0.0}), 9.81, 0.01)
    guidance = make_guidance(cfg, 9.81, 0.01)
    fast = cfg.airspeed_mps + 0.5  # 0.5 m/s too fast, on the reference altitude
    for _ in range(100):  # 1 s
        extra = offset(guidance, fast) - offset(without, fast)
    assert extra == pytest.approx(cfg.ki_speed * 0.5 * 1.0)  # nose up by ki times the integral, 0.5 m
    for _ in range(10000):
        extra = offset(guidance, fast) - offset(without, fast)
    assert extra == pytest.approx(cfg.max_speed_integral_rad)  # held at the limit ...
    for _ in range(100):  # ... without winding up: 1 s too slow takes the same 0.5 m off at once
        extra = offset(guidance, cfg.airspeed_mps - 0.5) - offset(without, cfg.airspeed_mps - 0.5)
    assert extra == pytest.approx(cfg.max_speed_integral_rad - cfg.ki_speed * 0.5)
