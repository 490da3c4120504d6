"""Compiled per-step arithmetic that every identifier shares (``identifier.py``), numba.

The screening, scaling, guard tests and output of one update were about twenty numpy calls
on arrays of 3 to 12 elements; the kernels below do each in one call: the regular case
(finite inputs, no angle turned by pi, parameters inside the guard's bound, angles needing
no wrapping) and the guard's per-output test, and they tell ``OnlineIdentifier.update``
when a rare, numpy-written branch is needed (screening, unwrapping, a trip, wrapping). No fastmath
(IEEE-exact); every dot product of a fast test goes through ``np.dot`` (the BLAS routine
numpy's ``@`` calls), so the tests decide exactly as the numpy expressions did.

:func:`prepare` and :func:`finish` are the parts of a regular update before and after the
model: each model's ``update`` kernel (``rls_kernels``, ``wnn_kernels``) is prepare, the
model's predict, the guard's test, the model's learn and advance, finish, in one compiled call
(a call costs about 0.05 us plus 0.06 us per array argument, so the update's eight to ten
calls cost more than their arithmetic). Its status: :data:`IRREGULAR` (inputs to screen or
unwrap, or an output the guard rejects: nothing is kept, ``OnlineIdentifier`` runs the
stepwise update), else the bits :data:`OUT_OF_BOUND` and :data:`WRAP`. numba keys a cache
file by the caller's file only: after editing a kernel here, delete the
``__pycache__/*.nbi`` of ``rls_kernels`` and ``wnn_kernels``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

_jit = njit(cache=True, fastmath=False, error_model="numpy")

IRREGULAR = -1  # status of an update kernel: the stepwise update is needed (nothing kept)
OUT_OF_BOUND = 1  # status bit: the parameters left the guard's norm bound (the caller trips)
WRAP = 2  # status bit: an angle of y_hat or of the error needs wrapping (the caller wraps)

_PI_SQUARED = math.pi**2
_ANGLE0 = 9  # phi theta psi are y12[9:12] (identifier.ANGLES)


@_jit
def _angles_within_pi(values, work):
    """sum of the squared angles values[9:12] < pi^2 (so every |angle| < pi); ``work`` (3,)."""
    for i in range(3):
        work[i] = values[_ANGLE0 + i]
    return np.dot(work, work) < _PI_SQUARED


@_jit
def regular_inputs(u, y, y_prev, work):
    """True when u (4,) and y (12,) are finite and no angle of y turned by pi or more since
    y_prev (so y needs no unwrapping); ``work`` (3,) is a work array."""
    for i in range(u.shape[0]):
        if not np.isfinite(u[i]):
            return False
    for i in range(y.shape[0]):
        if not np.isfinite(y[i]):
            return False
    for i in range(3):
        work[i] = y[_ANGLE0 + i] - y_prev[_ANGLE0 + i]
    return np.dot(work, work) < _PI_SQUARED


@_jit
def normalise(u, y, u0, y0, y_prev, dy0, increments, u_scale, y_scale, u_n, y_n, origin):
    """origin = y_prev + dy0 on the ``increments`` (12,) bool outputs, y0 on the others;
    u_n = (u - u0) / u_scale and y_n = (y - origin) / y_scale; all into the given arrays."""
    for i in range(u.shape[0]):
        u_n[i] = (u[i] - u0[i]) / u_scale[i]
    for i in range(y.shape[0]):
        origin[i] = y_prev[i] + dy0[i] if increments[i] else y0[i]
        y_n[i] = (y[i] - origin[i]) / y_scale[i]


@_jit
def rejected_outputs(y_n, y_hat_n, error_n, y, y_prev, y_scale, max_output, max_error, max_output_sq, max_error_sq,
                     rejected):
    """error_n = y_n - y_hat_n (into error_n), and the number of outputs i the guard rejects,
    marked in ``rejected`` (12,) bool: a runaway estimate (|y_hat_n_i| > max_output) or one
    further from the measurement than max_error plus the measurement's own step since y_prev
    (|error_n_i| > max_error + |y_i - y_prev_i| / y_scale_i: a jump is no runaway); NaN is
    rejected. First the fast test (|y_hat_n|^2 <= max_output_sq and |error_n|^2 <=
    max_error_sq: nothing rejected, ``rejected`` left as it was)."""
    for i in range(y_n.shape[0]):
        error_n[i] = y_n[i] - y_hat_n[i]
    if np.dot(y_hat_n, y_hat_n) <= max_output_sq and np.dot(error_n, error_n) <= max_error_sq:
        return 0
    count = 0
    for i in range(y_n.shape[0]):
        allowed = max_error + abs(y[i] - y_prev[i]) / y_scale[i]
        rejected[i] = not (abs(y_hat_n[i]) <= max_output and abs(error_n[i]) <= allowed)
        count += rejected[i]
    return count


@_jit
def norm_within(theta, max_sq):
    """theta @ theta <= max_sq (False for NaN)."""
    return np.dot(theta, theta) <= max_sq


@_jit
def physical_output(origin, y_scale, y_hat_n, y, sensitivity_n, sensitivity_scale, y_hat, error, sensitivity,
                    work):
    """y_hat = origin + y_scale y_hat_n, error = y - y_hat and sensitivity = sensitivity_n *
    sensitivity_scale, into the given arrays (the caller's new ones: they are the update's
    result; filled here, not made here, because numba's boxing of a new array costs more than
    numpy's making it); True when the angles of y_hat and of error are all within (-pi, pi)
    already (no wrapping needed)."""
    n, q = sensitivity_n.shape
    for i in range(n):
        y_hat[i] = origin[i] + y_scale[i] * y_hat_n[i]
        error[i] = y[i] - y_hat[i]
        for j in range(q):
            sensitivity[i, j] = sensitivity_n[i, j] * sensitivity_scale[i, j]
    return _angles_within_pi(y_hat, work) and _angles_within_pi(error, work)


@_jit
def prepare(u, y, u0, y0, y_prev, dy0, increments, u_scale, y_scale, u_n, y_n, origin, work):
    """:func:`regular_inputs`, then :func:`normalise` into u_n, y_n and origin; False (nothing
    normalised) when the inputs are not regular."""
    if not regular_inputs(u, y, y_prev, work):
        return False
    normalise(u, y, u0, y0, y_prev, dy0, increments, u_scale, y_scale, u_n, y_n, origin)
    return True


@_jit
def finish(theta, max_param_sq, good_theta, snapshot, y, y_prev, origin, y_scale, y_hat_n, sensitivity_n,
           sensitivity_scale, y_hat, error, sensitivity, work):
    """After the model learnt: the parameter-norm test (within it and ``snapshot``: theta copied
    into good_theta), y_prev = y, :func:`physical_output`; returns the status bits
    :data:`OUT_OF_BOUND` and :data:`WRAP` (0: nothing left to do)."""
    status = 0
    if not norm_within(theta, max_param_sq):
        status |= OUT_OF_BOUND
    elif snapshot:
        for i in range(theta.shape[0]):
            good_theta[i] = theta[i]
    for i in range(y.shape[0]):
        y_prev[i] = y[i]
    if not physical_output(origin, y_scale, y_hat_n, y, sensitivity_n, sensitivity_scale, y_hat, error, sensitivity,
                           work):
        status |= WRAP
    return status
