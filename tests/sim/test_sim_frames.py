"""Frame conventions: Euler/quaternion round trips, rotation matrix, attitude error helpers."""
import math

import numpy as np
import pytest

from tailsitter_sim.frames import (
    euler_from_quaternion, quaternion_conjugate, quaternion_error, quaternion_from_euler,
    quaternion_from_rotation_vector, quaternion_multiply, rotation_body_to_ned,
    rotation_vector_from_quaternion, state12_from_x13, x13_from_state12,
)


def _euler_rotation(phi, theta, psi):
    """R_body->NED = Rz(psi) Ry(theta) Rx(phi), from elementary rotations (independent of frames.py)."""
    cx, sx, cy, sy, cz, sz = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


@pytest.mark.parametrize("euler", [(0.1, -0.4, 2.5), (-2.0, 1.2, -0.3), (0.0, 0.0, 0.0), (3.0, -1.5, 3.1)])
def test_quaternion_matches_euler_rotation_and_round_trips(euler):
    e = quaternion_from_euler(*euler)
    assert np.linalg.norm(e) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(rotation_body_to_ned(e), _euler_rotation(*euler), atol=1e-14)
    np.testing.assert_allclose(euler_from_quaternion(e), euler, atol=1e-12)


def test_nose_up_90_deg_points_body_x_up():
    R = rotation_body_to_ned(quaternion_from_euler(0.0, math.pi / 2, 0.0))
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 0, -1], atol=1e-15)  # body x = up (NED -z)


def test_state12_round_trip():
    y12 = np.array([1, 2, -3, 4, 5, 6, 0.1, 0.2, 0.3, 0.4, -0.5, 1.0])
    x13 = x13_from_state12(y12)
    np.testing.assert_allclose(x13[6:10], quaternion_from_euler(0.4, -0.5, 1.0))
    np.testing.assert_allclose(state12_from_x13(x13), y12, atol=1e-12)


def test_bad_vector_lengths_name_the_input():
    with pytest.raises(ValueError, match="y12"):
        x13_from_state12(np.zeros(13))
    with pytest.raises(ValueError, match="x13"):
        state12_from_x13(np.zeros(12))


def test_quaternion_product_composes_rotations():
    a, b = quaternion_from_euler(0.3, 0.2, -1.0), quaternion_from_euler(-0.5, 0.9, 0.4)
    np.testing.assert_allclose(rotation_body_to_ned(quaternion_multiply(a, b)),
                               rotation_body_to_ned(a) @ rotation_body_to_ned(b), atol=1e-14)
    np.testing.assert_allclose(quaternion_multiply(a, quaternion_conjugate(a)), [1, 0, 0, 0], atol=1e-15)


def test_attitude_error_is_singularity_free_at_90_deg_pitch():
    e = quaternion_from_euler(0.0, math.pi / 2, 0.0)
    e_ref = quaternion_multiply(e, quaternion_from_rotation_vector([0.0, 0.0, 0.1]))  # 0.1 rad about body z
    np.testing.assert_allclose(rotation_vector_from_quaternion(quaternion_error(e_ref, e)), [0, 0, 0.1], atol=1e-14)
    rv = np.array([0.3, -1.2, 2.0])
    np.testing.assert_allclose(rotation_vector_from_quaternion(quaternion_from_rotation_vector(rv)), rv, atol=1e-14)
