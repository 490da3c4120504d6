"""The compiled hot path of ``Simulator.step``: command screening, substeps in the air, sensors.

numba kernels (``dynamics``' settings: no fastmath, IEEE-exact) doing per output step what
``Simulator`` used to do with numpy calls: clip the command, run the actuator lag and the RK4
substeps in the air, and compute the true specific force and air data. Each
kernel performs the same floating-point operations in the same order as the numpy code it
replaces, so the results are bit for bit those of before (tests/sim/test_sim_digest.py).
Frames and layouts as in ``dynamics``: x13 = [pn pe pd u v w e0 e1 e2 e3 p q r], body FRD,
world NED, delta = [delta_a delta_e delta_t delta_r], ``air_ned`` = steady wind + gust (m/s, NED).
"""
from __future__ import annotations

import math

import numpy as np

from .dynamics import air_data, forces_moments_into, ned_to_body, rk4_step
from .frames import rotation_rows
from .jit import exact_jit
from .params import GRAVITY, MASS

# why ``advance`` returned (Simulator then handles the substep with numpy, see ``advance``)
DONE, LIFTOFF, CONTACT = 0, 1, 2


@exact_jit
def screen_command(command, delta_min, delta_max):
    """(True, command clipped to [delta_min, delta_max]) if every element is finite, else (False, command).

    The clip is numpy's: min(max(c, lo), hi) with a strict comparison, so -0.0 clips to a 0.0 bound.
    """
    out = np.empty(4)
    for i in range(4):
        c = command[i]
        if not math.isfinite(c):
            return False, command
        c = c if c > delta_min[i] else delta_min[i]
        out[i] = c if c < delta_max[i] else delta_max[i]
    return True, out


@exact_jit
def advance(x, delta, command, lag_gain, air_ned, P, dt, first, substeps, ground_contact, on_ground):
    """Substeps ``first``..``substeps``-1 of one output period in the air, dt (s) each.

    Per substep: the first-order lag delta + lag_gain (command - delta) (zero-order hold,
    exact), then one RK4 step with delta and the air velocity held; standing on the ground
    (``on_ground``), the substep holds x13 while the ground carries the vehicle
    (:func:`down_force` >= 0). Returns (x13, delta, i, status), delta a new array: DONE after
    the last substep (i = substeps); LIFTOFF at substep i when the vehicle standing on the
    ground is pulled up (delta lagged, x13 not stepped); CONTACT when substep i's RK4 step
    reached pd >= 0 (x13 is that step's result). The caller resolves those two with
    ``Simulator``'s numpy code, whose R @ v products round as OpenBLAS's dgemv does (not as a
    sequential sum), and resumes at i + 1.
    """
    zero3 = np.zeros(3)
    for i in range(first, substeps):
        new_delta = np.empty(4)
        for j in range(4):
            new_delta[j] = delta[j] + lag_gain[j] * (command[j] - delta[j])
        delta = new_delta
        if on_ground:
            if down_force(x, delta, air_ned, P) >= 0:
                continue  # the ground holds the vehicle: no sinking, sliding or turning
            return x, delta, i, LIFTOFF
        x_next = rk4_step(x, delta, air_ned, zero3, P, dt)
        if ground_contact and x_next[2] >= 0:
            return x_next, delta, i, CONTACT
        x = x_next
    return x, delta, substeps, DONE


@exact_jit
def down_force(x, delta, air_ned, P):
    """The down (NED) component of the total force on the body (N): R(e) [fx fy fz] of
    ``forces_moments_into``, the product through ``np.dot``, the dgemv of numpy's R @ f (bit for
    bit; a sequential sum rounds otherwise)."""
    fm = np.empty(6)
    forces_moments_into(fm, x, delta, air_ned, np.zeros(3), P)
    rows = rotation_rows(x[6], x[7], x[8], x[9])
    R = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            R[i, j] = rows[i][j]
    return np.dot(R, fm[:3])[2]


@exact_jit
def specific_force(x, delta, air_ned, P, on_ground):
    """True specific force (non-gravitational force / mass), m/s^2, body FRD, as a new (3,) array.

    On the ground it is minus gravity in body axes (the ground carries the weight).
    """
    gx, gy, gz = ned_to_body(x, 0.0, 0.0, P[GRAVITY])
    out = np.empty(3)
    if on_ground:
        out[0], out[1], out[2] = -gx, -gy, -gz
        return out
    fm = np.empty(6)
    forces_moments_into(fm, x, delta, air_ned, np.zeros(3), P)
    mass = P[MASS]
    out[0], out[1], out[2] = fm[0] / mass - gx, fm[1] / mass - gy, fm[2] / mass - gz
    return out


@exact_jit
def true_air_data(x, air_ned):
    """[Va alpha beta] (m/s, rad, rad) relative to the air moving at ``air_ned``, as a new (3,) array."""
    Va, alpha, beta, _, _, _ = air_data(x, air_ned, np.zeros(3))
    out = np.empty(3)
    out[0], out[1], out[2] = Va, alpha, beta
    return out



@exact_jit
def true_sensors(x, delta, air_ned, P, on_ground):
    """(``specific_force``, ``true_air_data``) in one call: what ``Simulator`` measures each step."""
    return specific_force(x, delta, air_ned, P, on_ground), true_air_data(x, air_ned)


@exact_jit
def noisy_measurements(x, accel, air, n, n_air, sigma_state, sigma_air):
    """(measured x13, gyro, specific force, air data) with Gaussian noise, new arrays.

    ``n`` are 15 standard normal draws in the fixed order position (NED), velocity (body),
    attitude (small body rotation), rates (body), specific force (body); ``sigma_state`` their
    five standard deviations (m, m/s, rad, rad/s, m/s^2). The attitude noise rotates the true
    quaternion by the rotation vector sigma n (axis * angle, rad): e_meas = e * q(sigma n).
    ``n_air`` are 3 draws for [Va alpha beta], ``sigma_air`` their deviations (m/s, rad, rad);
    the caller wraps alpha. The quaternion product is ``frames.quaternion_multiply``'s, in the
    same order; tests/sim/test_sim_stepping.py checks the whole against numpy.
    """
    position, velocity, attitude, rates, accel_sigma = (sigma_state[0], sigma_state[1], sigma_state[2],
                                                        sigma_state[3], sigma_state[4])
    air_meas = np.empty(3)
    for i in range(3):
        air_meas[i] = air[i] + sigma_air[i] * n_air[i]
    measured = x.copy()
    for i in range(3):
        measured[i] = x[i] + position * n[i]
        measured[3 + i] = x[3 + i] + velocity * n[3 + i]
        measured[10 + i] = x[10 + i] + rates * n[9 + i]
    # quaternion of the rotation vector: [cos(angle/2), sin(angle/2) r / angle]
    r0, r1, r2 = attitude * n[6], attitude * n[7], attitude * n[8]
    angle = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if angle < 1e-12:  # [1, r/2] has norm 1.0 to the last bit here
        b0, b1, b2, b3 = 1.0, 0.5 * r0, 0.5 * r1, 0.5 * r2
    else:
        s = math.sin(angle / 2)
        b0, b1, b2, b3 = math.cos(angle / 2), s * r0 / angle, s * r1 / angle, s * r2 / angle
    # e * q (frames.quaternion_multiply)
    a0, a1, a2, a3 = x[6], x[7], x[8], x[9]
    measured[6] = a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3
    measured[7] = a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2
    measured[8] = a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1
    measured[9] = a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0
    accel_meas = np.empty(3)
    for i in range(3):
        accel_meas[i] = accel[i] + accel_sigma * n[12 + i]
    return measured, measured[10:13].copy(), accel_meas, air_meas
