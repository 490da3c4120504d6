"""The paper's remedies (sections 5, 6) as options: each changes the update as documented."""
import copy

import numpy as np
import pytest

from tailsitter_wnn_id.factory import make_identifier

BASE = {"mu_w": 0.3, "mu_a": 0.05, "mu_b": 0.05, "mu_c": 0.3, "mu_d": 0.3, "a_init": (0.3, 1.0)}


def _first_step(remedies, theta_offset=0.0):
    """Parameter change of one learning update (after a start sample) with these remedies."""
    ident = make_identifier("wnn", {**BASE, "remedies": remedies}, seed=1)
    ident.update(np.full(4, 0.5), np.zeros(12))
    ident.theta += theta_offset
    before = ident.theta.copy()
    ident.update(np.array([0.55, 0.45, 0.52, 0.5]), np.linspace(-0.3, 0.3, 12))
    return ident.theta - before, ident


def test_error_filter_and_rate_ramp_scale_the_first_step():
    plain, _ = _first_step({})
    filtered, _ = _first_step({"error_filter_alpha": 0.8})
    ramped, _ = _first_step({"rate_ramp_s": 2.0, "rate_ramp_start": 0.1})
    assert np.abs(plain).max() > 1e-4
    # the a-floor projection is inactive here, so the steps are exactly proportional
    np.testing.assert_allclose(filtered, 0.2 * plain, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(ramped, (0.1 + 0.9 * 0.01 / 2.0) * plain, rtol=1e-9, atol=1e-15)


def test_max_step_bounds_every_parameter_change():
    plain, _ = _first_step({})
    bounded, _ = _first_step({"max_step": 1e-4})
    assert np.abs(plain).max() > 1e-4
    assert np.abs(bounded).max() <= 1e-4 + 1e-15


def test_decay_pulls_towards_the_initial_parameters():
    ident = make_identifier("wnn", {**BASE, "mu_w": 0, "mu_a": 0, "mu_b": 0, "mu_c": 0, "mu_d": 0,
                                    "remedies": {"decay": 0.1}}, seed=1)
    ident.update(np.full(4, 0.5), np.zeros(12))
    ident.theta += 0.01
    ident.update(np.full(4, 0.5), np.zeros(12))
    np.testing.assert_allclose(ident.theta - ident._theta0, 0.009, rtol=1e-9)


def test_normalized_lms_bounds_the_step_by_the_rate():
    ident = make_identifier("wnn", {**BASE, "remedies": {"normalized": True}}, seed=1)
    ident.update(np.full(4, 0.5), np.zeros(12))
    before = ident.theta.copy()
    y = np.full(12, 1e3)  # an error of 1e3 normalised units in every output (wnn default scaling)
    out = ident.update(np.array([0.55, 0.45, 0.52, 0.5]), y * np.asarray(ident._y_scale))
    change = (ident.theta - before).reshape(12, -1)
    # |step_i| = mu |e_i| |g_i| / (epsilon + |g_i|^2) <= mu |e_i| / (2 sqrt(epsilon))
    bound = 0.3 * 1e3 / (2.0 * np.sqrt(ident.config.remedies.epsilon))
    assert np.all(np.linalg.norm(change, axis=1) <= bound * (1 + 1e-12))
    assert np.all(np.isfinite(out.y_hat))


def test_deepcopy_continues_identically():
    ident = make_identifier("wnn", BASE, seed=1)
    ident.update(np.full(4, 0.5), np.zeros(12))
    twin = copy.deepcopy(ident)
    for k in range(5):
        u, y = np.full(4, 0.5 + 0.01 * k), np.full(12, 0.02 * k)
        np.testing.assert_array_equal(ident.update(u, y).y_hat, twin.update(u, y).y_hat)
    np.testing.assert_array_equal(ident.theta, twin.theta)
