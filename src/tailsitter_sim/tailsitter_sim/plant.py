"""The 6-DOF plant of one vehicle: forces and moments, state derivatives, RK4 step, air data.

Stateless: the caller owns the state (``Simulator`` is the stateful wrapper). All vectors are
numpy float arrays: ``x13 = [pn pe pd u v w e0 e1 e2 e3 p q r]`` (NED m, body FRD m/s,
quaternion body->NED, body rad/s), ``delta = [delta_a delta_e delta_t delta_r]`` (rad, rad,
0..1, rad), ``wind_ned`` (m/s, NED), ``gust_body`` (m/s, body FRD).
"""
from __future__ import annotations

import numpy as np

from . import dynamics, stepping
from .frames import as_vector
from .params import pack_vehicle
from .vehicle import Vehicle, load_vehicle

_ZERO3 = np.zeros(3)


def _inputs(x13, delta, wind_ned, gust_body) -> tuple[np.ndarray, ...]:
    """The kernel arguments as validated float arrays."""
    return (as_vector(x13, 13, "x13"), as_vector(delta, 4, "delta"),
            as_vector(wind_ned, 3, "wind_ned"), as_vector(gust_body, 3, "gust_body"))


class Plant:
    """Nonlinear tail-sitter / fixed-wing plant (paper eqs 1-18 as corrected in docs/model.md)."""

    def __init__(self, vehicle: Vehicle | str):
        self.vehicle = load_vehicle(vehicle) if isinstance(vehicle, str) else vehicle
        self.params = pack_vehicle(self.vehicle)
        self.mass = self.vehicle.physical.mass
        self.gravity = self.vehicle.physical.gravity
        act = self.vehicle.actuators
        self.delta_min = np.array([-act.delta_a_max, -act.delta_e_max, 0.0, -act.delta_r_max])
        self.delta_max = np.array([act.delta_a_max, act.delta_e_max, 1.0, act.delta_r_max])

    def forces_moments(self, x13, delta, wind_ned=(0.0, 0.0, 0.0), gust_body=_ZERO3) -> np.ndarray:
        """[fx fy fz l m n]: total force (N) and moment (N m) on the body, body FRD."""
        out = np.empty(6)
        dynamics.forces_moments_into(out, *_inputs(x13, delta, wind_ned, gust_body), self.params)
        return out

    def derivatives(self, x13, delta, wind_ned=(0.0, 0.0, 0.0), gust_body=_ZERO3) -> np.ndarray:
        """d(x13)/dt, the 13 state derivatives (SI units, per second)."""
        out = np.empty(13)
        dynamics.derivatives_into(out, *_inputs(x13, delta, wind_ned, gust_body), self.params)
        return out

    def rk4_step(self, x13, delta, dt: float, wind_ned=(0.0, 0.0, 0.0), gust_body=_ZERO3) -> np.ndarray:
        """x13 after one RK4 step of dt seconds with delta, wind and gust held (quaternion renormalised)."""
        return dynamics.rk4_step(*_inputs(x13, delta, wind_ned, gust_body), self.params, float(dt))

    def specific_force(self, x13, delta, wind_ned=(0.0, 0.0, 0.0)) -> np.ndarray:
        """(3,) specific force (non-gravitational force / mass, m/s^2, body FRD) in the air: what an IMU reads."""
        x, d, w, _ = _inputs(x13, delta, wind_ned, _ZERO3)
        return stepping.specific_force(x, d, w, self.params, False)

    def air_data(self, x13, wind_ned=(0.0, 0.0, 0.0), gust_body=_ZERO3) -> tuple[float, float, float]:
        """(Va m/s, alpha rad, beta rad) of the state in the given wind."""
        Va, alpha, beta, _, _, _ = dynamics.air_data(as_vector(x13, 13, "x13"), as_vector(wind_ned, 3, "wind_ned"),
                                                     as_vector(gust_body, 3, "gust_body"))
        return Va, alpha, beta

    def clip(self, delta) -> np.ndarray:
        """delta clipped to the vehicle's actuator limits (surfaces rad, throttle 0..1)."""
        return np.clip(as_vector(delta, 4, "delta"), self.delta_min, self.delta_max)
