"""State-vector layout, frames and quaternion helpers shared by every package.

Conventions (docs/architecture.md, "State, frames and units"):

- World frame NED, body frame FRD, SI units, radians.
- ``x13 = [pn pe pd u v w e0 e1 e2 e3 p q r]``: position NED (m), body velocity (m/s), unit
  quaternion ``e`` scalar-first rotating body FRD vectors into NED (Beard & McLain's ``e``),
  body rates (rad/s). This is what the plant integrates.
- ``y12 = [pn pe pd u v w p q r phi theta psi]``: the paper's output vector, ZYX Euler angles.
- ``delta = [delta_a delta_e delta_t delta_r]``: surfaces in rad, throttle 0..1.

All functions take numpy float arrays (or sequences) and return arrays, except
``quaternion_tuple_from_euler`` and ``quaternion_multiply``, which return tuples of floats
because the controller's scalar fast path (``tailsitter_awpid.attitude``) uses them; none
imports ROS. The quaternion-to-Euler conversion runs compiled (``jit.exact_jit``) with the
same results as CPython's math on floats. The attitude error the controller and the metrics
use is ``tailsitter_awpid.attitude.attitude_error``.
"""
from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

from .jit import exact_jit

STATE_NAMES = ("pn", "pe", "pd", "u", "v", "w", "p", "q", "r", "phi", "theta", "psi")
X13_NAMES = ("pn", "pe", "pd", "u", "v", "w", "e0", "e1", "e2", "e3", "p", "q", "r")
INPUT_NAMES = ("delta_a", "delta_e", "delta_t", "delta_r")
GAIN_NAMES = ("kp", "ki", "kd")  # the incremental PID's gains of each input channel (eq 32)

_X13_LABEL = "x13 " + " ".join(X13_NAMES)  # names of the vectors in errors
_Y12_LABEL = "y12 " + " ".join(STATE_NAMES)

# index slices into x13
POSITION = slice(0, 3)
VELOCITY = slice(3, 6)
QUATERNION = slice(6, 10)
RATES = slice(10, 13)


def _floats(e) -> list[float]:
    """The elements of a sequence or array as Python floats (fast for numpy arrays)."""
    return np.asarray(e, dtype=float).tolist()


def as_vector(value, n: int, name: str) -> np.ndarray:
    """``value`` as a float array of shape (n,); ValueError naming ``name`` otherwise."""
    array = np.asarray(value, dtype=float)
    if array.shape != (n,):
        raise ValueError(f"{name} must have {n} elements, got shape {array.shape}")
    return array


def quaternion_from_euler(phi: float, theta: float, psi: float) -> np.ndarray:
    """Unit quaternion [e0 e1 e2 e3] (body FRD -> NED) of ZYX Euler angles in rad (B&M appendix B)."""
    return np.array(quaternion_tuple_from_euler(phi, theta, psi))


@register_jitable
def quaternion_tuple_from_euler(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """``quaternion_from_euler`` as a tuple of floats (the controller's scalar fast path uses it;
    also callable from compiled code: ``register_jitable``)."""
    cph, sph = math.cos(phi / 2), math.sin(phi / 2)
    cth, sth = math.cos(theta / 2), math.sin(theta / 2)
    cps, sps = math.cos(psi / 2), math.sin(psi / 2)
    return (
        cps * cth * cph + sps * sth * sph,
        cps * cth * sph - sps * sth * cph,
        cps * sth * cph + sps * cth * sph,
        sps * cth * cph - cps * sth * sph,
    )


def euler_from_quaternion(e) -> np.ndarray:
    """ZYX Euler angles [phi theta psi] in rad of a unit quaternion [e0 e1 e2 e3] (B&M appendix B).

    At theta = +-90 deg roll and yaw are not separable; the split returned there is the one
    of atan2 and is only an output (the plant never integrates Euler angles).
    """
    return np.array(_euler(*_floats(e)))


@exact_jit
def _euler(e0, e1, e2, e3):
    """(phi, theta, psi) rad of the unit quaternion e0..e3 (``euler_from_quaternion``), compiled."""
    phi = math.atan2(2 * (e0 * e1 + e2 * e3), e0 * e0 + e3 * e3 - e1 * e1 - e2 * e2)
    theta = math.asin(max(-1.0, min(1.0, 2 * (e0 * e2 - e1 * e3))))
    psi = math.atan2(2 * (e0 * e3 + e1 * e2), e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3)
    return phi, theta, psi


def rotation_body_to_ned(e) -> np.ndarray:
    """3x3 rotation R with v_ned = R @ v_body for the unit quaternion e (B&M appendix B)."""
    return np.array(rotation_rows(*_floats(e)))


@register_jitable
def rotation_rows(e0, e1, e2, e3):
    """The rows of :func:`rotation_body_to_ned`'s R as three 3-tuples, from the quaternion's
    elements (also callable from compiled code: ``register_jitable``)."""
    return (
        (e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3, 2 * (e1 * e2 - e3 * e0), 2 * (e1 * e3 + e2 * e0)),
        (2 * (e1 * e2 + e3 * e0), e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3, 2 * (e2 * e3 - e1 * e0)),
        (2 * (e1 * e3 - e2 * e0), 2 * (e2 * e3 + e1 * e0), e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2),
    )


@register_jitable
def quaternion_multiply(a, b) -> tuple[float, float, float, float]:
    """Hamilton product a * b of scalar-first quaternions (rotation b first, then a), as a tuple.

    Plain float arithmetic on the four elements of each (tuples or arrays): the controller's
    scalar fast path (``tailsitter_awpid.attitude.multiply``) is this function. Also callable
    from compiled code (``register_jitable``: Python callers get the function unchanged).
    """
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


def x13_from_state12(y12) -> np.ndarray:
    """x13 from the paper's 12-state vector [pn pe pd u v w p q r phi theta psi]."""
    y = as_vector(y12, 12, _Y12_LABEL)
    return np.concatenate((y[0:6], quaternion_from_euler(y[9], y[10], y[11]), y[6:9]))


def state12_from_x13(x13) -> np.ndarray:
    """The paper's 12-state vector [pn pe pd u v w p q r phi theta psi] from x13."""
    return _state12(as_vector(x13, 13, _X13_LABEL))


@exact_jit
def _state12(x):
    """``state12_from_x13`` of a validated (13,) array, compiled."""
    y = np.empty(12)
    y[0:6] = x[0:6]
    y[6:9] = x[10:13]
    y[9], y[10], y[11] = _euler(x[6], x[7], x[8], x[9])
    return y


def states12_from_x13(x13s) -> np.ndarray:
    """(N, 12) ``state12_from_x13`` of every row of an (N, 13) array (a whole record), in
    one compiled loop over the same kernel: the same numbers as row by row."""
    x = np.ascontiguousarray(x13s, dtype=float)
    if x.ndim != 2 or x.shape[1] != 13:
        raise ValueError(f"x13 rows must be an (N, 13) array ({_X13_LABEL}), got shape {x.shape}")
    return _states12(x)


@exact_jit
def _states12(x):
    """``states12_from_x13`` of a validated (N, 13) array, compiled."""
    y = np.empty((x.shape[0], 12))
    for k in range(x.shape[0]):
        y[k] = _state12(x[k])
    return y
