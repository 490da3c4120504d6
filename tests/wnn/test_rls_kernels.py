"""The compiled RLS update gives the numbers of its numpy formulas (rls.py) bit for bit."""
import numpy as np
import pytest

from tailsitter_wnn_id import rls_kernels
from tailsitter_wnn_id.config import RLSConfig
from tailsitter_wnn_id.rls import RLSIdentifier


def _numpy_update(P, Theta, phi, u_n, y_n, n_y, forgetting, max_trace):
    """The formulas of rls.py's docstring, one numpy call each: predict, learn, shift the lags."""
    phi[n_y:n_y + 4] = u_n
    y_hat = phi @ Theta
    sensitivity = Theta[n_y:n_y + 4].T.copy()
    P_phi = P @ phi
    gain = P_phi / (forgetting + phi @ P_phi)
    Theta += np.outer(gain, y_n - y_hat)
    P -= np.outer(gain, P_phi)
    P /= forgetting
    trace = np.trace(P)
    if trace > max_trace:
        P *= max_trace / trace
    phi[12:n_y] = phi[:n_y - 12]
    phi[:12] = y_n
    phi[n_y + 4:-1] = phi[n_y:-5]
    return y_hat, sensitivity


@pytest.mark.parametrize("lags", [(2, 2), (1, 3), (11, 1)])  # n_phi 33, 25 and 137 (> 128: numpy's trace splits)
def test_kernels_equal_the_numpy_formulas(lags):
    ident = RLSIdentifier(RLSConfig(output_lags=lags[0], input_lags=lags[1], p0=1.0, max_trace=1e4,
                                    guard={"max_param": 1e4}))
    n_y, n_phi = ident._n_y, ident._n_phi
    rng = np.random.default_rng(4)
    P, Theta, phi = ident.P, ident.Theta, ident._phi
    phi[:-1] = 1e-3 * rng.standard_normal(n_phi - 1)
    ref_P, ref_Theta, ref_phi = P.copy(), Theta.copy(), phi.copy()
    clipped = 0
    for k in range(400):
        # weak excitation and fast forgetting first: the covariance grows to the trace bound;
        # then strong excitation shrinks it below
        scale, forgetting = (1e-3, 0.9) if k < 200 else (1.0, 0.999)
        u_n, y_n = scale * rng.standard_normal(4), scale * rng.standard_normal(12)
        y_hat, sensitivity = ident._predict(u_n)
        ref_y_hat, ref_sensitivity = _numpy_update(ref_P, ref_Theta, ref_phi, u_n, y_n, n_y, forgetting, 1e4)
        assert np.array_equal(y_hat, ref_y_hat) and np.array_equal(sensitivity, ref_sensitivity)
        rls_kernels.learn(P, Theta, phi, y_n - y_hat, forgetting, 1e4, ident._P_phi)
        clipped += bool(np.trace(ref_P) == pytest.approx(1e4, rel=1e-12))
        ident._advance(u_n, y_n, y_hat)
        assert np.array_equal(P, ref_P) and np.array_equal(Theta, ref_Theta) and np.array_equal(phi, ref_phi)
    assert 0 < clipped < 400  # both branches of the trace bound were taken
