"""The error-energy law (adaptation.LyapunovLaw): dead zone, normalisation, direction, leakage,
re-anchoring, the saturation freeze, and that it pays on a loop whose actuator is weaker than
the one its gains were tuned for."""
import numpy as np
import pytest
from pydantic import ValidationError

from tailsitter_awpid.adaptation import LyapunovLaw
from tailsitter_awpid.config import LyapunovAdaptation, StallGuard
from tailsitter_awpid.pid import AdaptiveIncrementalPID

BOUNDS = (np.array([[-10.0, -10.0, -10.0]]), np.array([[10.0, 10.0, 10.0]]))


def law(rates=(0.01, 0.001, 0.0), error_scale=0.1, dead_zone=0.02, leakage=0.0):
    return LyapunovLaw([0], [rates], [error_scale], [dead_zone], [leakage])


def steps(lyapunov, gains, errors, unsaturated=True):
    """Gains after one update per error in ``errors`` (a one-channel bank)."""
    flag = np.array([unsaturated])
    zero = np.zeros(1)
    for e in errors:
        lyapunov.update(gains, *BOUNDS, np.array([e]), zero, zero, zero, flag)
    return gains


def test_errors_inside_the_dead_zone_leave_the_gains_alone():
    gains = steps(law(leakage=0.01), np.array([[-2.0, -0.02, 0.0]]), [0.02, -0.015, 0.0, 0.019] * 50)
    assert gains.tolist() == [[-2.0, -0.02, 0.0]]


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_gains_grow_in_magnitude_along_the_sign_of_kp_at_most_rate_per_sample(sign):
    start = np.array([[2.0 * sign, 0.02 * sign, 0.0]])
    gains = steps(law(), start.copy(), [1e6, -1e6] * 50)  # psi -> 1: the normalised rate is the bound
    growth = (gains - start) * sign
    np.testing.assert_allclose(growth, [[1.0, 0.1, 0.0]], rtol=1e-9)
    small = steps(law(), start.copy(), [0.12] * 100)  # x = 0.1 = error_scale: psi = 1/2
    np.testing.assert_allclose((small - start) * sign, [[0.5, 0.05, 0.0]], rtol=1e-9)


def test_leakage_returns_the_gains_to_their_anchor_once_the_errors_are_small():
    lyapunov = law(leakage=0.01)
    gains = steps(lyapunov, np.array([[-2.0, -0.02, 0.0]]), [0.5] * 200)
    assert gains[0, 0] < -2.5
    gains = steps(lyapunov, gains, [0.0] * 1000)
    np.testing.assert_allclose(gains, [[-2.0, -0.02, 0.0]], atol=1e-4)


def test_a_gain_set_from_outside_becomes_the_new_anchor():
    lyapunov = law(leakage=0.01)
    gains = steps(lyapunov, np.array([[-2.0, -0.02, 0.0]]), [0.5] * 100)
    gains[0, 0] = -3.0  # a parameter change (Controller.reconfigure replaces the adapted gain)
    gains = steps(lyapunov, gains, [0.0] * 2000)
    np.testing.assert_allclose(gains[0, :2], [-3.0, -0.02], atol=1e-6)


def test_a_saturated_channel_does_not_adapt():
    gains = steps(law(), np.array([[-2.0, -0.02, 0.0]]), [1.0] * 100, unsaturated=False)
    assert gains.tolist() == [[-2.0, -0.02, 0.0]]


def test_rates_and_leakage_are_validated_with_their_names():
    good = {"law": "lyapunov", "rates": {"kp": 0.01, "ki": 0.0, "kd": 0.0}, "error_scale": 0.05, "leakage": 0.001}
    LyapunovAdaptation.model_validate(good)
    for key, value, name in (("rates", {"kp": -1.0, "ki": 0.0, "kd": 0.0}, "rates.kp"),
                             ("leakage", 1.0, "leakage"), ("error_scale", 0.0, "error_scale")):
        with pytest.raises(ValidationError, match=name.split(".")[0]):
            LyapunovAdaptation.model_validate({**good, key: value})


def tilt_loop(b, lyapunov, seconds=40.0, dt=0.01, seed=0):
    """RMS of theta on theta'' = b u + gust torque, the hover tilt loop of the phases (error
    theta_err + 0.133 q_err, gains tuned for b = -71.5: kp -2, ki -0.02), one PID channel."""
    pid = AdaptiveIncrementalPID(gains=[(-2.0, -0.02, 0.0)], gain_min=[(-6.0, -0.06, 0.0)],
                                 gain_max=[(-1.0, -0.01, 0.0)], u_min=[-0.4], u_max=[0.4], u_initial=[0.0],
                                 laws=[lyapunov] if lyapunov else [])
    gust = np.random.default_rng(seed).normal(scale=4.0, size=int(seconds / dt))  # rad/s^2, white
    theta = q = 0.0
    history = []
    for k, d in enumerate(gust):
        u = pid.step(np.array([-theta - 0.133 * q]), np.zeros(1))[0]
        q += (b * u - 2.0 * q + d) * dt
        theta += q * dt
        history.append(theta)
    return float(np.sqrt(np.mean(np.square(history[len(history) // 4:])))), pid.gains[0].copy()


def test_on_a_half_effective_actuator_the_law_raises_the_gains_and_cuts_the_error():
    make = lambda: LyapunovLaw([0], [(0.04, 0.0004, 0.0)], [0.05], [0.005], [0.0005])  # noqa: E731
    tuned, _ = tilt_loop(-71.5, None)
    frozen, _ = tilt_loop(-71.5 / 2, None)
    adaptive, gains = tilt_loop(-71.5 / 2, make())
    assert frozen > 1.3 * tuned  # the weaker actuator costs tracking with the tuned gains ...
    assert gains[0] < -2.5  # ... the law raises the gain's magnitude ...
    assert adaptive < frozen - 0.5 * (frozen - tuned)  # ... and wins back over half of the loss


def test_the_stall_guard_holds_the_law_near_the_stall_limiter():
    """The same guard as certainty equivalence's error energy (config.StallGuard): no error
    energy while the low-passed alpha margin is below margin_rad (rad)."""
    guarded = LyapunovLaw([0], [(0.01, 0.001, 0.0)], [0.1], [0.02], [0.0],
                          [StallGuard(margin_rad=0.07, smoothing=0.01, warmup_samples=0)])
    flag, zero = np.array([True]), np.zeros(1)
    gains = np.array([[-2.0, -0.02, 0.0]])
    for margin in (0.045,) * 300 + (0.10,) * 300:
        guarded.update(gains, *BOUNDS, np.array([0.2]), zero, zero, zero, flag, margin)
        if margin == 0.045:
            assert gains.tolist() == [[-2.0, -0.02, 0.0]]
    assert gains[0, 0] < -2.5  # once the mean margin is back above 0.07 the gains rise
