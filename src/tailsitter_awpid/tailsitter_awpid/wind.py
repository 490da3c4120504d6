"""Wind estimation from what the vehicle measures: two observers, one per flight regime.

Both return a :class:`WindEstimate` each step: the wind (NED, m/s, where the air moves to)
and the horizontal aerodynamic acceleration the air puts on the vehicle (NED, m/s^2).

- :class:`AirDataWind` (cruise): the air-relative velocity from the pitot-static airspeed and
  the vanes, rotated into NED, subtracted from the inertial velocity (the wind triangle):

      v_air_body = Va (cos(alpha) cos(beta), sin(beta), sin(alpha) cos(beta))      (B&M 2.7)
      w_ned      = v_ned - R(e) v_air_body,  low-passed with time constant ``filter_s``

- :class:`HoverForceWind` (take-off, landing): near zero airspeed a real pitot and real vanes
  read noise (2 m/s is 2.4 Pa of dynamic pressure), so the air data is not used. The
  observable is the force the air puts on the vehicle, seen in the lean it takes to hold
  position: the thrust acts along body x (b, in NED), so what the measured velocity does
  beyond gravity and f b (f the specific thrust, m/s^2) is the aerodynamic acceleration a_w.
  A second-order observer per axis (no differentiation of the noisy velocity); the vertical
  axis estimates f (the throttle moves it; its aerodynamic part, 0.054 V^2 N, goes into f),
  the horizontal ones a_w:

      v_hat_h' = f_hat b_h + a_w_hat + 2 w0 (v_h - v_hat_h),  a_w_hat' = w0^2 (v_h - v_hat_h)
      v_hat_d' = g + f_hat b_d + 2 w0 (v_d - v_hat_d),        f_hat'   = w0^2 (v_d - v_hat_d) / b_d

  w0 = 1 / filter_s (a double pole). Taking f = g / cos(tilt) instead (thrust = weight) is
  wrong while the throttle accelerates the vehicle vertically (the landing first stops a
  5 m/s climb at 3 m/s^2): the error f b_h reads as wind, the lean that cancels it raises it,
  and the loop ran away (tilt 100 deg at 5 s, landing seed 13).

  The wind follows from the hover drag, |a_w| = k |w|^2 (k = ``hover_drag_per_mass_per_m``,
  0.3 /m for the vbat's broadside: 0.45 N per (m/s)^2 over 1.5 kg): w = a_w / |a_w| *
  sqrt(|a_w| / k), horizontal (its vertical part is not observable this way).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tailsitter_sim.jit import exact_jit

from .attitude import Quat, Vec3, rotate
from .config import WindEstimator as WindEstimatorConfig


@dataclass(slots=True)
class WindEstimate:
    """One step's estimate: ``wind_ned`` (m/s, NED, the direction the air moves to) and
    ``accel_ne`` (m/s^2, north, east: the horizontal aerodynamic acceleration on the vehicle).
    A value: read it, do not change it (not frozen: a frozen dataclass costs about 0.5 us a
    step to build)."""

    wind_ned: Vec3
    accel_ne: tuple[float, float]


class AirDataWind:
    """Wind triangle from the measured air data and inertial velocity, low-passed (cruise)."""

    def __init__(self, cfg: WindEstimatorConfig, gravity: float, dt: float) -> None:
        self.gain = dt / (cfg.filter_s + dt)
        self.wind: Vec3 | None = None

    def update(self, v_ned: Vec3, e: Quat, air_data: tuple[float, float, float]) -> WindEstimate:
        """Measured NED velocity (m/s), attitude (body -> NED) and [Va alpha beta] (m/s, rad)."""
        Va, alpha, beta = air_data
        ca, cb = math.cos(alpha), math.cos(beta)
        an, ae, ad = rotate(e, (Va * ca * cb, Va * math.sin(beta), Va * math.sin(alpha) * cb))
        raw = (v_ned[0] - an, v_ned[1] - ae, v_ned[2] - ad)
        if self.wind is None:
            self.wind = raw
        else:
            gain, (wn, we, wd) = self.gain, self.wind
            self.wind = (wn + gain * (raw[0] - wn), we + gain * (raw[1] - we), wd + gain * (raw[2] - wd))
        return WindEstimate(self.wind, (0.0, 0.0))


HOVER_OBSERVER = np.dtype([(name, np.float64) for name in ("l1", "l2", "gravity", "dt", "v_hat_n", "v_hat_e",
                                                               "v_hat_d", "thrust", "accel_n", "accel_e")])
"""The hover observer's gains 2 w0 and w0^2, gravity (m/s^2), dt (s), and its state (one record):
v_hat (m/s, NED; nan until the first step latches it), the specific thrust f_hat (m/s^2) and
a_w_hat (m/s^2, north, east)."""


@exact_jit
def _hover_observer_step(o, vn, ve, vd, e):
    """One Euler step of the hover observer (module docstring) on the record ``o`` from the
    measured NED velocity (m/s) and attitude ``e`` (body -> NED); returns a_w_hat (north, east).
    The first step latches v_hat to the measurement and f_hat to the thrust that holds gravity."""
    s = o[0]
    bn, be, bd = rotate(e, (1.0, 0.0, 0.0))
    bd = min(bd, -0.5)  # body x down component, kept below -0.5 (beyond 60 deg of tilt the model is void)
    if np.isnan(s.v_hat_n):
        s.v_hat_n, s.v_hat_e, s.v_hat_d = vn, ve, vd
        s.thrust = s.gravity / -bd
    hn, he, hd, an, ae, f = s.v_hat_n, s.v_hat_e, s.v_hat_d, s.accel_n, s.accel_e, s.thrust
    i_n, i_e, i_d = vn - hn, ve - he, vd - hd  # innovations
    dt, l1, l2 = s.dt, s.l1, s.l2
    s.v_hat_n = hn + dt * (f * bn + an + l1 * i_n)
    s.v_hat_e = he + dt * (f * be + ae + l1 * i_e)
    s.v_hat_d = hd + dt * (s.gravity + f * bd + l1 * i_d)
    s.accel_n, s.accel_e = an + dt * l2 * i_n, ae + dt * l2 * i_e
    s.thrust = f + dt * l2 * i_d / bd  # sinking faster than predicted: less thrust
    return s.accel_n, s.accel_e


class HoverForceWind:
    """Disturbance observer on the hover dynamics (module docstring): the specific thrust f
    along body x from the vertical axis, the aerodynamic acceleration a_w from the horizontal ones.
    Its step is compiled (:func:`_hover_observer_step`, on the record HOVER_OBSERVER); the wind
    speed from |a_w| stays in Python (math.hypot: numba's differs from CPython's in the last bit)."""

    def __init__(self, cfg: WindEstimatorConfig, gravity: float, dt: float) -> None:
        w0 = 1.0 / cfg.filter_s
        self.k = cfg.hover_drag_per_mass_per_m
        self.observer = np.zeros(1, HOVER_OBSERVER)
        o = self.observer[0]
        o["l1"], o["l2"], o["gravity"], o["dt"] = 2.0 * w0, w0 * w0, gravity, dt
        o["v_hat_n"] = np.nan  # latched from the first measurement (with f_hat)

    def update(self, v_ned: Vec3, e: Quat, air_data: tuple[float, float, float]) -> WindEstimate:
        """Measured NED velocity (m/s) and attitude (body -> NED); the air data is not used."""
        an, ae = _hover_observer_step(self.observer, v_ned[0], v_ned[1], v_ned[2], e)
        a = math.hypot(an, ae)
        speed = math.sqrt(a / self.k)  # |a_w| = k |w|^2
        scale = speed / a if a > 0.0 else 0.0
        return WindEstimate((an * scale, ae * scale, 0.0), (an, ae))


WIND_ESTIMATORS = {"air_data": AirDataWind, "hover_force": HoverForceWind}
"""Estimator class of each ``controller.wind.source``."""


def make_wind_estimator(cfg: WindEstimatorConfig, gravity: float, dt: float):
    """The estimator of ``cfg.source``, built as ``cls(cfg, gravity (m/s^2), dt (s))``."""
    return WIND_ESTIMATORS[cfg.source](cfg, gravity, dt)
