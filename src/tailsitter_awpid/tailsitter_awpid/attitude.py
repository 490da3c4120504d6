"""Attitude references and errors on unit quaternions (no Euler singularity), scalar fast path.

Quaternions are scalar-first ``e = (e0, e1, e2, e3)`` rotating body FRD to NED, as in x13
(docs/architecture.md). These run every controller step (100 Hz, inside a loop that must do
thousands of steps per second), so they work on plain float tuples. ``multiply`` (Hamilton
product) and ``from_euler`` (ZYX Euler angles to quaternion) are tailsitter_sim.frames'
tuple functions, so each formula has one place; the rotations here and the array rotation
matrix of tailsitter_sim.frames are checked against each other in tests/awpid. The functions
marked ``register_jitable`` are also called from compiled code (the metrics' attitude errors,
the level-flight and hover guidance's loops) with the same numbers.
"""
from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable
from tailsitter_sim.frames import quaternion_multiply as multiply
from tailsitter_sim.frames import quaternion_tuple_from_euler as from_euler
from tailsitter_sim.jit import exact_jit

Quat = tuple[float, float, float, float]
Vec3 = tuple[float, float, float]


@register_jitable
def rotate(e: Quat, v: Vec3) -> Vec3:
    """v_ned of a body vector v: v + 2 e0 (ev x v) + 2 ev x (ev x v), ev = (e1, e2, e3)."""
    e0, x, y, z = e
    tx = 2.0 * (y * v[2] - z * v[1])
    ty = 2.0 * (z * v[0] - x * v[2])
    tz = 2.0 * (x * v[1] - y * v[0])
    return (
        v[0] + e0 * tx + y * tz - z * ty,
        v[1] + e0 * ty + z * tx - x * tz,
        v[2] + e0 * tz + x * ty - y * tx,
    )


def rotate_inverse(e: Quat, v: Vec3) -> Vec3:
    """v_body of a NED vector v (rotation by the conjugate)."""
    return rotate((e[0], -e[1], -e[2], -e[3]), v)


@register_jitable
def attitude_error(e: Quat, e_ref: Quat) -> Vec3:
    """Body-axis rotation vector (rad) that takes the actual attitude ``e`` onto ``e_ref``.

    The rotation vector of q_err = conj(e) * e_ref, the short way: components about body x,
    y, z of the actual body frame, i.e. "reference minus measurement" of roll, pitch and yaw.
    Smooth everywhere, including theta = 90 deg.
    """
    w, x, y, z = multiply((e[0], -e[1], -e[2], -e[3]), e_ref)
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    k = 2.0 if s < 1e-12 else 2.0 * math.atan2(s, w) / s
    return (k * x, k * y, k * z)


def attitude_errors(e: np.ndarray, e_ref: np.ndarray) -> np.ndarray:
    """(N, 3) ``attitude_error`` of each row of two (N, 4) quaternion arrays (a whole record):
    the same function compiled in one loop (``register_jitable``), the same numbers."""
    e, e_ref = (np.ascontiguousarray(q, dtype=float) for q in (e, e_ref))
    if e.ndim != 2 or e.shape[1] != 4 or e_ref.shape != e.shape:
        raise ValueError(f"attitude_errors: expected two (N, 4) quaternion arrays, got {e.shape} and {e_ref.shape}")
    return _attitude_errors(e, e_ref)


@exact_jit
def _attitude_errors(e, e_ref):
    out = np.empty((e.shape[0], 3))
    for k in range(e.shape[0]):
        out[k] = attitude_error(e[k], e_ref[k])
    return out


@register_jitable
def tilt_from_up(b: Vec3) -> Quat:
    """Shortest rotation (NED) taking the up vector (0, 0, -1) onto the unit vector ``b``.

    q = normalise(1 + up.b, up x b) = normalise(1 - b_d, b_e, -b_n, 0); defined for every b
    except straight down.
    """
    w, x, y = 1.0 - b[2], b[1], -b[0]
    n = math.sqrt(w * w + x * x + y * y)
    return (w / n, x / n, y / n, 0.0)


@register_jitable
def yaw_of(e: Quat) -> float:
    """ZYX yaw psi (rad); used in level flight only (undefined at theta = 90 deg)."""
    e0, e1, e2, e3 = e
    return math.atan2(2.0 * (e0 * e3 + e1 * e2), e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3)


@register_jitable
def pitch_of(e: Quat) -> float:
    """ZYX pitch theta (rad), in [-pi/2, pi/2]."""
    e0, e1, e2, e3 = e
    return math.asin(max(-1.0, min(1.0, 2.0 * (e0 * e2 - e1 * e3))))


@register_jitable
def wrap_angle(angle: float) -> float:
    """Wrap to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
