"""Per-phase guidance and outer loops: what the four PIDs track at each instant.

Each guidance object is built from its config, latches the start position/heading/altitude on
its first call and returns a :class:`Reference` in NED (position, velocity), as a reference
attitude quaternion (body FRD -> NED) and as speed and altitude. The outer loops that turn
position or altitude errors into an attitude reference live here too, so the PIDs only ever
see reference-minus-measurement errors.

:data:`GUIDANCE` maps each ``kind`` of the config's discriminated union to its class; a new
kind is one config model in ``config.Guidance`` plus one class here, registered in the table.
Every class is built as ``cls(cfg, gravity_mps2, dt_s)`` and implements
``reference(t, p_ned, v_ned, e, Va, alpha, wind) -> Reference``, one call per step
(``wind``: the controller's :class:`~.wind.WindEstimate`), and
``reconfigure(cfg)``: new setpoints, gains and limits of the same kind between two steps,
keeping the latches (start position, heading, profile state).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba.extending import register_jitable
from tailsitter_sim.jit import exact_jit

from .attitude import Quat, Vec3, from_euler, multiply, pitch_of, rotate, tilt_from_up, wrap_angle, yaw_of
from .config import (BackTransitionGuidance, FrontTransitionGuidance, HoverHoldGuidance, LandingGuidance,
                     ModeGuidance as GuidanceConfig, PitchLoop, RouteGuidance, TakeoffGuidance)
from .route import PathTracker, build_path
from .wind import WindEstimate


@dataclass(slots=True)
class Reference:
    """What the controller tracks at one instant (SI units, NED, body FRD -> NED quaternion).
    A value: read it, do not change it (not frozen: that would cost about 1 us per step)."""

    p_ned: Vec3  # m
    v_ned: Vec3  # m/s
    e: Quat  # reference attitude
    Va: float  # m/s, speed reference
    h: float  # m, altitude reference
    motor_cut: bool = False  # landing: throttle to its lower limit, adaptation off
    alpha_margin_rad: float = math.inf  # level flight: max_alpha_rad - the vane's alpha (rad; inf: no stall limiter)
    elevator_feedforward_rad: float = 0.0  # hover in wind: the elevator trim of the wind's pitching moment (rad)


@register_jitable
def upright(heading_rad: float) -> Quat:
    """Hover attitude: body x up (theta = 90 deg), belly (body z) facing ``heading_rad``."""
    return from_euler(0.0, math.pi / 2, heading_rad)


def hover_demand(gains: tuple[float, float], gravity: float, p_err_ne: tuple[float, float],
                 v_err_ne: tuple[float, float], max_tilt_rad: float,
                 feedforward_ne: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float]:
    """Demanded horizontal acceleration (m/s^2, NED north, east) of the hover position hold:
    a = a_ff + kp_pos * p_err + kd_pos * v_err (``gains`` = (kp_pos, kd_pos), 1/s^2, 1/s),
    |a| limited to g tan(max_tilt_rad); a_ff the wind feed-forward (-a_w, :class:`HoverGuidance`)."""
    kp, kd = gains
    an = feedforward_ne[0] + kp * p_err_ne[0] + kd * v_err_ne[0]
    ae = feedforward_ne[1] + kp * p_err_ne[1] + kd * v_err_ne[1]
    a_max = gravity * math.tan(max_tilt_rad)
    norm = math.hypot(an, ae)
    if norm > a_max:
        an, ae = an * a_max / norm, ae * a_max / norm
    return an, ae


@register_jitable
def hover_attitude(gravity: float, e_upright: Quat, demand_ne: tuple[float, float]) -> Quat:
    """Hover attitude of the demanded horizontal acceleration (NED north, east; m/s^2,
    :func:`hover_demand`): the thrust (body x) axis along (a - g), g = (0, 0, +g) NED, by the
    shortest rotation from ``e_upright`` (see :func:`upright`)."""
    an, ae = demand_ne
    n = math.sqrt(an * an + ae * ae + gravity * gravity)
    return multiply(tilt_from_up((an / n, ae / n, -gravity / n)), e_upright)


@register_jitable
def steer_heading(heading: float, line_ne: tuple[float, float], line_norm: float, min_norm: float, rate_rps: float,
                  dt: float) -> float:
    """Next hover heading reference (rad): the belly toward the line of the vector ``line_ne``
    (either direction along it, whichever is nearer), by at most ``rate_rps * dt``; held while
    the vector's norm ``line_norm`` (the caller's ``math.hypot(*line_ne)``: numba's hypot differs
    from CPython's in the last bit) is below ``min_norm``."""
    if line_norm < min_norm:
        return heading
    turn = wrap_angle(math.atan2(line_ne[1], line_ne[0]) - heading)
    if abs(turn) > math.pi / 2:  # the belly may face either way along the line
        turn = wrap_angle(turn + math.pi)
    step = rate_rps * dt
    return heading + min(step, max(-step, turn))


def climb_toward(target_m: float, h_ref: float, rate: float, accel: float) -> float:
    """Climb-rate command (m/s, up positive) toward ``target_m`` from ``h_ref`` (m) at up to
    ``rate``, slowing so that the motion ends exactly there (v^2 = 2 a d, ``accel`` m/s^2)."""
    to_go = target_m - h_ref
    speed = min(rate, math.sqrt(2.0 * accel * abs(to_go)))
    return math.copysign(speed, to_go)


def smoothstep(x: float) -> float:
    """3 x^2 - 2 x^3 on [0, 1] (0 before, 1 after): a ramp with zero slope at both ends."""
    x = min(1.0, max(0.0, x))
    return x * x * (3.0 - 2.0 * x)


HOVER_PARAMETERS = np.dtype([(name, np.float64) for name in ("gravity", "dt", "steer_min_norm", "steer_rate_rps",
                                                                 "elevator_trim_rad_per_mps2")])
"""The hover attitude kernel's copy of the config (one record, written by ``reconfigure``):
gravity (m/s^2), dt (s), the heading steering's norm threshold (m/s^2) and rate (rad/s; 0: the
heading is not steered), the wind's elevator trim (rad per m/s^2; 0: none)."""
HOVER_STATE = np.dtype([("heading", np.float64)] + [(f"upright{i}", np.float64) for i in range(4)])
"""The kernel's state (one record): the heading reference (rad) and its :func:`upright` attitude."""


@exact_jit
def _take_heading(state, heading):
    """Take the heading reference ``heading`` (rad) into the HOVER_STATE record and its upright
    attitude, recomputed only when the heading moves (six trigonometric calls a step otherwise)."""
    s = state[0]
    if heading != s.heading:
        s.heading = heading
        s.upright0, s.upright1, s.upright2, s.upright3 = upright(heading)


@exact_jit
def _hover_attitude(parameters, state, demand_n, demand_e, line_n, line_e, line_norm, a_n, a_e, e):
    """(e_ref, elevator trim in rad) of the hover: the heading steered along the line
    (line_n, line_e) of norm ``line_norm`` (:func:`steer_heading`), the attitude of the demand
    (demand_n, demand_e) about that heading (:func:`hover_attitude`), and the trim of the wind's
    push (a_n, a_e) on the belly, elevator_trim * (a_w . z_body) (m/s^2, NED; ``e`` the attitude)."""
    p, s = parameters[0], state[0]
    if p.steer_rate_rps > 0.0:
        _take_heading(state, steer_heading(s.heading, (line_n, line_e), line_norm, p.steer_min_norm,
                                           p.steer_rate_rps, p.dt))
    e_ref = hover_attitude(p.gravity, (s.upright0, s.upright1, s.upright2, s.upright3), (demand_n, demand_e))
    elevator = 0.0
    if p.elevator_trim_rad_per_mps2 > 0.0:
        zn, ze, _ = rotate(e, (0.0, 0.0, 1.0))  # the belly in NED
        elevator = p.elevator_trim_rad_per_mps2 * (a_n * zn + a_e * ze)
    return e_ref, elevator


class VerticalProfile:
    """Climb-rate reference with a bounded rate of change, integrated into an altitude reference.

    Starts at the measured altitude and climb rate, so a phase that begins moving (Table 5's
    5 m/s) gets a reference that first brings that motion to the commanded rate smoothly.
    """

    def __init__(self, h0: float, climb0: float, accel: float, dt: float) -> None:
        self.h = h0
        self.climb = climb0
        self.accel = accel
        self.dt = dt

    def advance(self, climb_cmd: float) -> tuple[float, float]:
        """Move the climb rate toward ``climb_cmd`` (m/s, up positive) and integrate; (h, hdot)."""
        dv = self.accel * self.dt
        self.climb += min(dv, max(-dv, climb_cmd - self.climb))
        self.h += self.climb * self.dt
        return self.h, self.climb


class HoverGuidance:
    """Hover (body x up): vertical profile + position hold, the part take-off and landing share.

    A subclass gives the climb-rate command of its kind (:meth:`_climb_command`) and may add a
    touchdown (:meth:`_touch_ground`, :meth:`_lean_limit`). The heading steering, the attitude of
    the demand and the elevator's wind trim are compiled (:func:`_hover_attitude`, IEEE-exact:
    the numbers of the same formulas in CPython) on a record of the config (HOVER_PARAMETERS)
    that :meth:`reconfigure` writes; every math.hypot stays in Python (numba's differs in the
    last bit), and so do the vertical profile and the subclasses' rules."""

    def __init__(self, cfg: TakeoffGuidance | LandingGuidance | HoverHoldGuidance, gravity: float, dt: float) -> None:
        self.cfg = cfg
        self.gravity = gravity
        self.dt = dt
        self.hold_ne: tuple[float, float] | None = getattr(cfg, "hold_position", None)  # None: latched
        self.profile: VerticalProfile | None = None
        self.h0: float | None = None  # m, the altitude at the first call
        self.motor_cut = False
        self.parameters = np.zeros(1, HOVER_PARAMETERS)
        self.state = np.zeros(1, HOVER_STATE)
        self.state[0]["heading"] = np.nan  # none yet: _steer takes outer.heading_rad
        self._steer(cfg.outer.heading_rad)
        self._write(cfg)

    @property
    def heading(self) -> float:
        """rad, where the belly faces (steered with heading_rate_rps > 0 or the weathervane)."""
        return float(self.state[0]["heading"])

    def _write(self, cfg: TakeoffGuidance | LandingGuidance | HoverHoldGuidance) -> None:
        """Take ``cfg``'s values: the position gains, the steering line and the kernel's record."""
        outer, p = cfg.outer, self.parameters[0]
        self.position_gains = outer.position_gains(self.gravity)  # (kp_pos, kd_pos)
        wind = outer.wind
        # the line the heading steers along: the demand, the wind's push (belly) or across it (span)
        if outer.heading_rate_rps > 0.0:
            self.steer_line, p["steer_min_norm"], p["steer_rate_rps"] = "demand", outer.heading_steer_accel_mps2, \
                outer.heading_rate_rps
        elif wind is not None and wind.weathervane != "off":
            self.steer_line, p["steer_min_norm"], p["steer_rate_rps"] = wind.weathervane, \
                wind.weathervane_min_accel_mps2, wind.weathervane_rate_rps
        else:
            self.steer_line, p["steer_min_norm"], p["steer_rate_rps"] = None, 0.0, 0.0
        p["elevator_trim_rad_per_mps2"] = 0.0 if wind is None else wind.elevator_trim_rad_per_mps2
        p["gravity"], p["dt"] = self.gravity, self.dt

    def reconfigure(self, cfg: TakeoffGuidance | LandingGuidance) -> None:
        """New values between two steps: a new ``outer.heading_rad`` becomes the heading
        reference at once; the vertical profile goes on from where it is, with the new rates."""
        if cfg.outer.heading_rad != self.cfg.outer.heading_rad:
            self._steer(cfg.outer.heading_rad)
        if self.profile is not None:
            self.profile.accel = cfg.climb_accel_mps2
        self.cfg = cfg
        self._write(cfg)

    def _steer(self, heading: float) -> None:
        """Take the heading reference ``heading`` (rad) and its upright attitude (:func:`_take_heading`)."""
        _take_heading(self.state, heading)

    def _climb_command(self, h_ref: float) -> float:
        """Climb-rate command (m/s, up positive) at the reference altitude ``h_ref`` (m)."""
        raise NotImplementedError

    def _touch_ground(self, h: float) -> None:
        """Latch :attr:`motor_cut` from the measured altitude ``h`` (m); hover alone never cuts."""

    def _watch(self, p_err_ne: tuple[float, float], wind_lean: float) -> None:
        """See this step's horizontal distance to the hold point (``p_err_ne``, m, NED north,
        east) and the lean the estimated wind takes (``wind_lean``, rad) before the climb-rate
        command; hover alone does not look."""

    def _lean_limit(self, h: float, limit: float, wind_lean: float) -> float:
        """Lean limit (rad) of the position hold at the measured altitude ``h`` (m), given the
        limit of the flight so far (``limit``, rad) and the lean the estimated wind takes
        (``wind_lean``, rad); hover alone keeps the limit."""
        return limit

    def _wind_lean_limit(self, wind_lean: float) -> float:
        """Lean limit (rad) before the touchdown rule: outer.max_tilt_rad, or with ``outer.wind``
        the lean the wind's acceleration needs (``wind_lean``, rad) plus the margin, within
        [max_tilt_rad, max_lean_rad]."""
        outer = self.cfg.outer
        if outer.wind is None:
            return outer.max_tilt_rad
        return min(outer.wind.max_lean_rad, max(outer.max_tilt_rad, wind_lean + outer.wind.lean_margin_rad))

    def _move_hold(self) -> None:
        """Move :attr:`hold_ne` before this step's position hold; hover alone keeps it."""

    def reference(self, t: float, p_ned: Vec3, v_ned: Vec3, e: Quat, Va: float, alpha: float,
                  wind: WindEstimate) -> Reference:
        """Reference at time ``t`` (s) from the measured NED position/velocity and the wind
        estimate (its aerodynamic acceleration ``wind.accel_ne``, m/s^2); one call per step.

        The air data ``Va`` (m/s) and ``alpha`` (rad) are not used in hover: near zero
        airspeed the vanes read noise."""
        cfg = self.cfg
        outer = cfg.outer
        h = -p_ned[2]
        if self.profile is None:
            if self.hold_ne is None:
                self.hold_ne = (p_ned[0], p_ned[1])
            self.h0 = h
            self.profile = VerticalProfile(h, -v_ned[2], cfg.climb_accel_mps2, self.dt)
        self._move_hold()
        hold_n, hold_e = self.hold_ne
        p_err, v_err = (hold_n - p_ned[0], hold_e - p_ned[1]), (-v_ned[0], -v_ned[1])
        a_w = wind.accel_ne if outer.wind is not None else (0.0, 0.0)
        wind_lean = math.atan(math.hypot(*a_w) / self.gravity)
        self._watch(p_err, wind_lean)
        h_ref, climb = self.profile.advance(self._climb_command(self.profile.h))
        self._touch_ground(h)
        share = outer.wind.feedforward if outer.wind is not None else 0.0
        feedforward = (-share * a_w[0], -share * a_w[1])
        tilt = self._lean_limit(h, self._wind_lean_limit(wind_lean), wind_lean)
        demand = hover_demand(self.position_gains, self.gravity, p_err, v_err, tilt, feedforward)
        steer_line = self.steer_line
        line = demand if steer_line == "demand" else (-a_w[1], a_w[0]) if steer_line == "span" else a_w
        # math.hypot in Python: numba's differs from CPython's in the last bit
        e_ref, elevator = _hover_attitude(self.parameters, self.state, demand[0], demand[1], line[0], line[1],
                                          math.hypot(*line), a_w[0], a_w[1], e)
        return Reference((hold_n, hold_e, -h_ref), (0.0, 0.0, -climb), e_ref, abs(climb), h_ref,
                         self.motor_cut, elevator_feedforward_rad=elevator)


class TakeoffHover(HoverGuidance):
    """Vertical climb to ``target_altitude_m`` over the latched start position."""

    def _climb_command(self, h_ref: float) -> float:
        cfg = self.cfg
        return climb_toward(cfg.target_altitude_m, h_ref, cfg.climb_rate_mps, cfg.climb_accel_mps2)


class HoverHold(HoverGuidance):
    """Hover at ``altitude_m`` (the start altitude if None) over a hold point that moves from
    the latched start toward ``target`` at ``approach_speed_mps`` (stays if None)."""

    def _climb_command(self, h_ref: float) -> float:
        cfg = self.cfg
        target = self.h0 if cfg.altitude_m is None else cfg.altitude_m
        return climb_toward(target, h_ref, cfg.climb_rate_mps, cfg.climb_accel_mps2)

    def _move_hold(self) -> None:
        target = self.cfg.target
        if target is None:
            return
        dn, de = target[0] - self.hold_ne[0], target[1] - self.hold_ne[1]
        dist = math.hypot(dn, de)
        step = self.cfg.approach_speed_mps * self.dt
        self.hold_ne = tuple(target) if dist <= step else (self.hold_ne[0] + dn * step / dist,
                                                           self.hold_ne[1] + de * step / dist)


class LandingHover(HoverGuidance):
    """Vertical descent over the latched start position: flare, stand up, cut the motor on contact."""

    def __init__(self, cfg: LandingGuidance, gravity: float, dt: float) -> None:
        super().__init__(cfg, gravity, dt)
        self.on_ground_steps = 0  # consecutive steps at or below the motor-cut altitude
        self.standing_up = False  # latched once below the stand-up altitude
        self.steady_steps = 0  # consecutive steps steady over the pad (touchdown_hold)
        self.wait_steps = 0  # steps held below touchdown_hold.altitude_m, waiting to be steady

    def _watch(self, p_err_ne: tuple[float, float], wind_lean: float) -> None:
        hold = self.cfg.touchdown_hold
        if hold is None:
            return
        gate = hold.max_wind_lean_rad
        if hold.max_wait_s is not None and self.wait_steps * self.dt >= hold.max_wait_s:
            gate = math.inf if hold.max_wind_lean_after_wait_rad is None else hold.max_wind_lean_after_wait_rad
        calm = wind_lean <= gate
        steady = calm and math.hypot(*p_err_ne) <= hold.max_offset_m
        self.steady_steps = self.steady_steps + 1 if steady else 0
        if not steady and not self.standing_up and self.profile.h <= hold.altitude_m:
            self.wait_steps += 1

    def _climb_command(self, h_ref: float) -> float:
        cfg = self.cfg
        blend = min(1.0, max(0.0, h_ref / cfg.flare_altitude_m))
        sink = cfg.touchdown_rate_mps + blend * (cfg.descent_rate_mps - cfg.touchdown_rate_mps)
        hold = cfg.touchdown_hold
        if hold is not None and not self.standing_up and self.steady_steps * self.dt < hold.steady_s:
            # not steady over the pad: stop at the hold altitude (v^2 = 2 a d), or where it is below it
            sink = min(sink, math.sqrt(2.0 * cfg.climb_accel_mps2 * max(0.0, h_ref - hold.altitude_m)))
        return -sink

    def _touch_ground(self, h: float) -> None:
        cfg = self.cfg
        self.on_ground_steps = self.on_ground_steps + 1 if h <= cfg.motor_cut_altitude_m else 0
        self.motor_cut = self.motor_cut or self.on_ground_steps >= cfg.motor_cut_confirm_steps

    def _lean_limit(self, h: float, limit: float, wind_lean: float) -> float:
        cfg = self.cfg
        tilt = limit
        upright_altitude = cfg.upright_altitude_m
        if cfg.upright_rate_rps is not None:  # take the wind's lean off in time
            stand_up_s = max(0.0, wind_lean - cfg.upright_max_tilt_rad) / cfg.upright_rate_rps
            upright_altitude = max(upright_altitude, cfg.touchdown_rate_mps * stand_up_s)
        self.standing_up = self.standing_up or h < upright_altitude  # latched: drifting lowers the wind's lean
        if self.standing_up:
            tilt = min(tilt, self.cfg.upright_max_tilt_rad)  # stand up for the touchdown
        return tilt


LEVEL_FIELDS = ("airspeed_mps", "theta_trim_rad", "max_pitch_offset_rad", "max_alpha_rad", "kp_psi",
                "max_bank_rad", "kp_h", "kd_h", "kp_Va", "speed_weight", "kp_balance", "kd_balance", "ki_speed",
                "max_speed_integral_rad")
"""The config fields the level flight's compiled loops read (0 where a kind has none)."""
LEVEL_PARAMETERS = np.dtype([(name, np.float64) for name in LEVEL_FIELDS]
                            + [(name, np.float64) for name in ("airspeed_sq", "pitch_gain", "energy_balance",
                                                               "gravity", "dt")])
"""The compiled loops' copy of the config (one record, written by ``reconfigure``): LEVEL_FIELDS,
then airspeed_mps ** 2 (CPython's power: numba's x ** 2 is x * x, which differs in the last bit),
the pitch filter's gain dt / (pitch_filter_s + dt) (1 = no filter), 1.0 for the energy balance
(TECS) or 0.0 for the kp_h loop, gravity (m/s^2) and dt (s)."""
LEVEL_STATE = np.dtype([("pitch_offset", np.float64), ("speed_integral", np.float64)])
"""The loops' state (one record): the low-passed pitch offset (rad; nan before the first step)
and the speed integral of (Va - Va_ref) dt (m)."""


@exact_jit
def _pitch_offset(parameters, state, h_err, hdot, Va):
    """Pitch offset (rad) from the altitude error (m), climb rate (m/s) and airspeed (m/s): the
    energy balance (config.EnergyBalance, advancing the speed integral), or kp_h h_err - kd_h
    hdot - kp_Va (Va_ref - Va) (config.CruiseGuidance: a speed deficit lowers the nose)."""
    p, s = parameters[0], state[0]
    if p.energy_balance == 0.0:
        return p.kp_h * h_err - p.kd_h * hdot - p.kp_Va * (p.airspeed_mps - Va)
    w = p.speed_weight
    kinetic_err = (p.airspeed_sq - Va * Va) / (2.0 * p.gravity)  # m
    balance_err = (2.0 - w) * h_err - w * kinetic_err
    offset = p.kp_balance * balance_err - p.kd_balance * (2.0 - w) * hdot
    if p.ki_speed > 0.0:  # too fast for long: nose up (the surplus goes into height)
        bound = p.max_speed_integral_rad / p.ki_speed  # m: no windup beyond the limit
        s.speed_integral = min(bound, max(-bound, s.speed_integral + p.dt * (Va - p.airspeed_mps)))
        offset += p.ki_speed * s.speed_integral
    return offset


@exact_jit
def _pitch_reference(parameters, state, h_ref, h, hdot, Va, e, alpha):
    """theta_ref (rad) of the longitudinal loop (config.PitchLoop): trim plus the limited,
    low-passed :func:`_pitch_offset`, never above theta + max_alpha_rad - alpha (the stall limiter)."""
    p, s = parameters[0], state[0]
    pitch_offset = _pitch_offset(parameters, state, h_ref - h, hdot, Va)
    pitch_offset = min(p.max_pitch_offset_rad, max(-p.max_pitch_offset_rad, pitch_offset))
    if np.isnan(s.pitch_offset):
        s.pitch_offset = pitch_offset
    else:
        s.pitch_offset += p.pitch_gain * (pitch_offset - s.pitch_offset)
    theta_ref = p.theta_trim_rad + s.pitch_offset
    return min(theta_ref, pitch_of(e) + p.max_alpha_rad - alpha)  # stall limiter


@exact_jit
def _cruise_reference(parameters, state, t, t0, pn0, pe0, h_ref, psi_ref, h, hdot, Va, e, alpha):
    """(p_ref, v_ref, e_ref) of the straight-and-level cruise along psi_ref from (pn0, pe0) at
    t0 (NED, m, s), at h_ref (m): the pitch of :func:`_pitch_reference`, the bank
    kp_psi wrap(psi_ref - psi) (limited)."""
    p = parameters[0]
    psi = yaw_of(e)
    theta_ref = _pitch_reference(parameters, state, h_ref, h, hdot, Va, e, alpha)
    phi_ref = min(p.max_bank_rad, max(-p.max_bank_rad, p.kp_psi * wrap_angle(psi_ref - psi)))
    e_ref = from_euler(phi_ref, theta_ref, psi_ref)
    vn, ve = p.airspeed_mps * math.cos(psi_ref), p.airspeed_mps * math.sin(psi_ref)
    return (pn0 + vn * (t - t0), pe0 + ve * (t - t0), -h_ref), (vn, ve, 0.0), e_ref


class CruiseHoldGuidance:
    """Straight and level cruise: airspeed, start altitude and start heading held; the pitch
    offset kp_h (h_ref - h) - kd_h hdot - kp_Va (Va_ref - Va) (:func:`_pitch_offset`).

    The loops are compiled (:func:`_cruise_reference`, IEEE-exact: the numbers of the same
    formulas in CPython); their config is a record (LEVEL_PARAMETERS) that :meth:`reconfigure`
    writes, their state another (LEVEL_STATE)."""

    ENERGY_BALANCE = False  # the pitch offset's loop: the kp_h loop, or TECS's energy balance

    def __init__(self, cfg: PitchLoop, gravity: float, dt: float) -> None:
        self.cfg = cfg
        self.dt = dt
        self.gravity = gravity
        self.start: tuple[float, Vec3, float, float] | None = None  # t0, p0, h0, psi0
        self.speed_before: float | None = None  # m/s, the track's speed until an airspeed change
        self.parameters = np.zeros(1, LEVEL_PARAMETERS)
        self.state = np.zeros(1, LEVEL_STATE)
        self.state[0]["pitch_offset"] = np.nan  # none yet
        self.reconfigure(cfg)

    def reconfigure(self, cfg: PitchLoop) -> None:
        """New values between two steps; the latched start altitude and heading, the pitch
        offset and the speed integral are kept, and after a new ``airspeed_mps`` the reference
        position goes on along the track from where it is at the next step (no jump)."""
        if self.start is not None and self.speed_before is None and cfg.airspeed_mps != self.cfg.airspeed_mps:
            self.speed_before = self.cfg.airspeed_mps
        self.cfg = cfg
        p = self.parameters[0]
        for name in LEVEL_FIELDS:
            p[name] = getattr(cfg, name, 0.0)
        p["airspeed_sq"] = cfg.airspeed_mps ** 2
        p["pitch_gain"] = self.dt / (cfg.pitch_filter_s + self.dt)  # 1 = no filter
        p["energy_balance"] = 1.0 if self.ENERGY_BALANCE else 0.0
        p["gravity"], p["dt"] = self.gravity, self.dt

    def reference(self, t: float, p_ned: Vec3, v_ned: Vec3, e: Quat, Va: float, alpha: float,
                  wind: WindEstimate) -> Reference:
        """Reference at time ``t`` (s) from the measured NED position/velocity, attitude, the
        (filtered) airspeed ``Va`` (m/s) and the vane's angle of attack ``alpha`` (rad), both
        relative to the air, gusts included."""
        if self.start is None:
            self.start = (t, p_ned, -p_ned[2], yaw_of(e))
        elif self.speed_before is not None:  # re-anchor the track where the old speed took it
            t0, p0, h_ref, psi_ref = self.start
            run = self.speed_before * (t - t0)
            self.start = (t, (p0[0] + run * math.cos(psi_ref), p0[1] + run * math.sin(psi_ref), p0[2]), h_ref, psi_ref)
            self.speed_before = None
        t0, p0, h_ref, psi_ref = self.start
        p_ref, v_ref, e_ref = _cruise_reference(self.parameters, self.state, t, t0, p0[0], p0[1], h_ref, psi_ref,
                                                -p_ned[2], -v_ned[2], Va, e, alpha)
        cfg = self.cfg
        return Reference(p_ref, v_ref, e_ref, cfg.airspeed_mps, h_ref, alpha_margin_rad=cfg.max_alpha_rad - alpha)

    def pitch_reference(self, h_ref: float, h: float, hdot: float, Va: float, e: Quat, alpha: float) -> float:
        """theta_ref (rad) of the longitudinal loop (config.PitchLoop, :func:`_pitch_reference`)
        for the altitude reference ``h_ref`` (m) at the measured altitude ``h`` (m), climb rate
        ``hdot`` (m/s), airspeed ``Va`` (m/s), attitude ``e`` and angle of attack ``alpha`` (rad)."""
        return _pitch_reference(self.parameters, self.state, h_ref, h, hdot, Va, e, alpha)


class TECSCruise(CruiseHoldGuidance):
    """Cruise by total-energy control: the pitch offset flies the energy balance (config.
    EnergyBalance); the throttle channel tracks the total energy (error signal ``E``)."""

    ENERGY_BALANCE = True


class RouteFollowing(TECSCruise):
    """Level flight along a waypoint route (config.RouteGuidance): the cruise's total-energy
    pitch loop at the route's altitude, L1 lateral guidance on the path of route.py."""

    def __init__(self, cfg: RouteGuidance, gravity: float, dt: float) -> None:
        super().__init__(cfg, gravity, dt)
        self.path = PathTracker(build_path(cfg.waypoints))

    def reference(self, t: float, p_ned: Vec3, v_ned: Vec3, e: Quat, Va: float, alpha: float,
                  wind: WindEstimate) -> Reference:
        """Reference at time ``t`` (s); the course is over the ground (the measured NED
        velocity), so the wind estimate is not needed."""
        cfg = self.cfg
        theta_ref = self.pitch_reference(cfg.altitude_m, -p_ned[2], -v_ned[2], Va, e, alpha)
        point = self.path.update((p_ned[0], p_ned[1]))
        ground = math.hypot(v_ned[0], v_ned[1])
        chi = math.atan2(v_ned[1], v_ned[0])
        # L1: eta between the velocity and the line to the reference point L1 ahead on the path
        eta = wrap_angle(point.course - chi) - math.asin(max(-1.0, min(1.0, point.cross_track / cfg.l1_distance_m)))
        eta = max(-math.pi / 2, min(math.pi / 2, eta))
        accel = ground * ground * (point.curvature + 2.0 * math.sin(eta) / cfg.l1_distance_m)
        phi_ref = max(-cfg.max_bank_rad, min(cfg.max_bank_rad, math.atan(accel / self.gravity)))
        psi_ref = yaw_of(e) + max(-cfg.max_yaw_lead_rad, min(cfg.max_yaw_lead_rad, eta))
        e_ref = from_euler(phi_ref, theta_ref, psi_ref)
        vn, ve = cfg.airspeed_mps * math.cos(point.course), cfg.airspeed_mps * math.sin(point.course)
        return Reference((*point.nearest, -cfg.altitude_m), (vn, ve, 0.0), e_ref, cfg.airspeed_mps, cfg.altitude_m,
                         alpha_margin_rad=cfg.max_alpha_rad - alpha)


class PitchTransition:
    """A timed pitch change at constant heading, wings level, holding the start altitude: the
    front transition (hover -> level) and the back transition (level -> hover). The pitch
    reference goes from ``theta0`` to ``theta1`` along a smoothstep over ``duration`` s; the
    position reference is the vehicle's projection on the line along the heading through the
    start (so its error is the cross-track), held by a tilt about the heading axis
    (config.TransitionLateralLoop); no speed is tracked (the speed reference is the measured
    airspeed): the throttle holds the altitude."""

    def __init__(self, cfg: FrontTransitionGuidance | BackTransitionGuidance, gravity: float, dt: float) -> None:
        self.cfg = cfg
        self.start: tuple | None = None  # t0, p0, theta0, theta1, heading, duration

    def reconfigure(self, cfg: FrontTransitionGuidance | BackTransitionGuidance) -> None:
        """Between two steps: a transition's fields are fixed in flight (no live fields); the
        latched start is kept."""
        self.cfg = cfg

    def _latch(self, t: float, p_ned: Vec3, e: Quat) -> tuple[float, float, float, float]:
        """(theta0, theta1, heading, duration) of this transition, latched at the start."""
        raise NotImplementedError

    def _shape(self, x: float) -> float:
        """The schedule's progress (0..1) at the time fraction ``x``: a smoothstep by default."""
        return smoothstep(x)

    def reference(self, t: float, p_ned: Vec3, v_ned: Vec3, e: Quat, Va: float, alpha: float,
                  wind: WindEstimate) -> Reference:
        """Reference at time ``t`` (s) from the measured NED position/velocity and attitude; the
        airspeed ``Va`` is passed through, the wind estimate is not used."""
        if self.start is None:
            self.start = (t, p_ned, *self._latch(t, p_ned, e))
        t0, p0, theta0, theta1, heading, duration = self.start
        theta = theta0 + (theta1 - theta0) * self._shape((t - t0) / duration)
        dn, de = math.cos(heading), math.sin(heading)
        rn, re = p_ned[0] - p0[0], p_ned[1] - p0[1]
        along, cross = rn * dn + re * de, -rn * de + re * dn  # cross: m right of the line
        speed, cross_rate = v_ned[0] * dn + v_ned[1] * de, -v_ned[0] * de + v_ned[1] * dn
        cfg, limit = self.cfg, self.cfg.max_lateral_tilt_rad
        beta = max(-limit, min(limit, -(cfg.lateral_kp * cross + cfg.lateral_kd * cross_rate)))
        s = math.sin(beta / 2.0)
        tilt = (math.cos(beta / 2.0), s * dn, s * de, 0.0)  # about the horizontal heading axis
        return Reference((p0[0] + along * dn, p0[1] + along * de, p0[2]), (speed * dn, speed * de, 0.0),
                         multiply(tilt, from_euler(0.0, theta, heading)), Va, -p0[2])


class FrontTransition(PitchTransition):
    """Hover -> level flight (config.FrontTransitionGuidance): 90 deg -> end_pitch_rad."""

    def _latch(self, t, p_ned, e):
        cfg = self.cfg
        return (math.pi / 2, cfg.end_pitch_rad, cfg.heading_rad, cfg.pitch_over_s)

    def _shape(self, x: float) -> float:
        # ease-in x^2: slow while the thrust still carries the weight near the vertical, fastest
        # at the end, where the thrust's forward part accelerates at about g until the wing flies
        x = min(1.0, max(0.0, x))
        return x * x


class BackTransition(PitchTransition):
    """Level flight -> hover (config.BackTransitionGuidance): the latched pitch -> 90 deg +
    brake_pitch_rad, at the latched heading."""

    def _latch(self, t, p_ned, e):
        cfg = self.cfg
        return (pitch_of(e), math.pi / 2 + cfg.brake_pitch_rad, yaw_of(e), cfg.pitch_up_s)


GUIDANCE: dict[str, type[HoverGuidance] | type[CruiseHoldGuidance] | type[PitchTransition]] = {
    "takeoff": TakeoffHover,
    "landing": LandingHover,
    "hover": HoverHold,
    "cruise": CruiseHoldGuidance,
    "cruise_tecs": TECSCruise,
    "route": RouteFollowing,
    "front_transition": FrontTransition,
    "back_transition": BackTransition,
}
"""Guidance class of each ``kind`` of the config's discriminated union (config.Guidance)."""


def make_guidance(cfg: GuidanceConfig, gravity: float, dt: float):
    """The guidance object of ``cfg.kind``, built as ``cls(cfg, gravity (m/s^2), dt (s))``."""
    return GUIDANCE[cfg.kind](cfg, gravity, dt)
