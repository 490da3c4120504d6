"""Analytic gradients and sensitivities against central finite differences."""
import copy

import numpy as np
import pytest

from tailsitter_wnn_id.config import WNNConfig
from tailsitter_wnn_id.factory import make_identifier
from tailsitter_wnn_id.wnn_kernels import morlet, morlet_derivative
from tailsitter_wnn_id.wnn import WNNIdentifier


def _warmed_up(identifier, steps=40, seed=1):
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        identifier.update(0.5 + 0.05 * rng.standard_normal(4), 0.3 * rng.standard_normal(12))
    return identifier


def test_morlet_derivative_matches_finite_difference():
    eps = 1e-6
    for tau in np.linspace(-4.0, 4.0, 81):
        fd = (morlet(tau + eps, 5.0) - morlet(tau - eps, 5.0)) / (2 * eps)
        assert morlet_derivative(tau, 5.0) == pytest.approx(fd, abs=1e-8)
    assert morlet(0.0, 5.0) == 1.0 and morlet(1.0, 5.0) == pytest.approx(np.cos(5.0) * np.exp(-0.5))


@pytest.mark.parametrize("variant", [{}, {"wavelet_argument": "regressor", "feedback": "measured", "b_init": (-1.0, 1.0)}])
def test_every_parameter_gradient_matches_finite_differences(variant):
    """The full Jacobian d y_hat / d theta (all 12 outputs x all parameters) of eq 20."""
    ident = _warmed_up(WNNIdentifier(WNNConfig(a_init=(0.3, 1.0), **variant), seed=3))
    u_n = np.array([0.7, -0.4, 0.2, 1.1])
    ident._predict(u_n)
    grads = ident.gradients()
    analytic = np.zeros((12, ident.theta.size))
    analytic[ident._owner, np.arange(ident.theta.size)] = ident._grad
    numeric = np.empty_like(analytic)
    eps = 1e-6
    for j in range(ident.theta.size):
        saved = ident.theta[j]
        ident.theta[j] = saved + eps
        plus = ident._predict(u_n)[0]
        ident.theta[j] = saved - eps
        minus = ident._predict(u_n)[0]
        ident.theta[j] = saved
        numeric[:, j] = (plus - minus) / (2 * eps)
    assert set(grads) >= {"w", "a", "b", "c", "d"}
    assert np.abs(analytic).max() > 1e-3  # the check is not vacuous
    np.testing.assert_allclose(analytic, numeric, rtol=1e-5, atol=1e-8)


@pytest.mark.parametrize("name", ["wnn", "wnn_sp", "rls"])
def test_sensitivity_is_the_derivative_of_the_estimate(name):
    """IdentifierOutput.sensitivity[i, q] = d y_hat_i / d u_q in physical units."""
    ident = _warmed_up(make_identifier(name, {"a_init": (0.3, 1.0)} if name != "rls" else None, seed=2))
    u, y = np.array([0.51, 0.02, 0.48, -0.01]), 0.3 * np.ones(12)
    sensitivity = copy.deepcopy(ident).update(u, y).sensitivity
    assert np.abs(sensitivity).max() > 1e-6
    eps = 1e-6
    for q in range(4):
        du = np.zeros(4)
        du[q] = eps
        plus = copy.deepcopy(ident).update(u + du, y).y_hat
        minus = copy.deepcopy(ident).update(u - du, y).y_hat
        np.testing.assert_allclose(sensitivity[:, q], (plus - minus) / (2 * eps), rtol=1e-5, atol=1e-7)
