"""Per-phase guidance and outer loops: what the four PIDs track at each instant.

Each guidance object is built from its config, latches the start position/heading/altitude on
its first call and returns a :class:`Reference` in NED (position, velocity), as a reference
attitude quaternion (body FRD -> NED) and as speed and altitude. The outer loops that turn
position or altitude errors into an attitude reference live here too, so the PIDs only ever
see reference-minus-measurement errors.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tailsitter_sim.frames import quaternion_from_euler

from .attitude import quaternion_from_axes, wrap_angle, yaw_of
from .config import CruiseGuidance, HoverOuterLoop, LandingGuidance, TakeoffGuidance


@dataclass(frozen=True)
class Reference:
    """What the controller tracks at one instant (SI units, NED / body FRD -> NED quaternion)."""

    p_ned: np.ndarray  # (3,) m
    v_ned: np.ndarray  # (3,) m/s
    e: np.ndarray  # (4,) reference attitude quaternion
    Va: float  # m/s, speed reference
    h: float  # m, altitude reference
    motor_cut: bool = False  # landing: throttle to its lower limit, adaptation off


def hover_attitude(
    outer: HoverOuterLoop, gravity: float, p_err_ne: np.ndarray, v_err_ne: np.ndarray
) -> np.ndarray:
    """Hover outer loop: horizontal position/velocity errors (NED north, east) -> attitude.

    The thrust (body x) axis is tilted along the demanded horizontal acceleration
    a = kp_pos * p_err + kd_pos * v_err (limited to g * tan(max_tilt)); the belly (body z)
    faces ``heading_rad`` in the horizontal plane.
    """
    a = outer.kp_pos * p_err_ne + outer.kd_pos * v_err_ne
    a_max = gravity * math.tan(outer.max_tilt_rad)
    norm = math.hypot(a[0], a[1])
    if norm > a_max:
        a = a * (a_max / norm)
    x_axis = np.array([a[0], a[1], -gravity])  # thrust along (a - g), g = (0, 0, +g) in NED
    z_hint = np.array([math.cos(outer.heading_rad), math.sin(outer.heading_rad), 0.0])
    return quaternion_from_axes(x_axis, z_hint)


class VerticalProfile:
    """Climb-rate reference with a bounded rate of change, integrated into an altitude reference."""

    def __init__(self, h0: float, accel: float, dt: float) -> None:
        self.h = h0
        self.climb = 0.0
        self.accel = accel
        self.dt = dt

    def advance(self, climb_cmd: float) -> tuple[float, float]:
        """Move the climb rate toward ``climb_cmd`` (m/s, up positive) and integrate; (h, hdot)."""
        dv = self.accel * self.dt
        self.climb += min(dv, max(-dv, climb_cmd - self.climb))
        self.h += self.climb * self.dt
        return self.h, self.climb


class HoverGuidance:
    """Take-off or landing in hover (body x up): vertical profile + position hold."""

    def __init__(self, cfg: TakeoffGuidance | LandingGuidance, gravity: float, dt: float) -> None:
        self.cfg = cfg
        self.gravity = gravity
        self.dt = dt
        self.hold_ne: np.ndarray | None = None
        self.profile: VerticalProfile | None = None
        self.motor_cut = False

    def _climb_command(self, h_ref: float, h: float) -> float:
        cfg = self.cfg
        if isinstance(cfg, TakeoffGuidance):
            # decelerate so that the climb ends exactly at the target (v^2 = 2 a d)
            to_go = max(0.0, cfg.target_altitude_m - h_ref)
            return min(cfg.climb_rate_mps, math.sqrt(2.0 * cfg.climb_accel_mps2 * to_go))
        blend = min(1.0, max(0.0, h_ref / cfg.flare_altitude_m))
        return -(cfg.touchdown_rate_mps + blend * (cfg.descent_rate_mps - cfg.touchdown_rate_mps))

    def reference(self, t: float, p_ned: np.ndarray, v_ned: np.ndarray, e: np.ndarray) -> Reference:
        """Reference at time ``t`` (s) from the measured NED position/velocity; one call per step."""
        cfg = self.cfg
        h = -p_ned[2]
        if self.profile is None:
            self.hold_ne = p_ned[:2].copy()
            self.profile = VerticalProfile(h, cfg.climb_accel_mps2, self.dt)
        h_ref, climb = self.profile.advance(self._climb_command(self.profile.h, h))
        if isinstance(cfg, LandingGuidance) and h <= cfg.motor_cut_altitude_m:
            self.motor_cut = True
        e_ref = hover_attitude(cfg.outer, self.gravity, self.hold_ne - p_ned[:2], -v_ned[:2])
        p_ref = np.array([self.hold_ne[0], self.hold_ne[1], -h_ref])
        v_ref = np.array([0.0, 0.0, -climb])
        return Reference(p_ref, v_ref, e_ref, abs(climb), h_ref, self.motor_cut)


class CruiseHoldGuidance:
    """Straight and level cruise: airspeed, start altitude and start heading held."""

    def __init__(self, cfg: CruiseGuidance) -> None:
        self.cfg = cfg
        self.start: tuple[float, np.ndarray, float, float] | None = None  # t0, p0, h0, psi0

    def reference(self, t: float, p_ned: np.ndarray, v_ned: np.ndarray, e: np.ndarray) -> Reference:
        """Reference at time ``t`` (s) from the measured NED position/velocity and attitude."""
        cfg = self.cfg
        psi = yaw_of(e)
        if self.start is None:
            self.start = (t, p_ned.copy(), -p_ned[2], psi)
        t0, p0, h_ref, psi_ref = self.start
        h, hdot = -p_ned[2], -v_ned[2]
        pitch_offset = cfg.kp_h * (h_ref - h) - cfg.kd_h * hdot
        pitch_offset = min(cfg.max_pitch_offset_rad, max(-cfg.max_pitch_offset_rad, pitch_offset))
        phi_ref = min(cfg.max_bank_rad, max(-cfg.max_bank_rad, cfg.kp_psi * wrap_angle(psi_ref - psi)))
        e_ref = quaternion_from_euler(phi_ref, cfg.theta_trim_rad + pitch_offset, psi_ref)
        track = np.array([math.cos(psi_ref), math.sin(psi_ref), 0.0])
        v_ref = cfg.airspeed_mps * track
        p_ref = p0 + v_ref * (t - t0)
        p_ref[2] = -h_ref
        return Reference(p_ref, v_ref, e_ref, cfg.airspeed_mps, h_ref)
