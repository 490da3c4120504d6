"""Attitude references and errors on unit quaternions (no Euler singularity).

Quaternions are scalar-first ``e = (e0, e1, e2, e3)`` rotating body FRD to NED, as in x13
(docs/architecture.md); the generic quaternion algebra is tailsitter_sim.frames'.
"""
from __future__ import annotations

import math

import numpy as np
from tailsitter_sim.frames import (
    euler_from_quaternion,
    quaternion_error,
    rotation_vector_from_quaternion,
)


def quaternion_from_axes(x_axis: np.ndarray, z_hint: np.ndarray) -> np.ndarray:
    """Quaternion of the body frame whose x axis (NED) is ``x_axis`` and whose z axis is the
    component of ``z_hint`` orthogonal to it (both normalised here); y = z cross x."""
    bx = x_axis / np.linalg.norm(x_axis)
    bz = z_hint - np.dot(z_hint, bx) * bx
    bz = bz / np.linalg.norm(bz)
    by = np.cross(bz, bx)
    return quaternion_from_rotation(np.column_stack((bx, by, bz)))


def quaternion_from_rotation(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (e0 >= 0) of a body-to-NED rotation matrix (Shepperd's method)."""
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        e = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        e = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        e = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        e = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    return e if e[0] >= 0.0 else -e


def attitude_error(e: np.ndarray, e_ref: np.ndarray) -> np.ndarray:
    """Body-axis rotation vector (rad) that takes the actual attitude ``e`` onto ``e_ref``.

    The rotation vector of q_err = conj(e) * e_ref (short way): components about body x, y, z
    of the actual body frame, the "reference minus measurement" of roll, pitch and yaw. Smooth
    everywhere, including theta = 90 deg.
    """
    return rotation_vector_from_quaternion(quaternion_error(e_ref, e))


def yaw_of(e: np.ndarray) -> float:
    """ZYX yaw psi (rad) of a quaternion; used in level flight only (undefined at theta = 90 deg)."""
    return float(euler_from_quaternion(e)[2])


def wrap_angle(angle: float) -> float:
    """Wrap to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
