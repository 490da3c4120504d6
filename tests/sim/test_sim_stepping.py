"""The compiled hot-path kernels agree bit for bit with the numpy code they replace, edge cases included."""
import math

import numpy as np

from tailsitter_sim import Plant, stepping
from tailsitter_sim.frames import quaternion_multiply, rotation_body_to_ned


def _quaternion_from_rotation_vector(rv) -> np.ndarray:
    """Unit quaternion of a rotation vector (axis * angle, rad), numpy, normalised near zero."""
    rv = np.asarray(rv, dtype=float)
    angle = math.sqrt(float(rv @ rv))
    if angle < 1e-12:
        q = np.concatenate(([1.0], 0.5 * rv))
        return q / np.linalg.norm(q)
    return np.concatenate(([math.cos(angle / 2)], math.sin(angle / 2) * rv / angle))


def test_screen_command_clips_like_numpy_and_rejects_non_finite():
    plant = Plant("vbat")
    rng = np.random.default_rng(0)
    edges = [[-0.0, -0.0, -0.0, -0.0], [0.0, 0.0, 0.0, 0.0], list(plant.delta_min), list(plant.delta_max),
             [1e300, -1e300, 2.0, -2.0]]
    for command in edges + list(rng.normal(0.0, 0.6, (500, 4))):
        command = np.asarray(command, dtype=float)
        finite, clipped = stepping.screen_command(command, plant.delta_min, plant.delta_max)
        expected = np.clip(command, plant.delta_min, plant.delta_max)
        assert finite and clipped.tobytes() == expected.tobytes()  # tobytes: -0.0 differs from 0.0
    for bad in ([math.nan, 0, 0, 0], [0, 0, math.inf, 0], [0, 0, 0, -math.inf]):
        finite, _ = stepping.screen_command(np.array(bad, dtype=float), plant.delta_min, plant.delta_max)
        assert not finite


def test_noisy_measurements_match_numpy_for_large_tiny_and_zero_attitude_noise():
    rng = np.random.default_rng(1)
    for attitude in (0.002, 1e-14, 0.0):
        sigma_state = np.array([0.02, 0.05, attitude, 0.002, 0.05])
        sigma_air = np.array([0.2, 0.02, 0.02])
        for _ in range(50):
            q = rng.standard_normal(4)
            x = np.concatenate((rng.standard_normal(6), q / np.linalg.norm(q), rng.standard_normal(3)))
            accel, air, n, n_air = rng.standard_normal(3), rng.standard_normal(3), rng.standard_normal(15), \
                rng.standard_normal(3)
            measured, gyro, accel_m, air_m = stepping.noisy_measurements(x, accel, air, n, n_air, sigma_state,
                                                                         sigma_air)
            expected = x.copy()
            expected[0:3] += sigma_state[0] * n[0:3]
            expected[3:6] += sigma_state[1] * n[3:6]
            expected[6:10] = quaternion_multiply(x[6:10].tolist(), _quaternion_from_rotation_vector(attitude * n[6:9]).tolist())
            expected[10:13] += sigma_state[3] * n[9:12]
            assert measured.tobytes() == expected.tobytes()
            assert gyro.tobytes() == expected[10:13].tobytes()
            assert accel_m.tobytes() == (accel + sigma_state[4] * n[12:15]).tobytes()
            assert air_m.tobytes() == (air + sigma_air * n_air).tobytes()


def test_down_force_is_numpys_rotated_force_bit_for_bit():
    """The ground's hold test in ``advance``: (R(e) @ f)[2] as numpy's dgemv rounds it, near the
    upright attitude of a tail-sitter on the ground and at random ones."""
    plant = Plant("vbat")
    rng = np.random.default_rng(1)
    for k in range(2000):
        x = np.zeros(13)
        e = rng.standard_normal(4) if k % 2 else np.array([0.7071, 0.0, 0.7071, 0.0]) + 1e-3 * rng.standard_normal(4)
        x[6:10] = e / np.linalg.norm(e)
        x[3:6], x[10:13] = rng.normal(0.0, 0.5, 3), rng.normal(0.0, 0.2, 3)
        delta = np.array([rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(0.0, 1.0), rng.uniform(-0.4, 0.4)])
        air_ned = rng.normal(0.0, 3.0, 3)
        expected = (rotation_body_to_ned(x[6:10]) @ plant.forces_moments(x, delta, air_ned)[:3])[2]
        assert stepping.down_force(x, delta, air_ned, plant.params) == expected
