"""The certainty-equivalence law (adaptation.CertaintyEquivalenceLaw): the gains follow b_0 / b_hat
through the low-pass, the projection, the rate limit, the dead zone and the warm-up; a gain set
from outside is the new tuned gain; it restores the tuned loop on an actuator weaker than the
one its gains were tuned for; and with error_energy its design gains win back a detuned start."""
import numpy as np
import pytest
from pydantic import ValidationError

from tailsitter_awpid.adaptation import CertaintyEquivalenceLaw
from tailsitter_awpid.config import CertaintyEquivalenceAdaptation, ErrorEnergy, StallGuard
from tailsitter_awpid.pid import AdaptiveIncrementalPID
from tailsitter_bringup.flight.config import load_phase

BOUNDS = (np.array([[-10.0, -10.0, -10.0]]), np.array([[10.0, 10.0, 10.0]]))


def law(b0=-0.7, smoothing=0.05, dead_zone=0.01, warmup=0, ratio_min=0.5, ratio_max=2.0, rate=0.01):
    return CertaintyEquivalenceLaw([0], [b0], [smoothing], [dead_zone], [warmup], [ratio_min], [ratio_max], [rate])


def steps(ce, gains, s, e=0.1, n=1, unsaturated=True, alpha_margin=np.inf):
    """Gains after ``n`` updates with sensitivity ``s``, error ``e`` and the guidance's alpha
    margin (rad) (a one-channel bank)."""
    flag = np.array([unsaturated])
    zero = np.zeros(1)
    for _ in range(n):
        ce.update(gains, *BOUNDS, np.array([e]), zero, zero, np.array([s]), flag, alpha_margin)
    return gains


def test_the_gains_scale_by_the_nominal_over_the_identified_effectiveness():
    gains = steps(law(), np.array([[-2.0, -0.02, -0.01]]), s=-0.35, n=2000)  # half the elevator
    np.testing.assert_allclose(gains, [[-4.0, -0.04, -0.02]], rtol=1e-6)
    gains = steps(law(), np.array([[-2.0, -0.02, 0.0]]), s=-0.7 / 1.25, n=2000)  # b 0.8 of nominal
    np.testing.assert_allclose(gains[0, :2], [-2.5, -0.025], rtol=1e-6)


def test_the_nominal_effectiveness_leaves_the_tuned_gains():
    gains = steps(law(), np.array([[-2.0, -0.02, 0.0]]), s=-0.7, n=500)
    assert gains.tolist() == [[-2.0, -0.02, 0.0]]


@pytest.mark.parametrize("s, ratio", [(-0.01, 2.0), (+0.7, 2.0), (-7.0, 0.5), (np.nan, 1.0)])
def test_projection_keeps_the_ratio_in_its_bounds_whatever_the_identifier_says(s, ratio):
    """A vanishing or wrong-sign estimate cannot run the gains away; a non-finite one is ignored."""
    gains = steps(law(), np.array([[-2.0, -0.02, 0.0]]), s=s, n=3000)
    np.testing.assert_allclose(gains[0, 0], -2.0 * ratio, rtol=1e-9)


def test_the_ratio_moves_at_most_rate_per_sample():
    ce = law(smoothing=1.0, rate=0.01)
    gains = steps(ce, np.array([[-2.0, -0.02, 0.0]]), s=-0.35, n=10)  # the estimate jumps to half at once
    np.testing.assert_allclose(gains[0, 0], -2.0 * 1.1, rtol=1e-9)


def test_no_update_in_the_dead_zone_during_warm_up_or_in_saturation():
    for kwargs, e, unsaturated in (({}, 0.005, True), ({"warmup": 1000}, 0.1, True), ({}, 0.1, False)):
        gains = steps(law(**kwargs), np.array([[-2.0, -0.02, 0.0]]), s=-0.35, e=e, n=500, unsaturated=unsaturated)
        assert gains.tolist() == [[-2.0, -0.02, 0.0]], kwargs


def test_a_gain_set_from_outside_is_the_new_tuned_gain():
    ce = law()
    gains = steps(ce, np.array([[-2.0, -0.02, 0.0]]), s=-0.35, n=2000)
    gains[0, 0] = -3.0  # a parameter change: the gain for the nominal vehicle is now -3
    gains = steps(ce, gains, s=-0.35, n=1)
    np.testing.assert_allclose(gains[0, :2], [-6.0, -0.04], rtol=1e-9)


def test_parameters_are_validated_with_their_names():
    good = {"law": "certainty_equivalence", "nominal_sensitivity": -0.7, "smoothing": 0.01, "ratio_min": 0.5,
            "ratio_max": 2.0, "rate": 0.002}
    CertaintyEquivalenceAdaptation.model_validate(good)
    for key, value in (("nominal_sensitivity", 0.0), ("smoothing", 0.0), ("ratio_min", 1.5), ("ratio_max", 0.9),
                       ("rate", 0.0), ("warmup_samples", -1), ("dead_zone", -0.1)):
        with pytest.raises(ValidationError, match=key):
            CertaintyEquivalenceAdaptation.model_validate({**good, key: value})


def tilt_loop(b, ce, seconds=40.0, dt=0.01, seed=0, start=(-2.0, -0.02, 0.0)):
    """RMS of theta on theta'' = b u + gust torque (the hover tilt loop, gains ``start``, tuned
    (-2, -0.02, 0) for b = -71.5 rad/s^2 per rad), with the identifier's estimate of the
    one-step d q / d u = b dt."""
    pid = AdaptiveIncrementalPID(gains=[start], gain_min=[(-6.0, -0.06, 0.0)],
                                 gain_max=[(-1.0, -0.01, 0.0)], u_min=[-0.4], u_max=[0.4], u_initial=[0.0],
                                 laws=[ce] if ce else [])
    rng = np.random.default_rng(seed)
    gust = rng.normal(scale=4.0, size=int(seconds / dt))  # rad/s^2, white
    estimate = b * dt * (1.0 + 0.2 * rng.normal(size=gust.size))  # a noisy identifier, right on average
    theta = q = 0.0
    history = []
    for d, s in zip(gust, estimate):
        u = pid.step(np.array([-theta - 0.133 * q]), np.array([s]))[0]
        q += (b * u - 2.0 * q + d) * dt
        theta += q * dt
        history.append(theta)
    return float(np.sqrt(np.mean(np.square(history[len(history) // 4:])))), pid.gains[0].copy()


def test_on_a_half_effective_actuator_the_law_restores_the_tuned_loop():
    make = lambda: law(b0=-0.715, smoothing=0.01, dead_zone=0.002, rate=0.002)  # noqa: E731
    tuned, _ = tilt_loop(-71.5, None)
    nominal, nominal_gains = tilt_loop(-71.5, make())
    frozen, _ = tilt_loop(-71.5 / 2, None)
    adaptive, gains = tilt_loop(-71.5 / 2, make())
    assert frozen > 1.3 * tuned  # the weaker actuator costs tracking with the tuned gains ...
    assert gains[0] < -3.5  # ... the law doubles the gains (kp -2 -> -4) ...
    assert adaptive < frozen - 0.8 * (frozen - tuned)  # ... and wins back most of the loss
    assert abs(nominal_gains[0] + 2.0) < 0.2 and nominal < 1.05 * tuned  # the nominal loop stays tuned


def test_parameters_change_in_flight_and_the_ratio_carries_on():
    ce = law(rate=0.001)
    gains = steps(ce, np.array([[-2.0, -0.02, 0.0]]), s=-0.35, n=100)  # ratio 1.1 after 100 samples
    new = CertaintyEquivalenceAdaptation(law="certainty_equivalence", nominal_sensitivity=-0.7, smoothing=0.05,
                                         dead_zone=0.01, ratio_min=0.5, ratio_max=2.0, rate=0.01)
    ce.reconfigure([new], np.inf)
    gains = steps(ce, gains, s=-0.35, n=10)
    np.testing.assert_allclose(gains[0, 0], -2.0 * 1.2, rtol=1e-6)


def energy_law(rate_kp=0.02, dead_zone=0.01, leakage=0.002, stall_guard=None, **kwargs):
    """``law(**kwargs)`` with the design gains adapting by error energy (ErrorEnergy)."""
    ce = law(**kwargs)
    ce._set_error_energy([ErrorEnergy(rates={"kp": rate_kp, "ki": rate_kp / 100, "kd": 0.0}, error_scale=0.05,
                                      dead_zone=dead_zone, leakage=leakage, stall_guard=stall_guard)])
    return ce


def test_error_energy_raises_the_design_gains_along_kp_and_leaks_back():
    gains = steps(energy_law(), np.array([[-1.0, -0.01, 0.0]]), s=-0.7, e=0.1, n=200)  # nominal b, large errors
    assert gains[0, 0] < -1.5 and gains[0, 1] < -0.015  # raised along the sign of kp
    gains = steps(energy_law(), np.array([[-1.0, -0.01, 0.0]]), s=-0.7, e=0.005, n=500)  # in the dead zone
    assert gains.tolist() == [[-1.0, -0.01, 0.0]]
    ce = energy_law()
    gains = steps(ce, np.array([[-1.0, -0.01, 0.0]]), s=-0.7, e=0.1, n=200)
    raised = gains[0, 0]
    gains = steps(ce, gains, s=-0.7, e=0.0, n=2000)  # errors gone: leaks back to the gain set from outside
    assert raised < -1.5 and abs(gains[0, 0] + 1.0) < 0.05 * abs(raised + 1.0)


def test_error_energy_and_the_effectiveness_ratio_multiply():
    """Half the actuator: the ratio doubles whatever the design gains became."""
    ce = energy_law(dead_zone=1.0)  # error energy off (the errors stay in its dead zone)
    gains = steps(ce, np.array([[-2.0, -0.02, 0.0]]), s=-0.35, e=0.1, n=2000)
    np.testing.assert_allclose(gains[0, :2], [-4.0, -0.04], rtol=1e-6)
    ce = energy_law(rate_kp=0.0, leakage=0.0)  # rates 0: exactly the law without error energy
    reference = steps(law(), np.array([[-2.0, -0.02, 0.0]]), s=-0.5, e=0.1, n=700)
    np.testing.assert_array_equal(steps(ce, np.array([[-2.0, -0.02, 0.0]]), s=-0.5, e=0.1, n=700), reference)


def test_on_a_detuned_start_the_error_energy_wins_back_the_tuned_loop():
    """The hover tilt loop started at half its tuned gains on the nominal actuator."""
    def detuned(ce):
        pid_gains = (-1.0, -0.01, 0.0)
        return tilt_loop(-71.5, ce, start=pid_gains)
    tuned, _ = tilt_loop(-71.5, None)
    frozen, _ = detuned(None)
    plain, _ = detuned(law(b0=-0.715, smoothing=0.01, dead_zone=0.002, rate=0.002))
    adaptive, gains = detuned(energy_law(rate_kp=0.04, dead_zone=0.005, leakage=0.0005, b0=-0.715, smoothing=0.01,
                                         rate=0.002))  # the error-energy parameters of test_lyapunov.py's loop
    assert frozen > 1.2 * tuned  # half the gains cost tracking ...
    assert plain > frozen - 0.1 * (frozen - tuned)  # ... certainty equivalence alone keeps them (b_hat = b_0) ...
    assert adaptive < frozen - 0.5 * (frozen - tuned) and gains[0] < -1.5  # ... error energy wins back half


GUARD = StallGuard(margin_rad=0.07, smoothing=0.01, warmup_samples=300)


def test_the_stall_guard_holds_the_error_energy_near_the_stall_limiter_and_lets_it_leak():
    start = np.array([[-1.0, -0.01, 0.0]])
    far = steps(energy_law(stall_guard=GUARD), start.copy(), s=-0.7, e=0.1, n=600, alpha_margin=0.10)
    assert far[0, 0] < -1.5  # a wing 0.10 rad below the limiter: raised as without a guard, after the warm-up
    near = steps(energy_law(stall_guard=GUARD), start.copy(), s=-0.7, e=0.1, n=600, alpha_margin=0.045)
    assert near.tolist() == start.tolist()  # a heavy wing 0.045 rad below it: held
    warm = steps(energy_law(stall_guard=GUARD), start.copy(), s=-0.7, e=0.1, n=300, alpha_margin=0.10)
    assert warm.tolist() == start.tolist()  # the guard's filter settles first
    ce = energy_law(stall_guard=GUARD)
    raised = steps(ce, start.copy(), s=-0.7, e=0.1, n=600, alpha_margin=0.10)[0, 0]
    # the mean alpha climbs to within 0.045 rad of the limiter: no more error energy, the leakage runs
    gains = steps(ce, np.array([[raised, -0.02, 0.0]]), s=-0.7, e=0.1, n=3000, alpha_margin=0.045)
    assert abs(gains[0, 0] + 1.0) < 0.05 * abs(raised + 1.0)


def test_the_stall_guard_follows_the_low_passed_margin_not_each_sample():
    """Gust samples past the limiter (margin < 0) on a wing whose mean margin is large do not hold it."""
    margins = np.where(np.arange(2000) % 10 == 0, -0.05, 0.11)  # mean 0.094: the nominal cruise's median
    ce, gains = energy_law(stall_guard=GUARD), np.array([[-1.0, -0.01, 0.0]])
    for m in margins:
        steps(ce, gains, s=-0.7, e=0.1, alpha_margin=m)
    assert gains[0, 0] < -1.5


def cruise_guard() -> StallGuard:
    """The stall guard the cruise elevator ships with (phases/cruise.yaml)."""
    return load_phase("cruise").controller.channels.delta_e.adaptation.error_energy.stall_guard


def test_the_cruise_guard_holds_a_heavy_wing_through_a_gust_and_raises_a_nominal_one():
    """The shipped guard against the heavy cruise (mass x1.25: mean margin 0.042 rad) through a
    1.5 s gust that lifts the margin to 0.10 rad: a 1 s low-pass (0.01) would pass 0.07 (0.087)
    and let error energy in; the shipped 3 s one (0.065) holds. The nominal wing (0.096) is raised
    once the warm-up is over."""
    guard = cruise_guard()
    steady, after_warmup = 0.042, guard.warmup_samples + 200
    heavy = np.full(after_warmup + 600, steady)
    heavy[after_warmup:after_warmup + 150] = 0.10  # 1.5 s at 100 Hz
    ce, gains = energy_law(stall_guard=guard), np.array([[-1.0, -0.01, 0.0]])
    for m in heavy:
        steps(ce, gains, s=-0.7, e=0.1, alpha_margin=m)
    assert gains.tolist() == [[-1.0, -0.01, 0.0]]
    nominal = steps(energy_law(stall_guard=guard), np.array([[-1.0, -0.01, 0.0]]), s=-0.7, e=0.1,
                    n=guard.warmup_samples + 200, alpha_margin=0.096)
    assert nominal[0, 0] < -1.5


def test_without_a_stall_limiter_the_guard_never_holds():
    """Hover (alpha margin inf) and no guard: the same gains as the law without a guard."""
    reference = steps(energy_law(), np.array([[-1.0, -0.01, 0.0]]), s=-0.7, e=0.1, n=400, alpha_margin=0.01)
    hover = steps(energy_law(stall_guard=GUARD), np.array([[-1.0, -0.01, 0.0]]), s=-0.7, e=0.1, n=400)
    np.testing.assert_array_equal(hover, reference)


def test_stall_guard_parameters_are_validated_with_their_names():
    for bad, name in (({"margin_rad": 0.0, "smoothing": 0.01}, "margin_rad"),
                      ({"margin_rad": 0.07, "smoothing": 1.5}, "smoothing"),
                      ({"margin_rad": 0.07, "smoothing": 0.01, "warmup_samples": -1}, "warmup_samples")):
        with pytest.raises(ValidationError, match=name):
            StallGuard(**bad)
