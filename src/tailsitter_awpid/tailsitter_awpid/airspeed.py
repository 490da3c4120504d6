"""Complementary airspeed filter: pitot-static Va blended with the measured ground speed.

The pitot's noise (0.2 m/s at 100 Hz in the sim's sensor model) fed straight into the
throttle PID's proportional term is throttle noise, and at the throttle's lower limit the
velocity-form PID rectifies it into a bias. The difference between airspeed and speed over
ground is the wind along the flight path, which changes slowly (the Dryden u-gust's break
frequency is V/L_u ~ 0.1 rad/s at 10 m); so it is low-passed, and the fast part of the
speed comes from the ground speed |v_body|, whose noise is four times smaller:

    d(k)     = d(k-1) + dt / (tau + dt) * ((Va_meas(k) - V_g(k)) - d(k-1))     (wind along the path)
    Va_hat(k) = V_g(k) + d(k)
"""
from __future__ import annotations


class ComplementaryAirspeed:
    """Va estimate (m/s) from the measured airspeed and ground speed; time constant ``tau_s`` (s)."""

    def __init__(self, tau_s: float, dt_s: float) -> None:
        self.dt_s = dt_s
        self.retune(tau_s)
        self.wind_along: float | None = None  # m/s, Va - V_g, low-passed

    def retune(self, tau_s: float) -> None:
        """A new time constant (s) from the next update on; the filter state is kept."""
        self.gain = self.dt_s / (tau_s + self.dt_s)

    def update(self, Va_meas: float, ground_speed: float) -> float:
        """One step: measured airspeed and |v_body| (m/s) -> filtered airspeed (m/s)."""
        difference = Va_meas - ground_speed
        if self.wind_along is None:
            self.wind_along = difference
        else:
            self.wind_along += self.gain * (difference - self.wind_along)
        return ground_speed + self.wind_along
