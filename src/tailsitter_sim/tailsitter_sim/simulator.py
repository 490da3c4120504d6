"""The stateful simulator that the sim node and the in-process runner both drive.

The plant integrates the vehicle with ``SimConfig.perturbation`` applied (module
``perturbation``). One ``step(command)`` advances one output period 1/rate_hz: the faults due
at its start are applied, the command is validated (NaN/Inf rejected, last valid command
held), clipped to the vehicle's limits, passed through the optional first-order actuator lag,
and held over ``substeps`` RK4 steps; ground contact is resolved after every substep. Everything random (turbulence, state and air-data noise) comes from numpy
Generators seeded from ``seed``, each with its own stream, drawn in a fixed order once per
step: the same seed gives the same numbers, bit for bit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import Field

from .environment import DrydenGust, turbulence_heading, turbulence_to_ned
from .frames import INPUT_NAMES, QUATERNION, as_vector, rotation_body_to_ned, state12_from_x13, x13_from_state12
from . import stepping
from .params import K_MOTOR, PARAM_NAMES
from .perturbation import (
    SURFACE_DERIVATIVES, Fault, Perturbation, SurfaceEffectivenessFault, ThrustScaleFault,
    perturbed_vehicle, stuck_value_problems)
from .clock import step_at
from .plant import Plant
from .validation import FrozenConfig as _Config
from .vehicle import Vehicle


class ActuatorLag(_Config):
    """First-order lag time constants per input, s (0 = the command acts at once)."""

    delta_a: float = Field(0.0, ge=0)
    delta_e: float = Field(0.0, ge=0)
    delta_t: float = Field(0.0, ge=0)
    delta_r: float = Field(0.0, ge=0)


class SensorNoise(_Config):
    """Gaussian noise on the measured state, the IMU and the air data (standard deviations)."""

    enabled: bool = False
    position: float = Field(0.02, ge=0, description="m, each NED axis")
    velocity: float = Field(0.05, ge=0, description="m/s, each body axis")
    attitude: float = Field(0.002, ge=0, description="rad, small rotation about each body axis")
    rates: float = Field(0.002, ge=0, description="rad/s, each body axis (also the gyro)")
    accel: float = Field(0.05, ge=0, description="m/s^2, specific force, each body axis")
    airspeed: float = Field(0.2, ge=0, description="m/s, pitot-static airspeed Va")
    flow_angle: float = Field(0.02, ge=0, description="rad, each of the vanes' alpha and beta")


class SimConfig(_Config):
    """The ``sim:`` section of a phase file."""

    rate_hz: float = Field(100.0, gt=0, description="output (and command) rate, Hz")
    substeps: int = Field(2, ge=1, description="RK4 steps per output period (docs/model.md: convergence test)")
    actuator_lag: ActuatorLag = ActuatorLag()
    wind_ned: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="steady wind, m/s, NED")
    turbulence: Literal["none", "light", "moderate", "severe"] = "none"
    turbulence_altitude: float = Field(10.0, gt=0, description="m, sets the MIL-F-8785C intensities/lengths")
    turbulence_airspeed: float = Field(7.2, gt=0, description="m/s, frozen-turbulence airspeed of the filters")
    turbulence_heading: float = Field(
        0.0, description="rad from north, clockwise: direction of u_g when the steady wind has no horizontal part")
    sensor_noise: SensorNoise = SensorNoise()
    ground_contact: bool = True
    perturbation: Perturbation = Perturbation()
    faults: tuple[Fault, ...] = Field((), description="in-flight faults, each at its t (s); applied in time order")


@dataclass(frozen=True)
class Event:
    """Something that happened at time t (s): kind in EVENT_KINDS, a readable detail, numbers."""

    t: float
    kind: str
    detail: str
    values: dict = field(default_factory=dict)


EVENT_KINDS = ("liftoff", "touchdown", "crash", "rejected_command", "fault")

# parameter-vector indices of each surface's control derivatives (what a surface fault rescales)
_SURFACE_PARAMS = {surface: [PARAM_NAMES.index(name) for name in names]
                   for surface, names in SURFACE_DERIVATIVES.items()}


class Simulator:
    """The plant with state, time, actuators, ground, wind, turbulence, sensors and faults.

    ``nominal_plant`` is the vehicle file's plant: what the flight computer's side (trim,
    initial command) must use. ``plant`` is what is integrated: the vehicle with
    ``config.perturbation`` applied, its ``params`` rewritten in place by the faults.
    ``x13`` is the true state; each step replaces the array and never writes into it, so a
    reference taken at t_k keeps the state of t_k.
    """

    def __init__(self, vehicle: Vehicle | str, config: SimConfig | None = None, seed: int = 0):
        self.config = config if config is not None else SimConfig()
        self.nominal_plant = Plant(vehicle)
        self.vehicle = self.nominal_plant.vehicle
        self.plant = Plant(perturbed_vehicle(self.vehicle, self.config.perturbation))
        problems = stuck_value_problems(self.config.faults, self.plant.delta_min, self.plant.delta_max)
        if problems:
            raise ValueError("; ".join(f"sim.{problem}" for problem in problems))
        # (step it acts at, fault): time order, faults of the same step in list order
        self._faults = sorted(((step_at(f.t, self.config.rate_hz), f) for f in self.config.faults),
                              key=lambda item: item[0])
        self.seed = int(seed)
        self.dt = 1.0 / self.config.rate_hz
        self.substep_dt = self.dt / self.config.substeps
        tau = np.array([getattr(self.config.actuator_lag, name) for name in INPUT_NAMES])
        # exact zero-order-hold discretisation of the lag over one substep
        self._lag_gain = np.where(tau > 0, -np.expm1(-self.substep_dt / np.where(tau > 0, tau, 1.0)), 1.0)
        self._wind_ned = np.array(self.config.wind_ned, dtype=float)
        self._turbulence_to_ned = turbulence_to_ned(turbulence_heading(self._wind_ned, self.config.turbulence_heading))
        # the hot path's constants, read once (no pydantic attribute lookups per step)
        self._params = self.plant.params
        self._start_params = self._params.copy()  # what the faults' scales are relative to
        self._delta_min, self._delta_max = self.plant.delta_min, self.plant.delta_max
        self._substeps = self.config.substeps
        self._ground_contact = self.config.ground_contact
        noise = self.config.sensor_noise
        self._noise_enabled = noise.enabled
        self._state_sigma = np.array([noise.position, noise.velocity, noise.attitude, noise.rates, noise.accel])
        self._air_data_sigma = np.array([noise.airspeed, noise.flow_angle, noise.flow_angle])
        self.reset()

    # ------------------------------------------------------------------ set-up
    def reset(self, x13=None, delta=None) -> None:
        """Start again at t = 0 from x13 (default: at rest on the tail at the origin).

        With ground contact, pd must be <= 0; at pd = 0 the vehicle stands on the ground and
        must then be at rest. ``delta`` is the initial actuator position and held command
        (default: all zero). The random streams restart from the seed; the faults undone,
        to happen again at their times.
        """
        if x13 is None:
            x13 = x13_from_state12([0, 0, 0, 0, 0, 0, 0, 0, 0, 0, math.pi / 2, 0])
        x = as_vector(x13, 13, "x13").copy()
        if not np.all(np.isfinite(x)):
            raise ValueError(f"x13 must be finite, got {x.tolist()}")
        norm = np.linalg.norm(x[QUATERNION])
        if norm < 1e-9:
            raise ValueError("x13 quaternion e0..e3 must not be zero")
        x[QUATERNION] /= norm
        self.on_ground = False
        if self.config.ground_contact:
            if x[2] > 0:
                raise ValueError(f"x13 pd = {x[2]} m is below the ground (pd <= 0 with ground contact)")
            if x[2] == 0:
                if np.any(x[3:6] != 0) or np.any(x[10:13] != 0):
                    raise ValueError("x13 on the ground (pd = 0) must be at rest (u v w p q r = 0)")
                self.on_ground = True
        self.x13 = x
        self._params[:] = self._start_params
        self._stuck: dict[int, float] = {}  # input index -> the value it is stuck at
        self._next_fault = 0
        self._next_fault_step = self._faults[0][0] if self._faults else math.inf
        self.command = np.zeros(4) if delta is None else self.plant.clip(delta)
        self.delta = self.command.copy()
        self.step_count = 0
        self.rejected_commands = 0
        self.crashed = False
        noise_seq, gust_seq, air_data_seq = np.random.SeedSequence(self.seed).spawn(3)
        self._noise_rng = np.random.default_rng(noise_seq)
        self._air_data_rng = np.random.default_rng(air_data_seq)
        self._gust = None
        self._set_gust(np.zeros(3))
        if self.config.turbulence != "none":
            self._gust = DrydenGust(self.config.turbulence, self.config.turbulence_altitude,
                                    self.config.turbulence_airspeed, self.dt, np.random.default_rng(gust_seq))
            self._set_gust(self._gust.gust)
        self._measure()

    # ------------------------------------------------------------------ outputs
    @property
    def t(self) -> float:
        """Simulated time, s (step count / rate, no accumulated rounding)."""
        return self.step_count / self.config.rate_hz

    def state12(self) -> np.ndarray:
        """The true state as the paper's 12-vector."""
        return state12_from_x13(self.x13)

    def measured_x13(self) -> np.ndarray:
        """The state with this step's sensor noise (the true state when noise is off)."""
        return self._measured.copy()

    @property
    def air_ned(self) -> np.ndarray:
        """(3,) velocity of the air (m/s, NED) at this step: steady wind plus this step's gust."""
        return self._air_ned.copy()

    def air_data(self) -> np.ndarray:
        """True [Va alpha beta] (m/s, rad, rad) relative to the air: steady wind plus this step's gust."""
        return self._air_data.copy()

    @property
    def airspeed(self) -> float:
        """True airspeed Va (m/s) at this step: ``air_data()[0]`` without the copy."""
        return float(self._air_data[0])

    def measured_air_data(self) -> np.ndarray:
        """[Va alpha beta] of the pitot-static probe and vanes, with this step's noise if enabled.

        Noise is Gaussian (``sensor_noise.airspeed``, ``flow_angle``), not clipped: at rest Va
        reads around 0 and may be negative; alpha is wrapped to [-pi, pi], beta is not folded.
        """
        return self._measured_air_data.copy()

    def imu(self) -> tuple[np.ndarray, np.ndarray]:
        """(gyro rad/s, specific force m/s^2), body FRD, with this step's noise if enabled."""
        return self._gyro.copy(), self._accel.copy()

    # ------------------------------------------------------------------ stepping
    def step(self, command) -> list[Event]:
        """Advance one output period with ``command`` = [da de dt dr] held; return the events.

        The faults due at this step boundary act first (a ``fault`` event each), so this
        step's command already meets a stuck input.

        Substeps (lag, RK4, standing on the ground) run in the compiled ``stepping.advance``; lift-off
        and ground contact here.
        """
        cmd = as_vector(command, 4, "command")
        events: list[Event] = []
        if self.step_count >= self._next_fault_step:
            events.extend(self._apply_faults())
        finite, clipped = stepping.screen_command(cmd, self._delta_min, self._delta_max)
        if finite:
            self.command = clipped
        else:
            self.rejected_commands += 1
            events.append(Event(self.t, "rejected_command",
                                f"non-finite command {cmd.tolist()} rejected; holding {self.command.tolist()}",
                                {"count": self.rejected_commands}))
        for i, value in self._stuck.items():
            self.command[i] = value
        if self._gust is not None:
            self._set_gust(self._gust.sample())
        if not self.crashed:
            events.extend(self._advance())
        self.step_count += 1
        self._measure()
        return events

    def _apply_faults(self) -> list[Event]:
        """Apply the faults due at this step boundary: rewrite the parameter vector (a scale,
        relative to the flight's start) or freeze an input. One ``fault`` event each."""
        events = []
        while self._next_fault < len(self._faults) and self._faults[self._next_fault][0] <= self.step_count:
            fault = self._faults[self._next_fault][1]
            self._next_fault += 1
            if isinstance(fault, ThrustScaleFault):
                self._params[K_MOTOR] = self._start_params[K_MOTOR] * math.sqrt(fault.value)
                detail = f"thrust_scale {fault.value} (k_motor {self._params[K_MOTOR]:.4g} m/s)"
            elif isinstance(fault, SurfaceEffectivenessFault):
                for j in _SURFACE_PARAMS[fault.channel]:
                    self._params[j] = self._start_params[j] * fault.value
                detail = f"surface_effectiveness {fault.channel} {fault.value}"
            else:  # SurfaceStuckFault: the input jumps to the value and stays there
                i = INPUT_NAMES.index(fault.channel)
                self._stuck[i] = fault.value
                self.delta = self.delta.copy()
                self.delta[i] = fault.value
                detail = f"surface_stuck {fault.channel} at {fault.value}{'' if fault.channel == 'delta_t' else ' rad'}"
            events.append(Event(self.t, "fault", f"{detail}, due at t = {fault.t} s", {"value": fault.value}))
        self._next_fault_step = (self._faults[self._next_fault][0] if self._next_fault < len(self._faults)
                                 else math.inf)
        return events

    def _set_gust(self, gust_turbulence_frame: np.ndarray) -> None:
        """Hold a new gust sample (turbulence frame) as ``gust_ned`` and the total wind ``_air_ned``."""
        self.gust_ned = self._turbulence_to_ned.dot(gust_turbulence_frame)  # the gemv of @, less overhead
        self._air_ned = self._wind_ned + self.gust_ned

    def _advance(self) -> list[Event]:
        """The substeps of this step, compiled (``stepping.advance``); lift-off and ground contact here."""
        events: list[Event] = []
        i = 0
        while i < self._substeps:
            self.x13, self.delta, i, status = stepping.advance(
                self.x13, self.delta, self.command, self._lag_gain, self._air_ned, self._params, self.substep_dt,
                i, self._substeps, self._ground_contact, self.on_ground)
            if status == stepping.DONE:
                break
            t_sub = (self.step_count + (i + 1) / self._substeps) / self.config.rate_hz
            if status == stepping.LIFTOFF:
                events.extend(self._lift_off(t_sub))
            else:  # CONTACT: self.x13 is the substep's result, at or below pd = 0
                events.append(self._touch_ground(t_sub, self.x13))
            if self.crashed:
                break
            i += 1
        return events

    def _lift_off(self, t_sub: float) -> list[Event]:
        """A substep that starts on the ground with a net upward force (delta already lagged):
        lift-off and one RK4 step."""
        f_down = stepping.down_force(self.x13, self.delta, self._air_ned, self._params)
        self.on_ground = False
        events = [Event(t_sub, "liftoff", f"net upward force {-f_down:.3f} N", {"net_up_force": float(-f_down)})]
        x_next = self.plant.rk4_step(self.x13, self.delta, self.substep_dt, self._air_ned)
        if self._ground_contact and x_next[2] >= 0:
            events.append(self._touch_ground(t_sub, x_next))
        else:
            self.x13 = x_next
        return events

    def _touch_ground(self, t_sub: float, x_next: np.ndarray) -> Event:
        """Contact with the ground at pd = 0: a touchdown (settle, no bounce) or a crash."""
        R = rotation_body_to_ned(x_next[QUATERNION])
        vertical_speed = float((R @ x_next[3:6])[2])  # m/s, positive down
        tilt = math.acos(max(-1.0, min(1.0, -R[2, 0])))  # body x from vertical (up)
        ground = self.vehicle.ground
        x = x_next.copy()
        x[2] = 0.0
        x[3:6] = 0.0
        x[10:13] = 0.0
        self.x13 = x
        self.on_ground = True
        values = {"vertical_speed": vertical_speed, "tilt": tilt}
        if vertical_speed > ground.max_touchdown_speed or tilt > ground.max_tilt:
            self.crashed = True
            return Event(t_sub, "crash", f"ground contact at {vertical_speed:.3f} m/s, tilt {math.degrees(tilt):.1f} deg "
                         f"(limits {ground.max_touchdown_speed} m/s, {math.degrees(ground.max_tilt):.1f} deg)", values)
        return Event(t_sub, "touchdown", f"vertical speed {vertical_speed:.3f} m/s, tilt {math.degrees(tilt):.1f} deg",
                     values)

    def _measure(self) -> None:
        """Draw this step's sensor noise (fixed order: position, velocity, attitude, rates, accel;
        the air data [Va alpha beta] from its own stream)."""
        x = self.x13
        accel, air = stepping.true_sensors(x, self.delta, self._air_ned, self._params, self.on_ground)
        self._air_data = air  # x13 and _air_ned change only in reset and step, both end here
        if not self._noise_enabled:
            self._measured, self._gyro, self._accel, self._measured_air_data = x.copy(), x[10:13].copy(), accel, air
            return
        n_air = self._air_data_rng.standard_normal(3)
        n = self._noise_rng.standard_normal(15)
        self._measured, self._gyro, self._accel, air = stepping.noisy_measurements(
            x, accel, air, n, n_air, self._state_sigma, self._air_data_sigma)
        air[1] = math.remainder(air[1], 2.0 * math.pi)
        self._measured_air_data = air
