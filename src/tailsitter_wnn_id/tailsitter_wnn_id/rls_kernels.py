"""Compiled kernels of the RLS identifier (``rls.py``), numba, like the wavelet network's.

One update of the 33-regressor ARX model is a 33 x 33 covariance update; as numpy calls on
small arrays it cost about twenty calls of per-call overhead, so the three steps below are
compiled (``cache=True``, no fastmath: IEEE-exact, reproducible). They work in place on the
identifier's preallocated arrays and allocate nothing. The matrix-vector products go through
``np.dot`` (the same BLAS routines numpy's ``@`` calls) and the trace is summed in numpy's
pairwise order, so the results are bit-identical to the numpy formulas of the docstring of
``rls.py``. :func:`update` is a whole regular update in one call (``identifier_kernels``).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from . import identifier_kernels as common

_jit = njit(cache=True, fastmath=False, error_model="numpy")


@_jit
def predict(phi, Theta, u_n, n_y, y_hat, sensitivity):
    """Put u(k-1) into phi; y_hat = Theta^T phi (12,) and sensitivity = the u(k-1) block of
    Theta, transposed (12, 4), written into the given arrays."""
    n_in = u_n.shape[0]
    for q in range(n_in):
        phi[n_y + q] = u_n[q]
    np.dot(phi, Theta, y_hat)
    for i in range(Theta.shape[1]):
        for q in range(n_in):
            sensitivity[i, q] = Theta[n_y + q, i]


@_jit
def learn(P, Theta, phi, error, forgetting, max_trace, P_phi):
    """K = P phi / (lambda + phi^T P phi); Theta += K e^T; P = (P - K phi^T P) / lambda; then
    P scaled down to trace max_trace if above it. ``P_phi`` (n_phi,) is a work array."""
    n = phi.shape[0]
    np.dot(P, phi, P_phi)
    denominator = forgetting + np.dot(phi, P_phi)
    for i in range(n):
        gain = P_phi[i] / denominator
        for j in range(error.shape[0]):
            Theta[i, j] += gain * error[j]
        for j in range(n):
            P[i, j] = (P[i, j] - gain * P_phi[j]) / forgetting
    trace = _trace(P)
    if trace > max_trace:
        factor = max_trace / trace
        for i in range(n):
            for j in range(n):
                P[i, j] *= factor


@_jit
def advance(phi, y_n, n_y, n_in):
    """Shift the regressor's lags by one step: y(k) becomes y(k-1), u(k-1) becomes u(k-2)."""
    n_out = y_n.shape[0]
    for j in range(n_y - 1, n_out - 1, -1):
        phi[j] = phi[j - n_out]
    for j in range(n_out):
        phi[j] = y_n[j]
    for j in range(phi.shape[0] - 2, n_y + n_in - 1, -1):
        phi[j] = phi[j - n_in]


@_jit
def update(u, y, snapshot, u0, y0, y_prev, dy0, increments, u_scale, y_scale, u_n, y_n, origin, work, error_n,
           max_output, max_error, max_output_sq, max_error_sq, rejected, theta, max_param_sq, good_theta,
           sensitivity_scale, phi, Theta, P, n_y, forgetting, max_trace, P_phi, y_hat_n, sensitivity_n,
           y_hat, error, sensitivity):
    """One regular update (``identifier_kernels``: prepare, :func:`predict`, the guard's test,
    :func:`learn`, :func:`advance`, finish) into y_hat (12,), error (12,) and sensitivity
    (12, 4); returns its status (``identifier_kernels.IRREGULAR`` or the status bits)."""
    if not common.prepare(u, y, u0, y0, y_prev, dy0, increments, u_scale, y_scale, u_n, y_n, origin, work):
        return common.IRREGULAR
    predict(phi, Theta, u_n, n_y, y_hat_n, sensitivity_n)
    if common.rejected_outputs(y_n, y_hat_n, error_n, y, y_prev, y_scale, max_output, max_error, max_output_sq,
                               max_error_sq, rejected):
        return common.IRREGULAR
    learn(P, Theta, phi, error_n, forgetting, max_trace, P_phi)
    advance(phi, y_n, n_y, u_n.shape[0])
    return common.finish(theta, max_param_sq, good_theta, snapshot, y, y_prev, origin, y_scale, y_hat_n,
                         sensitivity_n, sensitivity_scale, y_hat, error, sensitivity, work)


@_jit
def _trace(A):
    """sum_i A_ii, summed in the order of numpy's (pairwise) ``np.trace``."""
    return _pairwise_diagonal(A, 0, A.shape[0])


# typed ahead: numba's cache cannot reload a recursive function whose types it inferred
@njit("float64(float64[:, ::1], int64, int64)", cache=True, fastmath=False, error_model="numpy")
def _pairwise_diagonal(A, start, n):
    """numpy's pairwise sum of A_ii, i = start .. start + n - 1: below 8 terms in order, up to
    128 in eight running sums, above that the two halves separately."""
    if n < 8:
        total = 0.0
        for i in range(start, start + n):
            total += A[i, i]
        return total
    if n > 128:
        half = n // 2
        half -= half % 8
        return _pairwise_diagonal(A, start, half) + _pairwise_diagonal(A, start + half, n - half)
    a = A[start:, start:]
    r0, r1, r2, r3, r4, r5, r6, r7 = a[0, 0], a[1, 1], a[2, 2], a[3, 3], a[4, 4], a[5, 5], a[6, 6], a[7, 7]
    i = 8
    while i < n - n % 8:
        r0 += a[i, i]
        r1 += a[i + 1, i + 1]
        r2 += a[i + 2, i + 2]
        r3 += a[i + 3, i + 3]
        r4 += a[i + 4, i + 4]
        r5 += a[i + 5, i + 5]
        r6 += a[i + 6, i + 6]
        r7 += a[i + 7, i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += a[i, i]
        i += 1
    return total
