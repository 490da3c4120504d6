"""Round 2 of the identifiers: angle wrapping, the LMS stability bound, runaway estimates, ramps."""
import numpy as np
import pytest

from tailsitter_wnn_id.evaluation import PAPER_TABLE7, rms_after_warmup
from tailsitter_wnn_id.factory import make_identifier
from tailsitter_wnn_id.identifier import wrap_to_pi

PHI, PSI, PN = 9, 11, 0
DT = 0.01


def _fly(ident, ys, us=None):
    """Feed (u, y) samples; return the errors (K, 12)."""
    us = np.full((len(ys), 4), 0.5) if us is None else us
    return np.array([ident.update(u, y).error for u, y in zip(us, ys)])


def test_wrap_to_pi_is_half_open():
    np.testing.assert_allclose(wrap_to_pi([np.pi, -np.pi, 3 * np.pi, 0.1 - 2 * np.pi]), [np.pi, np.pi, np.pi, 0.1])


def _wrapping_yaw(steps=600):
    """psi = pi + 0.3 sin(2 t): heading south, measured wrapped to (-pi, pi] as the sim does."""
    t = np.arange(steps) * DT
    ys = np.zeros((steps, 12))
    ys[:, PSI] = wrap_to_pi(np.pi + 0.3 * np.sin(2.0 * t))
    return t, ys


@pytest.mark.parametrize("name", ["wnn", "wnn_sp", "rls"])
def test_identifiers_see_continuous_angles(name):
    """Fed the wrapped measurement, an identifier does exactly what it does on the continuous
    angle: the 2 pi jumps never reach the model."""
    t, ys = _wrapping_yaw()
    continuous = ys.copy()
    continuous[:, PSI] = np.pi + 0.3 * np.sin(2.0 * t)
    assert np.abs(np.diff(ys[:, PSI])).max() > 6.0  # the measurement jumps by 2 pi
    us = 0.5 + 0.02 * np.sin(np.outer(t, [3.0, 5.0, 7.0, 11.0]))
    wrapped, smooth = make_identifier(name, None, seed=0), make_identifier(name, None, seed=0)
    for u, y, y_c in zip(us, ys, continuous):
        out, ref = wrapped.update(u, y), smooth.update(u, y_c)
        np.testing.assert_allclose(out.error, ref.error, atol=1e-9)
        np.testing.assert_allclose(out.y_hat, ref.y_hat, atol=1e-9)
        assert -np.pi < out.y_hat[PSI] <= np.pi
    assert wrapped.counters == smooth.counters


def test_identification_rms_wraps_angle_errors():
    """The metric of bringup's metrics.json and of the module command: a 2 pi offset is no error."""
    from tailsitter_bringup.flight.metrics import FlightRecord, identification_rms
    from tailsitter_sim.frames import x13_from_state12

    t, ys = _wrapping_yaw(300)
    y_hat = ys.copy()
    y_hat[:, PSI] += np.where(np.arange(300) % 2, 2 * np.pi, -2 * np.pi) + 0.01
    assert rms_after_warmup(t, ys, y_hat, 0.0)["psi"] == pytest.approx(0.01)
    x13 = np.array([x13_from_state12(y) for y in ys])
    rec = FlightRecord(t=t, x_meas=x13, estimates={"wnn": y_hat})
    assert identification_rms(rec, 0.0)["wnn"]["psi"] == pytest.approx(0.01, rel=1e-6)


def test_one_copy_of_table7():
    from tailsitter_bringup.flight import metrics

    assert metrics.PAPER_TABLE7 is PAPER_TABLE7 and PAPER_TABLE7["identification"]["phi"] == 0.226


@pytest.fixture(scope="module")
def hover_samples():
    """(u(k-1), y(k)) of the 20 s take-off phase (on the tail, theta = 90 deg, where phi and
    psi swing by up to pi), flown in process with rls driving."""
    from tailsitter_bringup.flight.config import load_phase
    from tailsitter_bringup.flight.runner import fly
    from tailsitter_sim.frames import state12_from_x13

    cfg = load_phase("takeoff", overrides={"identifiers": {"drive": "rls", "run": {"rls": {}}}})
    rec = fly(cfg, seed=0)
    us = np.vstack([rec.commands[:1], rec.commands[:-1]])  # u(-1) = the initial command = u(0) here
    return us, np.array([state12_from_x13(x) for x in rec.x_meas])


@pytest.mark.parametrize("limit", [0.0, 1.0])
def test_lms_stability_bound_stops_the_guard_firing_in_hover(hover_samples, limit):
    """Plain LMS (limit 0) on the hover's large normalised phi/psi: mu |g|^2 >> 2, unstable,
    the guard fires on a fifth of the updates or more (390 of 2000 on the shipped take-off,
    972 before its elevator wind trim); bounded at 1 it never needs to."""
    us, ys = hover_samples
    ident = make_identifier("wnn", {"remedies": {"stability_limit": limit}}, seed=0)
    _fly(ident, ys, us)
    if limit == 0.0:
        assert ident.counters["guard_trips"] > len(ys) // 10
    else:
        assert ident.counters["guard_trips"] <= 2


def test_guard_catches_a_runaway_estimate():
    """An unstable feedback tap makes y_hat grow geometrically with small parameters: the
    a-priori error bound (not the parameter bound) trips and the estimate comes back."""
    ident = make_identifier("wnn", {"mu_w": 0, "mu_a": 0, "mu_b": 0, "mu_c": 0, "mu_d": 0}, seed=0)
    ys = np.zeros((400, 12))
    ident.update(np.full(4, 0.5), ys[0])
    ident._fed_back[3] = 0.5  # u: 0.5 m/s off, then amplified by d = 1.2 each step
    ident.d[3] = [1.2, 0.0]
    errors = _fly(ident, ys[1:])
    scale = ident.config.scaling.output_scale[3]
    assert ident.counters["guard_trips"] >= 1
    assert np.abs(errors[:, 3]).max() <= (ident.config.guard.max_error + 1e-9) * scale * 1.2
    assert np.abs(ident.theta).max() < ident.config.guard.max_param


@pytest.mark.parametrize("increments, bound", [(("pn", "pe", "pd"), 0.01), ((), None)])
def test_position_ramp_is_identified_through_increments(increments, bound):
    """pn grows as a 7.2 m/s ramp (cruise): with increments the paper network follows it to a
    centimetre; identifying pn itself relative to the first sample it runs away."""
    steps = 3000
    ys = np.zeros((steps, 12))
    ys[:, PN] = 7.2 * DT * np.arange(steps)
    ys[:, 3] = 7.2
    ident = make_identifier("wnn", {"increment_outputs": increments}, seed=0)
    errors = _fly(ident, ys)
    late = np.sqrt(np.mean(errors[1000:, PN] ** 2))
    if bound is not None:
        assert late < bound and ident.counters["guard_trips"] == 0
    else:
        assert late > 1.0


def test_increment_outputs_are_validated():
    with pytest.raises(ValueError, match="increment_outputs"):
        make_identifier("wnn", {"increment_outputs": ["north"]}, seed=0)
