"""Frame conventions: Euler/quaternion round trips, rotation matrix, quaternion product."""
import math

import numpy as np
import pytest

from tailsitter_sim.frames import (
    euler_from_quaternion, quaternion_from_euler, quaternion_multiply, quaternion_tuple_from_euler,
    rotation_body_to_ned, state12_from_x13, states12_from_x13, x13_from_state12,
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
    assert quaternion_tuple_from_euler(*euler) == tuple(e.tolist())  # the controller's tuple form, same bits


def test_nose_up_90_deg_points_body_x_up():
    R = rotation_body_to_ned(quaternion_from_euler(0.0, math.pi / 2, 0.0))
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 0, -1], atol=1e-15)  # body x = up (NED -z)


def test_state12_round_trip():
    y12 = np.array([1, 2, -3, 4, 5, 6, 0.1, 0.2, 0.3, 0.4, -0.5, 1.0])
    x13 = x13_from_state12(y12)
    np.testing.assert_allclose(x13[6:10], quaternion_from_euler(0.4, -0.5, 1.0))
    np.testing.assert_allclose(state12_from_x13(x13), y12, atol=1e-12)


def test_states12_of_a_record_equal_state12_row_by_row_bit_for_bit():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(400, 13))
    x[:, 6:10] /= np.linalg.norm(x[:, 6:10], axis=1, keepdims=True)
    x[:4, 6:10] = [[math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0], [math.sqrt(0.5), 0.0, -math.sqrt(0.5), 0.0],
                   [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]  # pitch +-90 deg, level, yaw 180 deg
    rows = np.array([state12_from_x13(row) for row in x])
    assert np.array_equal(states12_from_x13(x), rows)
    assert states12_from_x13(np.zeros((0, 13))).shape == (0, 12)
    with pytest.raises(ValueError, match="x13 rows"):
        states12_from_x13(np.zeros((3, 12)))


def test_bad_vector_lengths_name_the_input():
    with pytest.raises(ValueError, match="y12"):
        x13_from_state12(np.zeros(13))
    with pytest.raises(ValueError, match="x13"):
        state12_from_x13(np.zeros(12))


def test_quaternion_product_composes_rotations():
    a, b = quaternion_from_euler(0.3, 0.2, -1.0), quaternion_from_euler(-0.5, 0.9, 0.4)
    np.testing.assert_allclose(rotation_body_to_ned(quaternion_multiply(a, b)),
                               rotation_body_to_ned(a) @ rotation_body_to_ned(b), atol=1e-14)
    np.testing.assert_allclose(quaternion_multiply(a, (a[0], -a[1], -a[2], -a[3])), [1, 0, 0, 0], atol=1e-15)
