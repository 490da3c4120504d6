"""Atmospheric disturbances: Dryden turbulence (MIL-F-8785C) in the turbulence frame, seeded.

MIL-F-8785C's low-altitude model defines the gust components in a turbulence frame: u_g
horizontal along the mean wind, v_g horizontal across it (to the right), w_g vertical (down).
``turbulence_to_ned`` is that frame's rotation into NED; the simulator adds the gust in NED,
so it enters the body axes through the attitude of every RK4 stage.

The Dryden shaping filters (MIL-F-8785C; B&M eq 4.15-4.16) with unit-intensity white noise
of one-sided PSD pi, so that each gust component has the standard deviation of the spec:

    H_u(s) = sigma_u sqrt(2 L_u/(pi V)) / (1 + (L_u/V) s)
    H_v(s) = sigma_v sqrt(L_v/(pi V)) (1 + sqrt(3) (L_v/V) s) / (1 + (L_v/V) s)^2   (same for w)

are discretised exactly (zero-order hold of the state, exact noise covariance) at the output
period, so the statistics do not depend on the step. Intensities and scale lengths are the
low-altitude model of MIL-F-8785C at a reference altitude; V is a fixed reference airspeed
(frozen-turbulence hypothesis), both from SimConfig.
"""
from __future__ import annotations

import math

import numpy as np

FT = 0.3048  # m per ft
KNOT = 0.514444  # m/s per knot
# wind speed at 20 ft that sets the low-altitude intensity (MIL-F-8785C, fig. 10)
W20_KNOTS = {"light": 15.0, "moderate": 30.0, "severe": 45.0}


def low_altitude_dryden(level: str, altitude: float) -> tuple[np.ndarray, np.ndarray]:
    """(sigma_uvw m/s, L_uvw m) of MIL-F-8785C low-altitude turbulence at ``altitude`` (m)."""
    if level not in W20_KNOTS:
        raise ValueError(f"turbulence level must be one of {sorted(W20_KNOTS)}, got {level!r}")
    h_ft = max(altitude / FT, 10.0)  # the spec's model starts at 10 ft
    sigma_w = 0.1 * W20_KNOTS[level] * KNOT
    sigma_uv = sigma_w / (0.177 + 0.000823 * h_ft) ** 0.4
    L_uv = h_ft / (0.177 + 0.000823 * h_ft) ** 1.2 * FT
    L_w = h_ft * FT
    return np.array([sigma_uv, sigma_uv, sigma_w]), np.array([L_uv, L_uv, L_w])


def turbulence_heading(wind_ned, default_heading: float) -> float:
    """Heading (rad from north, clockwise) of the turbulence frame's x axis (u_g).

    The direction the horizontal steady wind blows towards; ``default_heading`` when the
    steady wind has no horizontal part (calm air, or a purely vertical wind).
    """
    wn, we = float(wind_ned[0]), float(wind_ned[1])
    if wn == 0.0 and we == 0.0:
        return float(default_heading)
    return math.atan2(we, wn)


def turbulence_to_ned(heading: float) -> np.ndarray:
    """Rotation of the turbulence frame [u_g v_g w_g] (x at ``heading`` rad, z down) into NED."""
    c, s = math.cos(heading), math.sin(heading)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _cascade_covariance(a: float, dt: float) -> np.ndarray:
    """Covariance after dt of [x1 x2], x1' = -a x1 + n, x2' = x1 - a x2, n white of intensity pi.

    pi * integral_0^dt exp(-2 a s) [[1, s], [s, s^2]] ds; dt = inf gives the stationary one.
    """
    k = 2.0 * a
    if math.isinf(dt):
        return math.pi * np.array([[1.0 / k, 1.0 / k ** 2], [1.0 / k ** 2, 2.0 / k ** 3]])
    ekt = math.exp(-k * dt)
    I0 = (1.0 - ekt) / k
    I1 = (1.0 - ekt * (1.0 + k * dt)) / k ** 2
    I2 = (2.0 - ekt * (k * k * dt * dt + 2.0 * k * dt + 2.0)) / k ** 3
    return math.pi * np.array([[I0, I1], [I1, I2]])


class DrydenGust:
    """Seeded Dryden gust generator: ``sample()`` advances dt and returns [u_g v_g w_g] (m/s).

    The components are in the turbulence frame (``turbulence_to_ned``), not in body axes.

    The filter states start from their stationary distribution, so there is no warm-up transient.
    """

    def __init__(self, level: str, altitude: float, airspeed: float, dt: float, rng: np.random.Generator):
        if not airspeed > 0:
            raise ValueError(f"turbulence airspeed must be positive, got {airspeed}")
        self.sigma, self.L = low_altitude_dryden(level, altitude)
        self.rng = rng
        a = airspeed / self.L  # 1/s, break frequencies V/L
        # u: first-order Gauss-Markov, exact: x+ = phi x + sigma sqrt(1 - phi^2) xi
        self._phi_u = math.exp(-a[0] * dt)
        self._scale_u = self.sigma[0] * math.sqrt(1.0 - self._phi_u ** 2)
        self._x_u = self.sigma[0] * rng.standard_normal()
        # v, w: y = K (sqrt3 a x1 + (1 - sqrt3) a^2 x2), exact transition and noise covariance
        self._Phi, self._chol, self._out, self._x_vw = [], [], [], []
        for i in (1, 2):
            self._Phi.append(math.exp(-a[i] * dt) * np.array([[1.0, 0.0], [dt, 1.0]]))
            self._chol.append(np.linalg.cholesky(_cascade_covariance(a[i], dt)))
            K = self.sigma[i] * math.sqrt(self.L[i] / (math.pi * airspeed))
            self._out.append((K * np.array([math.sqrt(3.0) * a[i], (1.0 - math.sqrt(3.0)) * a[i] ** 2])).tolist())
            self._x_vw.append(np.linalg.cholesky(_cascade_covariance(a[i], math.inf)) @ rng.standard_normal(2))
        self.gust = self._output()

    def sample(self) -> np.ndarray:
        """Advance one period and return the gust [u_g v_g w_g] in m/s, turbulence frame."""
        xi = self.rng.standard_normal(5)  # [u, v v, w w]: the same numbers as drawing 1, 2, 2
        self._x_u = self._phi_u * self._x_u + self._scale_u * float(xi[0])
        for j in range(2):
            # ndarray.dot: the BLAS gemv of @, same bits, half its call overhead
            self._x_vw[j] = self._Phi[j].dot(self._x_vw[j]) + self._chol[j].dot(xi[1 + 2 * j:3 + 2 * j])
        self.gust = self._output()
        return self.gust

    def _output(self) -> np.ndarray:
        """[u_g v_g w_g] of the filter states, m/s (the 2-element dot products as plain float sums)."""
        (kv1, kv2), (kw1, kw2) = self._out
        (v1, v2), (w1, w2) = self._x_vw[0].tolist(), self._x_vw[1].tolist()
        return np.array([self._x_u, kv1 * v1 + kv2 * v2, kw1 * w1 + kw2 * w2])
