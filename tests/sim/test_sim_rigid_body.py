"""Rigid body: Euler's equations, conservation laws, RK4 order, and the theta = 90 deg attitude."""
import math

import numpy as np
import pytest

from tailsitter_sim import Plant
from tailsitter_sim import dynamics as dyn
from tailsitter_sim import params as ix
from tailsitter_sim.frames import (quaternion_from_euler, quaternion_multiply, rotation_body_to_ned,
                                   state12_from_x13, x13_from_state12)


def _inertia(vehicle):
    ph = vehicle.physical
    return np.array([[ph.Jx, 0, -ph.Jxz], [0, ph.Jy, 0], [-ph.Jxz, 0, ph.Jz]])


def _aero_off(name="vbat"):
    """The plant with no aerodynamic or propeller force: only gravity acts."""
    plant = Plant(name)
    plant.params[ix.S] = 0.0
    plant.params[ix.S_PROP] = 0.0
    plant.params[ix.K_TP] = 0.0
    return plant


@pytest.mark.parametrize("name", ["aerosonde", "vbat"])
def test_rates_follow_eulers_equations(name):
    """omega_dot = J^-1 (M - omega x J omega): checks Gamma1..8 and the signs of eqs 7-9."""
    plant = Plant(name)
    J = _inertia(plant.vehicle)
    rng = np.random.default_rng(4)
    for _ in range(5):
        x = np.concatenate((rng.normal(size=6), quaternion_from_euler(*rng.normal(size=3)), rng.normal(size=3)))
        fm = rng.normal(size=6)
        out = np.empty(13)
        dyn.rigid_body_into(out, x, fm, plant.params)
        omega, v = x[10:13], x[3:6]
        np.testing.assert_allclose(out[10:13], np.linalg.solve(J, fm[3:] - np.cross(omega, J @ omega)), atol=1e-12)
        np.testing.assert_allclose(out[3:6], fm[:3] / plant.mass - np.cross(omega, v), atol=1e-12)
        np.testing.assert_allclose(out[0:3], rotation_body_to_ned(x[6:10]) @ v, atol=1e-12)
        assert abs(out[6:10] @ x[6:10]) < 1e-12  # e_dot keeps |e| = 1


def _energy_momentum(plant, x):
    J = _inertia(plant.vehicle)
    v, omega = x[3:6], x[10:13]
    energy = 0.5 * plant.mass * v @ v + 0.5 * omega @ J @ omega - plant.mass * plant.gravity * x[2]
    momentum_ned = rotation_body_to_ned(x[6:10]) @ (J @ omega)
    return energy, momentum_ned


def test_free_fall_and_torque_free_tumble_conserve_energy_and_angular_momentum():
    plant = _aero_off()
    x = x13_from_state12([0, 0, -100, 3, -1, 2, 0.5, 1.0, -0.7, 0.3, 0.2, 0.1])
    E0, H0 = _energy_momentum(plant, x)
    p_exact = x[0:3] + rotation_body_to_ned(x[6:10]) @ x[3:6] * 10.0 + [0.0, 0.0, 0.5 * plant.gravity * 10.0 ** 2]
    for _ in range(1000):  # 10 s
        x = plant.rk4_step(x, np.zeros(4), 0.01)
    E1, H1 = _energy_momentum(plant, x)
    assert E1 == pytest.approx(E0, rel=1e-9)
    np.testing.assert_allclose(H1, H0, rtol=0, atol=1e-9 * np.linalg.norm(H0))
    np.testing.assert_allclose(x[0:3], p_exact, atol=1e-8)  # ballistic path in NED


def test_rk4_error_shrinks_at_fourth_order():
    plant = Plant("aerosonde")
    x0 = x13_from_state12([0, 0, -100, 22, 1, 2, 0.3, 0.2, -0.2, 0.2, 0.1, 0])
    delta = np.array([0.05, -0.15, 0.5, 0.03])

    def final(dt, T=2.0):
        x = x0.copy()
        for _ in range(round(T / dt)):
            x = plant.rk4_step(x, delta, dt)
        return x

    reference = final(0.02 / 64)
    errors = [np.linalg.norm(final(dt) - reference) for dt in (0.04, 0.02, 0.01)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(13 < r < 19 for r in ratios), (errors, ratios)  # 2^4 = 16


@pytest.mark.parametrize("axis", ["pitch", "principal_xz"])
def test_theta_90_constant_rates_match_analytic_rotation(axis):
    """60 s from theta = 90 deg at constant body rates (aerodynamics off): exact attitude."""
    plant = _aero_off()
    if axis == "pitch":
        omega = np.array([0.0, 0.8, 0.0])  # pitches through theta = 90 deg again and again
    else:  # an x-z principal axis: torque-free rotation about it keeps the rates constant
        w, vecs = np.linalg.eigh(_inertia(plant.vehicle))
        omega = 0.9 * vecs[:, 0] if abs(vecs[1, 0]) < 1e-12 else 0.9 * vecs[:, 2]
    e_start = quaternion_from_euler(0.0, math.pi / 2, 0.0)
    x = np.concatenate(([0, 0, -10, 0, 0, 0], e_start, omega))
    dt = 0.01
    for k in range(1, 6001):
        x = plant.rk4_step(x, np.zeros(4), dt)
        assert np.all(np.isfinite(state12_from_x13(x)))
        if k % 500 == 0:
            angle = np.linalg.norm(omega) * k * dt
            axis_unit = omega / np.linalg.norm(omega)
            e_exact = quaternion_multiply(e_start, np.concatenate(([math.cos(angle / 2)],
                                                                   math.sin(angle / 2) * axis_unit)))
            w, *v = quaternion_multiply((x[6], -x[7], -x[8], -x[9]), e_exact)  # conj(e) * e_exact
            err = 2.0 * math.atan2(math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2), abs(w))  # its angle, rad
            assert err < 1e-6, (k, err)
    np.testing.assert_allclose(x[10:13], omega, atol=1e-12)
