"""A fixed-gain PID cruise controller: the ROS-free core of the example (no adaptation, no
identifier: the sensitivity is accepted and ignored).

``FixedPidController(config, airspeed_mps, theta_trim_rad, initial_command, dt_s).step(t, x13,
sensitivity, air_data, specific_force)`` returns a :class:`FixedPidOutput` (command, reference, gains,
events): the ``tailsitter_bringup.command_source.CommandSource`` protocol, so the in-process
loop flies it like the AWPID. :func:`from_phase` is its ``CommandSourceFactory``: the gains
come from ``fixed_pid.yaml`` beside this file, the setpoints from the phase's
``controller.guidance`` (a cruise phase), u(-1) from the flight. Units: rad, m, m/s, s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field

from tailsitter_awpid.config import LevelFlight
from tailsitter_sim.frames import (INPUT_NAMES, euler_from_quaternion, quaternion_from_euler,
                                   rotation_body_to_ned)

GAINS_FILE = Path(__file__).with_name("fixed_pid.yaml")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class OuterLoops(_Strict):
    """theta_ref and phi_ref from the altitude, airspeed and heading errors (fixed_pid.yaml)."""

    kp_h: float = Field(ge=0, description="rad/m")
    kd_h: float = Field(ge=0, description="rad s/m")
    kp_Va: float = Field(ge=0, description="rad per m/s")
    max_pitch_offset_rad: float = Field(gt=0)
    max_alpha_rad: float = Field(gt=0, description="stall limiter: theta_ref <= theta + this - alpha")
    kp_psi: float = Field(ge=0, description="rad/rad")
    max_bank_rad: float = Field(gt=0)


class Channel(_Strict):
    """u = u(-1) + kp e + ki integral(e dt) + kd de/dt, limited (units in fixed_pid.yaml)."""

    kp: float
    ki: float
    kd: float
    limits: tuple[float, float]
    rate_weight: float = Field(0.0, description="s, weight of the body rate in an attitude error")
    altitude_weight: float = Field(0.0, description="m/s per m, altitude in the throttle's error")


class Channels(_Strict):
    delta_a: Channel
    delta_e: Channel
    delta_t: Channel
    delta_r: Channel

    def ordered(self) -> list[Channel]:
        return [getattr(self, name) for name in INPUT_NAMES]


class FixedPidConfig(_Strict):
    outer: OuterLoops
    channels: Channels


def load_config(path: Path = GAINS_FILE) -> FixedPidConfig:
    """The gains file, validated (pydantic's ValidationError names a bad key)."""
    return FixedPidConfig.model_validate(yaml.safe_load(Path(path).read_text()))


def _limit(value: float, bound: float) -> float:
    return min(bound, max(-bound, value))


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


@dataclass(frozen=True)
class FixedPidOutput:
    """command (4,) u(k); reference (13,) tracked x13; gains (4, 3) kp ki kd per channel as
    per-sample gains (ki dt, kd / dt: the convention of the recording's awpid/gains)."""

    command: np.ndarray
    reference: np.ndarray
    gains: np.ndarray
    events: tuple[str, ...] = ()


class FixedPidController:
    """Hold ``airspeed_mps``, the first step's altitude and heading, with fixed gains."""

    def __init__(self, config: FixedPidConfig, airspeed_mps: float, theta_trim_rad: float,
                 initial_command: np.ndarray, dt_s: float) -> None:
        self.config = config
        self.airspeed_mps, self.theta_trim_rad, self.dt_s = airspeed_mps, theta_trim_rad, dt_s
        self.u0 = np.array(initial_command, dtype=np.float64)
        self.channels = config.channels.ordered()
        self.integral = np.zeros(4)  # integral of each channel's error, error unit * s
        self.previous_error: np.ndarray | None = None
        self.start: tuple[float, np.ndarray, float, float] | None = None  # t0, p0, h_ref, psi_ref
        self.gains = np.array([(c.kp, c.ki * dt_s, c.kd / dt_s) for c in self.channels])

    def step(self, t: float, x13: np.ndarray, sensitivity: np.ndarray,
             air_data: np.ndarray, specific_force: np.ndarray | None = None) -> FixedPidOutput:
        """u(k) at ``t`` (s) from the measured x13 and air data [Va alpha beta]; the IMU's
        specific force is accepted and not used (the pitot's Va flies the throttle)."""
        x = np.asarray(x13, dtype=np.float64)
        phi, theta, psi = euler_from_quaternion(x[6:10])
        p, q, r = x[10:13]
        v_ned = rotation_body_to_ned(x[6:10]) @ x[3:6]
        h, climb = -x[2], -v_ned[2]
        Va, alpha = float(air_data[0]), float(air_data[1])
        if self.start is None:
            self.start = (t, x[0:3].copy(), h, psi)
        t0, p0, h_ref, psi_ref = self.start
        outer = self.config.outer
        theta_ref = self.theta_trim_rad + _limit(
            outer.kp_h * (h_ref - h) - outer.kd_h * climb - outer.kp_Va * (self.airspeed_mps - Va),
            outer.max_pitch_offset_rad)
        theta_ref = min(theta_ref, theta + outer.max_alpha_rad - alpha)  # never towards a stall
        phi_ref = _limit(outer.kp_psi * _wrap(psi_ref - psi), outer.max_bank_rad)
        a, e, thr, rud = self.channels
        error = np.array([
            phi_ref - phi - a.rate_weight * p,
            theta_ref - theta - e.rate_weight * q,
            self.airspeed_mps - Va + thr.altitude_weight * (h_ref - h),
            _wrap(psi_ref - psi) - rud.rate_weight * r,
        ])
        command = self._pid(error)
        e_ref = quaternion_from_euler(phi_ref, theta_ref, psi_ref)
        v_ref_ned = self.airspeed_mps * np.array([math.cos(psi_ref), math.sin(psi_ref), 0.0])
        p_ref = p0 + v_ref_ned * (t - t0)
        p_ref[2] = -h_ref
        v_ref_body = rotation_body_to_ned(x[6:10]).T @ v_ref_ned
        reference = np.concatenate([p_ref, v_ref_body, e_ref, np.zeros(3)])
        return FixedPidOutput(command, reference, self.gains.copy())

    def _pid(self, error: np.ndarray) -> np.ndarray:
        """Positional PID per channel; the integral is held while the command is limited in the
        direction the error pushes (no windup)."""
        derivative = (np.zeros(4) if self.previous_error is None
                      else (error - self.previous_error) / self.dt_s)
        self.previous_error = error
        command = np.empty(4)
        for j, c in enumerate(self.channels):
            integral = self.integral[j] + error[j] * self.dt_s
            raw = self.u0[j] + c.kp * error[j] + c.ki * integral + c.kd * derivative[j]
            low, high = c.limits
            command[j] = min(high, max(low, raw))
            if command[j] == raw or (raw > high) != (c.ki * error[j] > 0):
                self.integral[j] = integral
        return command


def from_phase(cfg, initial_command: np.ndarray) -> FixedPidController:
    """The ``CommandSourceFactory``: this controller for a cruise phase ``cfg`` (a
    tailsitter_bringup PhaseConfig), with the gains of :data:`GAINS_FILE`."""
    guidance = cfg.controller.guidance if cfg.controller is not None else None
    if not isinstance(guidance, LevelFlight):  # any straight-and-level cruise kind
        raise ValueError(f"the fixed PID example flies cruise phases; {cfg.phase!r} is not one")
    return FixedPidController(load_config(), guidance.airspeed_mps, guidance.theta_trim_rad,
                              initial_command, 1.0 / cfg.sim.rate_hz)
