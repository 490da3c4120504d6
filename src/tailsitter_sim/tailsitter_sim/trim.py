"""Trim: wings-level steady flight at a given airspeed, and hover on the tail.

Both solve d(x13)/dt = 0 for the free variables with Newton's method on a central-difference
Jacobian of ``Plant.derivatives`` (the same model the simulator integrates, no separate
linearisation to drift from it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .frames import quaternion_from_euler
from .plant import Plant


class TrimError(RuntimeError):
    """The trim did not converge, or needs an input beyond the vehicle's limits."""


@dataclass(frozen=True)
class Trim:
    """A trimmed operating point: alpha (rad), delta = [da de dt dr], x13, residual |dx/dt|."""

    alpha: float
    delta: np.ndarray
    x13: np.ndarray
    residual: float


def _newton(residual: Callable[[np.ndarray], np.ndarray], z0, tol=1e-11, max_iter=50, h=1e-7):
    z = np.array(z0, dtype=float)
    for _ in range(max_iter):
        r = residual(z)
        if np.max(np.abs(r)) < tol:
            return z
        J = np.empty((len(r), len(z)))
        for j in range(len(z)):
            dz = np.zeros_like(z)
            dz[j] = h
            J[:, j] = (residual(z + dz) - residual(z - dz)) / (2 * h)
        try:
            z = z - np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            raise TrimError(f"trim Jacobian is singular at {z.tolist()}: an input has no authority") from None
    raise TrimError(f"trim did not converge: residual {np.max(np.abs(residual(z))):.3g} after {max_iter} steps")


def _check_limits(plant: Plant, delta: np.ndarray, what: str) -> None:
    if np.any(delta < plant.delta_min) or np.any(delta > plant.delta_max):
        raise TrimError(f"{what} trim needs delta={delta.tolist()}, beyond the limits "
                        f"[{plant.delta_min.tolist()}, {plant.delta_max.tolist()}]")


def _level_state(Va: float, alpha: float, beta: float, pd: float) -> np.ndarray:
    """Straight, wings-level flight on a horizontal path: theta = alpha, phi = psi = 0."""
    e = quaternion_from_euler(0.0, alpha, 0.0)
    uvw = Va * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta), math.sin(alpha) * math.cos(beta)])
    return np.concatenate(([0.0, 0.0, pd], uvw, e, [0.0, 0.0, 0.0]))


def trim_level(plant: Plant, Va: float, pd: float = -10.0) -> Trim:
    """Straight, wings-level, constant-altitude flight at airspeed Va (m/s) in still air.

    Solves the six body accelerations u, v, w, p, q, r_dot = 0 for (alpha, beta, delta_a,
    delta_e, delta_t, delta_r) with theta = alpha: the ailerons hold off the propeller
    torque, and the rudder and a small sideslip balance what that costs in yaw and side
    force. ``pd`` (m) only places the returned state.
    """
    if not Va > 0:
        raise ValueError(f"Va must be positive, got {Va}")

    def residual(z):
        alpha, beta, delta_a, delta_e, delta_t, delta_r = z
        return plant.derivatives(_level_state(Va, alpha, beta, pd), [delta_a, delta_e, delta_t, delta_r])[
            [3, 4, 5, 10, 11, 12]]

    alpha, beta, delta_a, delta_e, delta_t, delta_r = _newton(residual, [0.05, 0.0, 0.0, 0.0, 0.5, 0.0])
    delta = np.array([delta_a, delta_e, delta_t, delta_r])
    _check_limits(plant, delta, f"level Va={Va}")
    x13 = _level_state(Va, alpha, beta, pd)
    return Trim(alpha, delta, x13, float(np.max(np.abs(plant.derivatives(x13, delta)[3:]))))


def trim_hover(plant: Plant, pd: float = -10.0) -> Trim:
    """Hover on the tail (theta = 90 deg, at rest) in still air.

    Solves u_dot = p_dot = r_dot = 0 for (delta_a, delta_t, delta_r) with delta_e = 0: thrust
    balances weight, the ailerons cancel the propeller torque. ``pd`` (m) places the state.
    """
    x13 = np.concatenate(([0.0, 0.0, pd, 0.0, 0.0, 0.0], quaternion_from_euler(0.0, math.pi / 2, 0.0),
                          [0.0, 0.0, 0.0]))

    def residual(z):
        delta_a, delta_t, delta_r = z
        return plant.derivatives(x13, [delta_a, 0.0, delta_t, delta_r])[[3, 10, 12]]

    delta_a, delta_t, delta_r = _newton(residual, [0.0, 0.7, 0.0])
    delta = np.array([delta_a, 0.0, delta_t, delta_r])
    _check_limits(plant, delta, "hover")
    return Trim(0.0, delta, x13, float(np.max(np.abs(plant.derivatives(x13, delta)[3:]))))


def trim_hover_in_wind(plant: Plant, wind_mps: float, pd: float = -10.0) -> Trim:
    """Hover on the tail holding position in a steady horizontal wind of ``wind_mps`` (m/s)
    on the belly: the wind blows from the north toward the south, the belly faces north
    (psi = 0) and the thrust axis leans into the wind (theta = 90 deg - lean).

    Solves u_dot = w_dot = p_dot = q_dot = r_dot = 0 (at rest: the force in the plane of the
    lean and the three moments) for (lean, delta_a, delta_e, delta_t, delta_r); the lean is
    returned as ``alpha`` (rad; at rest in the wind the angle of attack is 90 deg - lean),
    the side force (v_dot) is left in ``residual`` as in :func:`trim_hover`. What it shows:
    the lean the wind takes, the thrust it leaves (the wing's lift in the wind carries part
    of the weight) and the elevator the wind's pitching moment takes. ``pd`` (m) places the state.
    """
    base = trim_hover(plant, pd).delta
    wind = (-float(wind_mps), 0.0, 0.0)

    def state(lean: float) -> np.ndarray:
        return np.concatenate(([0.0, 0.0, pd, 0.0, 0.0, 0.0],
                               quaternion_from_euler(0.0, math.pi / 2 - lean, 0.0), [0.0, 0.0, 0.0]))

    def residual(z):
        lean, *delta = z
        return plant.derivatives(state(lean), delta, wind)[[3, 5, 10, 11, 12]]

    lean, *delta = _newton(residual, [0.3 * wind_mps ** 2 / plant.gravity, *base])
    delta = np.array(delta)
    _check_limits(plant, delta, f"hover in a {wind_mps} m/s wind")
    x13 = state(lean)
    return Trim(lean, delta, x13, float(np.max(np.abs(plant.derivatives(x13, delta, wind)[3:]))))
