"""Compiled kernels of the wavelet network (eqs 19-21, 20, 25-31), numba, like the plant's.

An update of the 12-output network is a few hundred flops; as numpy calls on tiny arrays it
costs ~45 calls of per-call overhead, so its steps below (and the history shift) are scalar loops compiled
with numba (``cache=True``, no fastmath: IEEE-exact, reproducible). ``T`` and ``G`` are the
(12, 3L + 4M + N) parameter and gradient rows [w | a | b | c (4 x M) | d] of ``wnn.py``;
``basis`` (12, 3, L, M) holds, per output and tap, [h, -h' tau, -h'] for the gradients.
:func:`update` is a whole regular update in one call (``identifier_kernels``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import identifier_kernels as common

_jit = njit(cache=True, fastmath=False, error_model="numpy")


@_jit
def morlet(tau, omega):
    """Real Morlet mother wavelet h(tau) = cos(omega tau) exp(-tau^2 / 2) (section 4.2)."""
    return math.cos(omega * tau) * math.exp(-0.5 * tau * tau)


@_jit
def morlet_derivative(tau, omega):
    """dh/dtau = -(omega sin(omega tau) + tau cos(omega tau)) exp(-tau^2 / 2)."""
    return -(omega * math.sin(omega * tau) + tau * math.cos(omega * tau)) * math.exp(-0.5 * tau * tau)


@_jit
def predict(T, G, basis, source, fed_back, u, omega, L, M, N):
    """A-priori estimate y_hat (12,) and sensitivity (12, 4); fills G's c and d columns and basis.

    source: (1 or 12, M) wavelet arguments s(k-1..k-M); fed_back: (12, N) = v r(k-1..k-N);
    u: (4,) normalised u(k-1).
    """
    P, Q = T.shape[0], u.shape[0]
    c0, d0 = 3 * L, 3 * L + Q * M
    y_hat = np.empty(P)
    sensitivity = np.empty((P, Q))
    z = np.empty(M)
    for i in range(P):
        s = source[i] if source.shape[0] > 1 else source[0]
        for m in range(M):
            z[m] = 0.0
            for l in range(L):
                tau = (s[m] - T[i, 2 * L + l]) / T[i, L + l]  # eq 19: (s - b) / a
                h = morlet(tau, omega)
                minus_dh = -morlet_derivative(tau, omega)
                basis[i, 0, l, m] = h
                basis[i, 1, l, m] = minus_dh * tau
                basis[i, 2, l, m] = minus_dh
                z[m] += T[i, l] * h  # eq 21
        estimate = 0.0
        for q in range(Q):
            gain = 0.0
            for m in range(M):
                G[i, c0 + q * M + m] = z[m] * u[q]  # d y_hat / d c_iqm
                gain += T[i, c0 + q * M + m] * z[m]
            sensitivity[i, q] = gain  # d y_hat_i / d u_q
            estimate += gain * u[q]
        for j in range(N):
            G[i, d0 + j] = fed_back[i, j]  # d y_hat / d d_ij
            estimate += T[i, d0 + j] * fed_back[i, j]
        y_hat[i] = estimate  # eq 20
    return y_hat, sensitivity


@_jit
def wavelet_gradients(T, G, basis, u, L, M):
    """Fill G's w, a, b columns: sum_m beta_im [h, w/a (-h' tau), w/a (-h')], beta = sum_q c u."""
    P, Q = T.shape[0], u.shape[0]
    c0 = 3 * L
    beta = np.empty(M)
    for i in range(P):
        for m in range(M):
            beta[m] = 0.0
            for q in range(Q):
                beta[m] += T[i, c0 + q * M + m] * u[q]
        for l in range(L):
            w_over_a = T[i, l] / T[i, L + l]
            g_w = g_a = g_b = 0.0
            for m in range(M):
                g_w += beta[m] * basis[i, 0, l, m]
                g_a += beta[m] * basis[i, 1, l, m]
                g_b += beta[m] * basis[i, 2, l, m]
            G[i, l] = g_w
            G[i, L + l] = w_over_a * g_a
            G[i, 2 * L + l] = w_over_a * g_b


@_jit
def lms_step(T, G, rates, error, factor, normalized, epsilon, stability_limit, max_step, a_min, L):
    """theta += factor mu e dy/dtheta (eqs 26-31), per output; optional NLMS, stability bound
    (step scaled down where sum_r mu_r g_r^2 > stability_limit) and step bound; a >= a_min."""
    P, R = T.shape
    for i in range(P):
        scale = factor * error[i]
        if normalized:
            norm = epsilon
            for r in range(R):
                norm += G[i, r] * G[i, r]
            scale /= norm
        if stability_limit > 0.0:
            number = 0.0  # the effective mu |g|^2 of this step: plain LMS is stable below 2
            for r in range(R):
                number += rates[r] * G[i, r] * G[i, r]
            number *= factor / norm if normalized else factor
            if number > stability_limit:
                scale *= stability_limit / number
        for r in range(R):
            step = rates[r] * G[i, r] * scale
            if max_step > 0.0:
                step = min(max(step, -max_step), max_step)
            T[i, r] += step
        for l in range(L):
            T[i, L + l] = max(T[i, L + l], a_min)


@_jit
def learn(T, G, basis, u_n, L, M, rates, error_n, e_filtered, error_filter_alpha, k, dt, rate_ramp_s,
          rate_ramp_start, normalized, epsilon, stability_limit, max_step, a_min, decay, theta, theta0):
    """One LMS learning step of update k from the prediction's error ``error_n`` (12,): the
    remedies' error filter (e_filtered <- alpha e_filtered + (1 - alpha) error_n, learnt
    instead of error_n), :func:`wavelet_gradients` at u_n, the rate ramp (the rates' factor
    from rate_ramp_start to 1 over rate_ramp_s seconds), :func:`lms_step` (eqs 26-31), then
    the decay of theta (the parameters that T views) towards theta0."""
    learnt_error = error_n
    if error_filter_alpha > 0.0:
        for i in range(e_filtered.shape[0]):
            e_filtered[i] = error_filter_alpha * e_filtered[i] + (1.0 - error_filter_alpha) * error_n[i]
        learnt_error = e_filtered
    wavelet_gradients(T, G, basis, u_n, L, M)
    factor = 1.0
    if rate_ramp_s > 0.0:
        progress = min(1.0, k * dt / rate_ramp_s)
        factor = rate_ramp_start + (1.0 - rate_ramp_start) * progress
    lms_step(T, G, rates, learnt_error, factor, normalized, epsilon, stability_limit, max_step, a_min, L)
    if decay > 0.0:
        for i in range(theta.shape[0]):
            theta[i] -= decay * (theta[i] - theta0[i])


@_jit
def advance(source, fed_back, last_y_n, y_n, fed_back_output, persistent_signal, time_lags, t):
    """Shift the histories by one step, in place: the time argument s(k-m) = t + time_lags
    (``time_lags`` empty: the regressor argument, s shifted with the newest y_n), the fed-back
    v r(k-j) shifted with v * ``fed_back_output``; last_y_n = y_n."""
    P, M = source.shape[0], source.shape[1]
    if time_lags.shape[0] > 0:
        for m in range(M):
            source[0, m] = time_lags[m] + t
    else:
        for i in range(P):
            for m in range(M - 1, 0, -1):
                source[i, m] = source[i, m - 1]
            source[i, 0] = y_n[i]
    for i in range(fed_back.shape[0]):
        for j in range(fed_back.shape[1] - 1, 0, -1):
            fed_back[i, j] = fed_back[i, j - 1]
        fed_back[i, 0] = persistent_signal * fed_back_output[i]
        last_y_n[i] = y_n[i]


@_jit
def update(u, y, snapshot, k, u0, y0, y_prev, dy0, increments, u_scale, y_scale, u_n, y_n, origin, work, error_n,
           max_output, max_error, max_output_sq, max_error_sq, rejected, theta, max_param_sq, good_theta,
           sensitivity_scale, T, G, basis, source, fed_back, omega, L, M, N, rates, e_filtered, error_filter_alpha,
           rate_ramp_s, rate_ramp_start, dt, normalized, epsilon, stability_limit, max_step, a_min, decay, theta0,
           last_y_n, persistent_signal, time_lags, feedback_estimate, y_hat, error, sensitivity):
    """One regular update k -> k + 1 (``identifier_kernels``: prepare, :func:`predict`, the
    guard's test, :func:`learn`, :func:`advance`, finish) into y_hat (12,), error (12,) and sensitivity (12, 4); returns its status
    (``identifier_kernels.IRREGULAR`` or the status bits). ``feedback_estimate``: the fed-back
    output is the estimate (else the measurement)."""
    if not common.prepare(u, y, u0, y0, y_prev, dy0, increments, u_scale, y_scale, u_n, y_n, origin, work):
        return common.IRREGULAR
    y_hat_n, sensitivity_n = predict(T, G, basis, source, fed_back, u_n, omega, L, M, N)
    if common.rejected_outputs(y_n, y_hat_n, error_n, y, y_prev, y_scale, max_output, max_error, max_output_sq,
                               max_error_sq, rejected):
        return common.IRREGULAR
    learn(T, G, basis, u_n, L, M, rates, error_n, e_filtered, error_filter_alpha, k, dt, rate_ramp_s,
          rate_ramp_start, normalized, epsilon, stability_limit, max_step, a_min, decay, theta, theta0)
    advance(source, fed_back, last_y_n, y_n, y_hat_n if feedback_estimate else y_n, persistent_signal, time_lags,
            (k + 1) * dt)
    return common.finish(theta, max_param_sq, good_theta, snapshot, y, y_prev, origin, y_scale, y_hat_n,
                         sensitivity_n, sensitivity_scale, y_hat, error, sensitivity, work)
