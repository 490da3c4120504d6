"""Eq 32 against a hand computation, the MIT gain rules 33-35 in the bank (sign, bounds,
freeze), anti-windup."""
import numpy as np
import pytest

from tailsitter_awpid.adaptation import MitRule
from tailsitter_awpid.pid import AdaptiveIncrementalPID


def make_pid(gains=(2.0, 0.5, 0.25), mu=(0.0, 0.0, 0.0), lo=-1e9, hi=1e9, u0=0.0,
             gmin=(-100.0, -100.0, -100.0), gmax=(100.0, 100.0, 100.0), **kwargs):
    return AdaptiveIncrementalPID(
        gains=[gains], gain_min=[gmin], gain_max=[gmax], u_min=[lo], u_max=[hi], u_initial=[u0],
        laws=[MitRule([0], [mu], kwargs.pop("sensitivity_clip", np.inf))], **kwargs,
    )


def test_eq32_matches_hand_computation():
    pid = make_pid(u0=0.3)
    errors = [1.0, 0.5, -0.25, 2.0]
    # by hand: u(k) = u(k-1) + kp (e - e1) + ki e + kd (e - 2 e1 + e2), history starts at e(0)
    # k=0: e1 = e2 = 1.0 -> 0.3 + 0 + 0.5 + 0 = 0.8
    # k=1: e=0.5, e1=1, e2=1 -> 0.8 + 2(-0.5) + 0.25 + 0.25(0.5 - 2 + 1) = -0.075
    # k=2: e=-0.25, e1=0.5, e2=1 -> -0.075 + 2(-0.75) - 0.125 + 0.25(-0.25 - 1 + 1) = -1.7625
    # k=3: e=2, e1=-0.25, e2=0.5 -> -1.7625 + 4.5 + 1.0 + 0.25(2 + 0.5 + 0.5) = 4.4875
    expected = [0.8, -0.075, -1.7625, 4.4875]
    got = [pid.step(np.array([e]), np.array([0.0]))[0] for e in errors]
    assert got == pytest.approx(expected, abs=1e-12)


def test_gain_update_follows_the_error_gradient_sign():
    # Gamma = e * s; kp += mu Gamma (e - e1), ki += mu Gamma e, kd += mu Gamma (e - 2e1 + e2)
    pid = make_pid(gains=(1.0, 1.0, 1.0), mu=(0.1, 0.2, 0.3))
    pid.step(np.array([0.0]), np.array([0.0]))
    pid.step(np.array([1.0]), np.array([2.0]))  # e=1, e1=0, e2=0, Gamma = 2
    assert pid.gains[0] == pytest.approx([1.0 + 0.1 * 2 * 1, 1.0 + 0.2 * 2 * 1, 1.0 + 0.3 * 2 * 1])
    # a negative sensitivity (output falls when u rises) moves the gains the other way
    neg = make_pid(gains=(1.0, 1.0, 1.0), mu=(0.1, 0.2, 0.3))
    neg.step(np.array([0.0]), np.array([0.0]))
    neg.step(np.array([1.0]), np.array([-2.0]))
    assert np.all(neg.gains[0] < 1.0)


def test_gains_stay_within_bounds():
    pid = make_pid(gains=(1.0, 1.0, 1.0), mu=(10.0, 10.0, 10.0), gmin=(0.5, 0.5, 0.5), gmax=(1.5, 1.2, 1.1))
    rng = np.random.default_rng(0)
    for _ in range(200):
        pid.step(rng.normal(size=1) * 5, rng.normal(size=1) * 5)
        assert np.all(pid.gains >= 0.5) and np.all(pid.gains <= [1.5, 1.2, 1.1])


def test_adaptation_frozen_while_saturated():
    pid = make_pid(gains=(1.0, 1.0, 1.0), mu=(0.1, 0.1, 0.1), lo=-1.0, hi=1.0)
    for _ in range(5):
        pid.step(np.array([10.0]), np.array([1.0]))  # drives u to +1 at once
    assert pid.u[0] == pid.u_max[0]  # on the actuator limit
    frozen = pid.gains.copy()
    pid.step(np.array([12.0]), np.array([1.0]))
    np.testing.assert_array_equal(pid.gains, frozen)


def test_anti_windup_leaves_saturation_as_soon_as_the_error_reverses():
    pid = make_pid(gains=(0.0, 0.1, 0.0), lo=-1.0, hi=1.0)
    for _ in range(1000):  # a long saturation: a position-form integrator would reach 1000
        u = pid.step(np.array([10.0]), np.array([0.0]))[0]
    assert u == 1.0
    u = pid.step(np.array([-1.0]), np.array([0.0]))[0]
    assert u == pytest.approx(0.9)  # one step later it is off the limit by ki * e


def test_no_adaptation_when_asked():
    pid = make_pid(gains=(1.0, 1.0, 1.0), mu=(1.0, 1.0, 1.0))
    pid.step(np.array([0.0]), np.array([1.0]))
    pid.step(np.array([1.0]), np.array([1.0]), adapt=False)
    np.testing.assert_array_equal(pid.gains, [[1.0, 1.0, 1.0]])


def test_sensitivity_is_clipped_and_a_non_finite_one_ignored():
    def adapted_kp(s):
        pid = make_pid(gains=(1.0, 0.0, 0.0), mu=(1.0, 0.0, 0.0), gmin=(-1e9, 0, 0), gmax=(1e9, 0, 0),
                       sensitivity_clip=2.0)
        pid.step(np.array([0.0]), np.array([0.0]))
        pid.step(np.array([1.0]), np.array([s]))  # Gamma = 1 * clip(s), e - e1 = 1
        return pid.gains[0, 0]
    assert adapted_kp(1e6) == pytest.approx(1.0 + 2.0)
    assert adapted_kp(-1e6) == pytest.approx(1.0 - 2.0)
    assert adapted_kp(np.nan) == 1.0
    assert adapted_kp(np.inf) == 1.0


def test_back_calculation_keeps_the_clipped_part_of_an_increment():
    # P only (kp = 1), lower limit 0, u(-1) = 0.1; the error dips to -0.3 and comes back to +0.3.
    # A linear P would end at 0.1 + 0.3 = 0.4.
    def final(memory_factor):
        pid = make_pid(gains=(1.0, 0.0, 0.0), gmin=(0, 0, 0), gmax=(2, 2, 2), lo=0.0, hi=1.0, u0=0.1,
                       memory_factor=memory_factor)
        outputs = [pid.step(np.array([e]), np.array([0.0]))[0] for e in (0.0, -0.3, 0.3)]
        return outputs, pid.m[0]
    # clipped memory (rho = 0): the -0.2 below the limit is lost, the way back is not: 0.6
    outputs, _ = final(None)
    assert outputs == pytest.approx([0.1, 0.0, 0.6])
    # rho = 0.9: m = 0 + 0.9 (-0.2) = -0.18 after the dip, then -0.18 + 0.6 = 0.42
    outputs, m = final([0.9])
    assert outputs == pytest.approx([0.1, 0.0, 0.42]) and m == pytest.approx(0.42)


def test_back_calculation_bounds_the_windup_of_a_long_saturation():
    pid = make_pid(gains=(0.0, 0.1, 0.0), gmin=(0, 0, 0), gmax=(1, 1, 1), lo=-1.0, hi=1.0,
                   memory_factor=[0.9])
    for _ in range(1000):  # ki e = 1 per step into the limit
        pid.step(np.array([10.0]), np.array([0.0]))
    # the memory settles at 1 + 0.9 (m + 1 - 1) -> 1 + 0.9 / 0.1 = 10, not at 1000
    assert pid.m[0] == pytest.approx(10.0)
    assert pid.step(np.array([-10.0]), np.array([0.0]))[0] == 1.0  # still remembered ...
    for _ in range(30):
        u = pid.step(np.array([-10.0]), np.array([0.0]))[0]
    assert u < 1.0  # ... for a bounded time


def test_zero_error_history_acts_on_the_initial_error_at_once():
    def first_output(zero_history):
        pid = make_pid(gains=(2.0, 0.1, 0.5), gmin=(0, 0, 0), gmax=(5, 5, 5), lo=-10.0, hi=10.0, u0=0.3,
                       zero_history=zero_history)
        return pid.step(np.array([1.0]), np.array([0.0]))[0]
    assert first_output(None) == pytest.approx(0.3 + 0.1 * 1.0)  # e(-1) = e(-2) = e(0): integral only
    # e(-1) = e(-2) = 0: 0.3 + kp (1 - 0) + ki 1 + kd (1 - 0 + 0)
    assert first_output([True]) == pytest.approx(0.3 + 2.0 + 0.1 + 0.5)


def test_reseed_restarts_the_history_from_the_next_error_without_a_kick():
    def after_jump(reseed):
        pid = make_pid(gains=(2.0, 0.5, 0.25), u0=0.3)
        pid.step(np.array([1.0]), np.array([0.0]))  # u = 0.3 + 0.5 * 1 = 0.8
        pid.step(np.array([1.0]), np.array([0.0]))  # u = 1.3
        reseed(pid)
        return pid.step(np.array([-2.0]), np.array([0.0]))[0], pid
    kicked, _ = after_jump(lambda pid: None)
    assert kicked == pytest.approx(1.3 + 2.0 * (-3.0) + 0.5 * -2.0 + 0.25 * (-2.0 - 2.0 + 1.0))
    smooth, pid = after_jump(lambda pid: pid.reseed())
    assert smooth == 1.3 + 0.5 * -2.0  # e(k-1) = e(k-2) = e(k): the integral term only
    # the restart is once: the following step has eq 32's full increment again
    assert pid.step(np.array([-1.0]), np.array([0.0]))[0] == pytest.approx(0.3 + 2.0 * 1.0 + 0.5 * -1.0 + 0.25 * 1.0)


def test_reseed_with_an_output_is_a_bumpless_transfer_of_the_named_channels_only():
    def bank():
        return AdaptiveIncrementalPID(gains=[(2.0, 0.5, 0.0)] * 2, gain_min=[(0, 0, 0)] * 2, gain_max=[(5, 5, 5)] * 2,
                                      u_min=[-1.0] * 2, u_max=[1.0] * 2, u_initial=[0.0, 0.0],
                                      laws=[MitRule([0, 1], [(1.0, 1.0, 1.0)] * 2)], memory_factor=[0.9, 0.9])
    pid, twin = bank(), bank()
    for e in (0.5, 3.0):  # channel 1 winds its memory past the upper limit
        pid.step(np.array([e, e]), np.array([0.0, 0.0]))
        twin.step(np.array([e, e]), np.array([0.0, 0.0]))
    assert pid.m[1] > 1.0
    pid.reseed([1], u=0.25)  # hand channel 1 over at 0.25: memory and output restart there
    assert pid.u[1] == pid.m[1] == 0.25 and pid.unsaturated[1]
    out = pid.step(np.array([0.1, 0.1]), np.array([0.0, 0.0]))
    assert out[1] == 0.25 + 0.5 * 0.1
    assert out[0] == twin.step(np.array([0.1, 0.1]), np.array([0.0, 0.0]))[0]  # channel 0 untouched
    pid.reseed([0], u=[7.0])  # clipped to the limit, which freezes its adaptation
    assert pid.u[0] == 1.0 and not pid.unsaturated[0]
    gains = pid.gains.copy()
    pid.step(np.array([0.1, 0.1]), np.array([1.0, 1.0]))
    assert np.array_equal(pid.gains[0], gains[0]) and not np.array_equal(pid.gains[1], gains[1])


def test_reseed_names_bad_channels_and_outputs():
    pid = make_pid()
    with pytest.raises(ValueError, match="channels"):
        pid.reseed([1])
    with pytest.raises(ValueError, match="u"):
        pid.reseed([0], u=np.nan)
