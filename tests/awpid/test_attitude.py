"""Quaternion attitude references and errors, including hover (theta = 90 deg)."""
import math

import numpy as np
import pytest
from tailsitter_sim.frames import quaternion_from_euler, rotation_body_to_ned

from tailsitter_awpid.attitude import attitude_error, quaternion_from_axes
from tailsitter_awpid.guidance import hover_attitude
from tailsitter_awpid.config import HoverOuterLoop


def test_small_errors_equal_euler_errors_in_level_flight():
    e = quaternion_from_euler(0.0, 0.0, 0.0)
    e_ref = quaternion_from_euler(0.01, -0.02, 0.03)
    np.testing.assert_allclose(attitude_error(e, e_ref), [0.01, -0.02, 0.03], atol=1e-3)


def test_error_is_smooth_at_theta_90_deg():
    e = quaternion_from_euler(0.0, math.pi / 2, 0.0)
    e_ref = quaternion_from_euler(0.0, math.pi / 2 - 0.05, 0.0)
    err = attitude_error(e, e_ref)
    np.testing.assert_allclose(err, [0.0, -0.05, 0.0], atol=1e-9)
    # rotating about body x in hover (a turn about the vertical) shows up on the x component
    R = rotation_body_to_ned(e)
    assert R[:, 0] == pytest.approx([0.0, 0.0, -1.0], abs=1e-12)  # body x points up


def test_quaternion_from_axes_rebuilds_a_rotation():
    e = quaternion_from_euler(0.3, 1.2, -0.7)
    R = rotation_body_to_ned(e)
    np.testing.assert_allclose(quaternion_from_axes(R[:, 0], R[:, 2]), e, atol=1e-12)


def test_hover_outer_loop_tilts_thrust_toward_the_position_error():
    outer = HoverOuterLoop(kp_pos=1.0, kd_pos=0.0, max_tilt_rad=0.3, heading_rad=0.0)
    upright = hover_attitude(outer, 9.81, np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(upright, quaternion_from_euler(0.0, math.pi / 2, 0.0), atol=1e-12)
    x_axis = rotation_body_to_ned(hover_attitude(outer, 9.81, np.array([100.0, 0.0]), np.zeros(2)))[:, 0]
    tilt = math.acos(-x_axis[2])
    assert x_axis[0] > 0 and abs(x_axis[1]) < 1e-12  # toward north
    assert tilt == pytest.approx(0.3)  # limited to max_tilt_rad
