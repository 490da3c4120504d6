"""Wind estimation (tailsitter_awpid.wind) and the hover guidance that uses it."""
import math

import numpy as np
import pytest

from tailsitter_awpid.attitude import from_euler, rotate, rotate_inverse
from tailsitter_awpid.config import HoverOuterLoop, HoverWind, TakeoffGuidance, WindEstimator
from tailsitter_awpid.guidance import make_guidance, upright
from tailsitter_awpid.wind import AirDataWind, HoverForceWind, WindEstimate

G, DT = 9.81, 0.01


def air_data_of(v_ned, wind_ned, e):
    """[Va alpha beta] of the air-relative velocity v - w in body axes (B&M 2.8)."""
    u, v, w = rotate_inverse(e, tuple(a - b for a, b in zip(v_ned, wind_ned)))
    Va = math.sqrt(u * u + v * v + w * w)
    return (Va, math.atan2(w, u), math.asin(v / Va))


def test_air_data_wind_triangle_recovers_the_wind_in_cruise():
    wind = (1.5, -2.0, 0.4)
    e = from_euler(0.1, 0.05, 0.8)
    v_ned = rotate(e, (7.5, 0.3, 0.2))
    estimator = AirDataWind(WindEstimator(source="air_data", filter_s=0.5), G, DT)
    for _ in range(5):
        est = estimator.update(v_ned, e, air_data_of(v_ned, wind, e))
    np.testing.assert_allclose(est.wind_ned, wind, atol=1e-12)


def fly_hover_point_mass(accel_wind, steps, tilt_rad=0.2, vertical_accel=0.0):
    """A point mass leaning ``tilt_rad`` toward north with the thrust it needs for the vertical
    acceleration ``vertical_accel`` (m/s^2, down positive), pushed by ``accel_wind``; the
    observer's last estimate."""
    e = from_euler(0.0, math.pi / 2 - tilt_rad, 0.0)  # body x up, tipped toward north
    b = rotate(e, (1.0, 0.0, 0.0))
    thrust = (G - vertical_accel) / -b[2]
    estimator = HoverForceWind(WindEstimator(source="hover_force", filter_s=0.3), G, DT)
    v = [0.0, 0.0, 0.0]
    for _ in range(steps):
        est = estimator.update(tuple(v), e, (0.0, 0.0, 0.0))
        a = (thrust * b[0] + accel_wind[0], thrust * b[1] + accel_wind[1], G + thrust * b[2])
        v = [vi + DT * ai for vi, ai in zip(v, a)]
    return est


def test_hover_observer_finds_the_aerodynamic_acceleration_and_its_wind():
    est = fly_hover_point_mass((-2.7, 0.6), 400)
    np.testing.assert_allclose(est.accel_ne, (-2.7, 0.6), atol=1e-3)
    k = WindEstimator().hover_drag_per_mass_per_m
    speed = math.hypot(*est.wind_ned[:2])
    assert speed == pytest.approx(math.sqrt(math.hypot(-2.7, 0.6) / k), rel=1e-3)
    assert est.wind_ned[0] < 0 and est.wind_ned[2] == 0.0  # along the force; vertical unobservable


def test_hover_observer_reads_no_wind_while_the_throttle_brakes_a_climb():
    # stopping the landing's 5 m/s climb: thrust far below the weight while leaning 0.2 rad.
    # Assuming thrust = weight would read g tan(0.2) - (g - 3) tan(0.2) = 0.6 m/s^2 of wind.
    est = fly_hover_point_mass((0.0, 0.0), 300, vertical_accel=3.0)
    assert math.hypot(*est.accel_ne) < 0.02


def hover_guidance(weathervane="belly", max_tilt_rad=0.15):
    wind = HoverWind(lean_margin_rad=0.1, drift_scale_m=0.3, max_lean_rad=0.38, weathervane=weathervane)
    outer = HoverOuterLoop(max_tilt_rad=max_tilt_rad, wind=wind)
    cfg = TakeoffGuidance(kind="takeoff", target_altitude_m=10.0, climb_rate_mps=1.0,
                          climb_accel_mps2=0.5, outer=outer)
    return make_guidance(cfg, G, DT)


def test_the_lean_cancels_the_estimated_wind_within_a_wind_following_limit():
    thrust_axis = lambda ref: rotate(ref.e, (1.0, 0.0, 0.0))  # noqa: E731
    guidance = hover_guidance("off")
    wind = WindEstimate((0.0, 0.0, 0.0), (-2.0, 0.0))  # pushed south at 2 m/s^2
    ref = guidance.reference(0.0, (0.0, 0.0, -10.0), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, wind)
    b = thrust_axis(ref)
    assert b[0] / -b[2] * G == pytest.approx(2.0)  # on the hold point: the lean is the wind's, north
    # far off the hold point the feedback adds at most lean_margin_rad beyond the wind's lean
    ref = guidance.reference(0.01, (-50.0, 0.0, -10.0), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, wind)
    b = thrust_axis(ref)
    assert math.acos(-b[2]) == pytest.approx(math.atan(2.0 / G) + 0.1)
    strong = WindEstimate((0.0, 0.0, 0.0), (-6.0, 0.0))  # beyond the cap: held at max_lean_rad
    ref = guidance.reference(0.02, (-50.0, 0.0, -10.0), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, strong)
    assert math.acos(-thrust_axis(ref)[2]) == pytest.approx(0.38)


def test_position_gains_follow_from_the_drift_and_lean_scales():
    outer = hover_guidance().cfg.outer
    kp, kd = outer.position_gains(G)
    assert kp == pytest.approx(G * 0.1 / 0.3) and kd == pytest.approx(math.sqrt(2 * kp))
    with pytest.raises(ValueError, match="kp_pos"):
        HoverOuterLoop(kp_pos=1.0, max_tilt_rad=0.1, wind=outer.wind)
    with pytest.raises(ValueError, match="required"):
        HoverOuterLoop(max_tilt_rad=0.1)


@pytest.mark.parametrize("mode, heading", [("belly", math.pi / 2), ("span", 0.0), ("off", 0.0)])
def test_weathervane_turns_the_belly_or_the_span_into_the_wind(mode, heading):
    guidance = hover_guidance(mode)
    wind = WindEstimate((0.0, -3.0, 0.0), (0.0, -2.7))  # from the east
    for k in range(400):  # 4 s at 0.5 rad/s: enough for a quarter turn
        guidance.reference(0.01 * k, (0.0, 0.0, -10.0), (0.0, 0.0, 0.0), upright(guidance.heading), 0.0, 0.0, wind)
    assert math.cos(guidance.heading - heading) ** 2 == pytest.approx(1.0, abs=1e-9)  # either way along it


def test_the_landing_stands_up_earlier_in_a_strong_wind_and_stays_up():
    from tailsitter_awpid.config import LandingGuidance

    wind_cfg = HoverWind(lean_margin_rad=0.1, drift_scale_m=0.3, max_lean_rad=0.8)
    cfg = LandingGuidance(kind="landing", descent_rate_mps=0.5, flare_altitude_m=3.0, touchdown_rate_mps=0.3,
                          climb_accel_mps2=2.0, motor_cut_altitude_m=0.0, motor_cut_confirm_steps=5,
                          upright_altitude_m=0.4, upright_max_tilt_rad=0.14, upright_rate_rps=0.25,
                          outer=HoverOuterLoop(max_tilt_rad=0.8, wind=wind_cfg))
    strong = WindEstimate((0.0, 0.0, 0.0), (-G * math.tan(0.6), 0.0))  # takes 0.6 rad of lean
    # stand up below 0.3 m/s * (0.6 - 0.14) rad / 0.25 rad/s = 0.552 m instead of 0.4 m
    tilts = []
    guidance = make_guidance(cfg, G, DT)
    for k, h in enumerate((0.60, 0.50, 0.60)):  # a gust lifts it again: still standing
        ref = guidance.reference(0.01 * k, (0.0, 0.0, -h), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, strong)
        tilts.append(math.acos(-rotate(ref.e, (1.0, 0.0, 0.0))[2]))
    assert tilts[0] == pytest.approx(0.6) and tilts[1] == pytest.approx(0.14) and tilts[2] == pytest.approx(0.14)


def test_the_landing_waits_over_the_pad_until_the_wind_lets_it_stand_up():
    from tailsitter_awpid.config import LandingGuidance, TouchdownHold

    wind_cfg = HoverWind(lean_margin_rad=0.1, drift_scale_m=0.3, max_lean_rad=0.6)
    hold = TouchdownHold(altitude_m=1.5, max_wind_lean_rad=0.2, max_offset_m=0.3, steady_s=1.0)
    cfg = LandingGuidance(kind="landing", descent_rate_mps=0.5, flare_altitude_m=3.0, touchdown_rate_mps=0.3,
                          climb_accel_mps2=2.0, motor_cut_altitude_m=0.0, motor_cut_confirm_steps=5,
                          upright_altitude_m=0.4, upright_max_tilt_rad=0.14, touchdown_hold=hold,
                          outer=HoverOuterLoop(max_tilt_rad=0.6, wind=wind_cfg))
    gusty = WindEstimate((0.0, 0.0, 0.0), (-G * math.tan(0.3), 0.0))  # takes 0.3 rad of lean
    calm = WindEstimate((0.0, 0.0, 0.0), (-G * math.tan(0.1), 0.0))
    guidance = make_guidance(cfg, G, DT)
    refs = []
    for k in range(1500):  # from 2 m: 10 s in the gust, then calm
        wind = gusty if k < 1000 else calm
        refs.append(guidance.reference(DT * k, (0.0, 0.0, -2.0), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, wind).h)
    assert min(refs[:1000]) == pytest.approx(1.5, abs=5e-3)  # waits at the hold altitude
    assert refs[1099] == pytest.approx(1.5, abs=5e-3)  # calm, but not yet for steady_s
    assert refs[1499] < refs[1099] - 0.3 * 3.5  # then descends at the touchdown rate
    off = make_guidance(cfg, G, DT)  # 0.5 m off the pad in calm air: not steady either
    for k in range(1000):
        h = off.reference(DT * k, (0.5 if k else 0.0, 0.0, -2.0), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, calm).h
    assert h == pytest.approx(1.5, abs=5e-3)


def test_a_wind_that_does_not_ease_holds_the_landing_only_for_max_wait_s():
    from tailsitter_awpid.config import LandingGuidance, TouchdownHold

    wind_cfg = HoverWind(lean_margin_rad=0.1, drift_scale_m=0.3, max_lean_rad=0.6)
    gusty = WindEstimate((0.0, 0.0, 0.0), (-G * math.tan(0.25), 0.0))  # 0.25 rad: above 0.2, below 0.3

    def heights(max_wait_s, after_wait_rad):
        hold = TouchdownHold(altitude_m=1.5, max_wind_lean_rad=0.2, max_offset_m=0.3, steady_s=1.0,
                             max_wait_s=max_wait_s, max_wind_lean_after_wait_rad=after_wait_rad)
        cfg = LandingGuidance(kind="landing", descent_rate_mps=0.5, flare_altitude_m=3.0, touchdown_rate_mps=0.3,
                              climb_accel_mps2=2.0, motor_cut_altitude_m=0.0, motor_cut_confirm_steps=5,
                              upright_altitude_m=0.4, upright_max_tilt_rad=0.14, touchdown_hold=hold,
                              outer=HoverOuterLoop(max_tilt_rad=0.6, wind=wind_cfg))
        guidance = make_guidance(cfg, G, DT)
        return [guidance.reference(DT * k, (0.0, 0.0, -2.0), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, gusty).h
                for k in range(2000)]

    forever = heights(None, None)
    assert min(forever) == pytest.approx(1.5, abs=5e-3)  # 20 s in the wind: still waiting
    widened = heights(5.0, 0.3)  # reaches 1.5 m at about 1.4 s, waits 5 s, steady 1 s more, then descends
    assert widened[700] == pytest.approx(1.5, abs=5e-3) and widened[1999] < 0.5
    assert min(heights(5.0, 0.22)) == pytest.approx(1.5, abs=5e-3)  # a gate the wind still exceeds
    assert heights(5.0, None)[1999] < 0.5  # no gate after the wait: the offset alone


def test_the_elevator_trims_the_winds_pitching_moment_on_the_belly():
    wind_cfg = HoverWind(lean_margin_rad=0.1, drift_scale_m=0.3, max_lean_rad=0.41, elevator_trim_rad_per_mps2=0.043)
    cfg = TakeoffGuidance(kind="takeoff", target_altitude_m=10.0, climb_rate_mps=1.0, climb_accel_mps2=0.5,
                          outer=HoverOuterLoop(max_tilt_rad=0.15, wind=wind_cfg))
    guidance = make_guidance(cfg, G, DT)
    on_belly = WindEstimate((0.0, 0.0, 0.0), (-4.8, 0.0))  # belly north, pushed south: 4 m/s on the belly
    ref = guidance.reference(0.0, (0.0, 0.0, -10.0), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, on_belly)
    assert ref.elevator_feedforward_rad == pytest.approx(-0.043 * 4.8)  # trim_hover_in_wind: -0.209 rad
    on_span = WindEstimate((0.0, 0.0, 0.0), (0.0, -4.8))  # pushed west: no pitching moment about body y
    ref = guidance.reference(0.01, (0.0, 0.0, -10.0), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, on_span)
    assert ref.elevator_feedforward_rad == pytest.approx(0.0, abs=1e-12)
    plain = hover_guidance("off")  # without the coefficient: no feed-forward
    ref = plain.reference(0.0, (0.0, 0.0, -10.0), (0.0, 0.0, 0.0), upright(0.0), 0.0, 0.0, on_belly)
    assert ref.elevator_feedforward_rad == 0.0


def test_the_compiled_hover_kernels_equal_their_python_bit_for_bit():
    """The hover attitude kernel and the observer's step, compiled and as Python (``py_func``
    on the same records), on random inputs: numba's math and CPython's round alike here (no
    math.hypot and no ** inside, docs/decisions/2026-12-17-hover-step-cost.md)."""
    from tailsitter_awpid.guidance import HOVER_PARAMETERS, HOVER_STATE, _hover_attitude
    from tailsitter_awpid.wind import HOVER_OBSERVER, _hover_observer_step

    rng = np.random.default_rng(0)
    for k in range(2000):
        e = tuple(float(x) for x in np.array(from_euler(*rng.normal(0.0, 1.0, 3))))
        demand, line, push = rng.normal(0.0, 2.0, 2), rng.normal(0.0, 1.0, 2), rng.normal(0.0, 2.0, 2)
        args = (*map(float, demand), *map(float, line), math.hypot(*line), *map(float, push), e)
        heading = float(rng.normal())
        observed = (11.8, 34.6, 9.81, 0.01, *map(float, rng.normal(0.0, 1.0, 6)))  # gains, g, dt, v_hat, f, a_w
        v_ned = tuple(float(x) for x in rng.normal(0.0, 2.0, 3))
        attitudes, steps = [], []
        for compiled in (True, False):
            parameters, state = np.zeros(1, HOVER_PARAMETERS).view(np.recarray), np.zeros(1, HOVER_STATE).view(np.recarray)
            parameters[0] = (9.81, 0.01, 0.3, 1.0 if k % 4 else 0.0, 0.043 if k % 3 else 0.0)  # some steer, trim off
            state[0] = (heading, *upright(0.0))
            kernel = _hover_attitude if compiled else _hover_attitude.py_func
            attitudes.append((kernel(parameters, state, *args), tuple(state[0])))
            observer = np.zeros(1, HOVER_OBSERVER).view(np.recarray)
            observer[0] = observed
            kernel = _hover_observer_step if compiled else _hover_observer_step.py_func
            steps.append((kernel(observer, *v_ned, e), tuple(observer[0])))
        assert attitudes[0] == attitudes[1]
        assert steps[0] == steps[1]
