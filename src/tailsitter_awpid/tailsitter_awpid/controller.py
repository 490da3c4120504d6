"""The AWPID controller: guidance -> errors -> four incremental PIDs (eq 32) and their gain laws.

One :meth:`Controller.step` per sim step, in the order of docs/architecture.md. The object
holds all its state (PID memory, gains, guidance latches), so the in-process runner and the
awpid node produce the same numbers from the same inputs.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from pydantic import ValidationError
from tailsitter_sim.validation import error_lines

from .adaptation import make_laws
from .air_data import AirDataEKF
from .airspeed import ComplementaryAirspeed
from .attitude import attitude_error, rotate, rotate_inverse
from .config import CHANNELS, ERROR_NAMES, Y12_NAMES, ControllerConfig, changed_paths
from .guidance import make_guidance
from .pid import AdaptiveIncrementalPID
from .wind import make_wind_estimator

THROTTLE = CHANNELS.index("delta_t")
ELEVATOR = CHANNELS.index("delta_e")


@dataclass(slots=True)
class ControllerOutput:
    """Result of one controller step. A value: read it, do not change it (not frozen: a frozen
    dataclass costs about 1 us per step to build, near a tenth of the controller step).

    command: (4,) delta_a, delta_e, delta_t, delta_r (rad, throttle 0..1), u(k).
    reference: (13,) x13-shaped reference tracked at this instant
        [pn pe pd (NED, m), u v w (body FRD of the measured attitude, m/s),
         e0 e1 e2 e3 (reference attitude, body -> NED), p q r (rad/s)].
    gains: (4, 3) kp ki kd per channel, the gains used for ``command``.
    errors: (4,) the channel errors e(k) the PIDs saw.
    events: names of events that happened at this step (e.g. "motor_cut").
    signal_values: the error signals (reference minus measurement, units of
        config.ERROR_NAMES) in ERROR_NAMES order, from which the channel errors were composed;
        :attr:`signals` has them by name.
    wind_ned: (3,) the wind estimate the guidance used (wind.py; m/s, NED).
    air_data: (3,) the air data the guidance used, [Va alpha beta] (m/s, rad): Va from the
        air-data estimator (air_data.py), or the filtered pitot without one; alpha and beta the
        vanes'.
    """

    command: np.ndarray
    reference: np.ndarray
    gains: np.ndarray
    errors: np.ndarray
    events: tuple[str, ...] = ()
    signal_values: tuple[float, ...] | None = None
    wind_ned: np.ndarray | None = None  # (3,) the wind estimate (m/s, NED, where the air moves to)
    air_data: np.ndarray | None = None  # (3,) [Va alpha beta] the step flew on (m/s, rad)

    @property
    def signals(self) -> Mapping[str, float] | None:
        """The error signals by name (ERROR_NAMES order), built on access: a flight reads them
        rarely, and a dict each step costs about 1 us."""
        return None if self.signal_values is None else dict(zip(ERROR_NAMES, self.signal_values))


def _memory_factors(config: ControllerConfig) -> list[float]:
    """rho = exp(-dt / T_m) of each channel's back-calculation (0 for T_m = 0)."""
    return [math.exp(-config.dt_s / ch.windup_memory_s) if ch.windup_memory_s > 0 else 0.0
            for ch in config.channels.ordered()]


class Controller:
    """Adaptive wavelet PID of section 4.3 with the guidance of one phase.

    Between two steps the configuration may change (:meth:`reconfigure`, :meth:`update`) and
    the PIDs' history may restart (:meth:`reseed`); the state (PID memory, adapted gains,
    guidance latches) is kept.
    """

    def __init__(self, config: ControllerConfig, initial_command: np.ndarray) -> None:
        self.config = config
        channels = config.channels.ordered()
        # channel error = sum of weight * error signal over the channel's terms, as (index in
        # ERROR_NAMES, weight) in the config's order
        self._error_terms = [[(ERROR_NAMES.index(name), weight) for name, weight in ch.error.items()]
                             for ch in channels]
        n_inputs = len(CHANNELS)  # flat index of [row_j, j] in the (12, 4) sensitivity
        self._sensitivity_index = np.array(
            [Y12_NAMES.index(ch.sensitivity_output) * n_inputs + j for j, ch in enumerate(channels)])
        signs = np.array([float(ch.sensitivity_sign) for ch in channels])
        self._sensitivity_signs = None if np.all(signs == 1.0) else signs  # x * 1.0 is x: skip it
        self.pid = AdaptiveIncrementalPID(
            gains=[ch.gains.as_tuple() for ch in channels],
            gain_min=[ch.gain_min.as_tuple() for ch in channels],
            gain_max=[ch.gain_max.as_tuple() for ch in channels],
            u_min=[ch.limits[0] for ch in channels],
            u_max=[ch.limits[1] for ch in channels],
            u_initial=initial_command,
            laws=make_laws([ch.adaptation for ch in channels], config.sensitivity_clip),
            memory_factor=_memory_factors(config),
            zero_history=[ch.zero_error_history for ch in channels],
        )
        self.guidance = make_guidance(config.guidance, config.gravity_mps2, config.dt_s)
        self.airspeed = ComplementaryAirspeed(config.airspeed_filter_s, config.dt_s)
        self.air_data = None if config.air_data is None else AirDataEKF(config.air_data, config.dt_s)
        self.wind = make_wind_estimator(config.wind, config.gravity_mps2, config.dt_s)
        self._motor_cut = False
        self._elevator_feedforward: float | None = None  # rad, the last step's (None: latch the next)

    def update(self, changes: Mapping[str, object]) -> list[str]:
        """Change values by dotted name under the controller section (``channels.delta_e.gains.kp``,
        ``guidance.airspeed_mps``: the ROS parameter names without ``controller.``) and
        :meth:`reconfigure`; returns the paths that changed. A bad value, an unknown key or a
        field fixed at construction raises ValueError naming it, and nothing changes."""
        data = self.config.model_dump()
        for path, value in changes.items():
            *parents, leaf = path.split(".")
            node = data
            for key in parents:
                node = node.get(key) if isinstance(node, dict) else None
            if not isinstance(node, dict) or leaf not in node:
                raise ValueError(f"{path}: no such key in the controller configuration")
            node[leaf] = value
        return self.reconfigure(data)

    def reconfigure(self, new: ControllerConfig | Mapping) -> list[str]:
        """Take a new configuration between two steps; returns the dotted paths that changed.

        ``new`` is validated by the ControllerConfig schema (a bad value raises ValueError
        naming the key); a change of a field fixed at construction (config.py: the error
        composition, sensitivity_output, the guidance kind, dt_s, ...) is refused with
        ValueError naming it. Either way nothing changes. Accepted: a channel gain that changed
        replaces the current adapted gain; new gain bounds clip the current gains into them;
        new learning rates, windup memory, sensitivity clip, airspeed filter and guidance
        setpoints and limits act from the next step. PID memory and history, the other adapted
        gains and the guidance latches are kept.
        """
        data = new.model_dump() if isinstance(new, ControllerConfig) else new
        try:
            new = ControllerConfig.model_validate(data)
        except ValidationError as err:
            raise ValueError("controller: " + "; ".join(error_lines(err))) from None
        live, fixed = changed_paths(self.config, new)
        if fixed:
            raise ValueError(f"controller: {', '.join(fixed)} cannot change in flight (fixed at construction)")
        channels = new.channels.ordered()
        replaced = {(j, column): value
                    for j, (was, now) in enumerate(zip(self.config.channels.ordered(), channels))
                    for column, (before, value) in enumerate(zip(was.gains.as_tuple(), now.gains.as_tuple()))
                    if value != before}
        self.pid.retune([ch.gain_min.as_tuple() for ch in channels], [ch.gain_max.as_tuple() for ch in channels],
                        _memory_factors(new), replaced)
        for law in self.pid.laws:
            law.reconfigure([channels[j].adaptation for j in law.channels], new.sensitivity_clip)
        self.guidance.reconfigure(new.guidance)
        self.airspeed.retune(new.airspeed_filter_s)
        self.config = new
        return live

    def reseed(self, channels: Sequence[str] | None = None, u=None) -> None:
        """Restart the PID error history of the named ``channels`` (CHANNELS names, None = all)
        from the next error, and with ``u`` (one value per channel named, or the (4,) command
        for all) also their output: see :meth:`AdaptiveIncrementalPID.reseed`. Call it between
        steps, e.g. when a mode change switches the guidance."""
        if channels is not None:
            unknown = [name for name in channels if name not in CHANNELS]
            if unknown or isinstance(channels, str):
                raise ValueError(f"channels: a list of names among {CHANNELS}, got {channels!r}")
        if channels is None or CHANNELS[ELEVATOR] in channels:  # bumpless: the feed-forward restarts from the next
            self._elevator_feedforward = None
        self.pid.reseed(None if channels is None else [CHANNELS.index(name) for name in channels], u)

    def channel_sensitivity(self, sensitivity: np.ndarray) -> np.ndarray:
        """(4,) s_j = sign_j * d(y_hat[row_j])/d(u_j); the channel's adaptation law screens it."""
        s = sensitivity.take(self._sensitivity_index)
        return s if self._sensitivity_signs is None else s * self._sensitivity_signs

    def _channel_errors(self, signals: Sequence[float]) -> np.ndarray:
        """(4,) e_j = sum_i w_ji * signal_i over the channel's terms (a plain loop: 4 x 2-3
        terms), ``signals`` in ERROR_NAMES order."""
        errors = []
        for terms in self._error_terms:
            e = 0.0
            for index, weight in terms:
                e += weight * signals[index]
            errors.append(e)
        return np.array(errors)

    def step(self, t: float, x13: np.ndarray, sensitivity: np.ndarray,
             air_data: np.ndarray, specific_force: np.ndarray | None = None) -> ControllerOutput:
        """u(k) at time ``t`` (s) from the measured state x13 (see docs/architecture.md), the
        (12, 4) identifier sensitivity d(y_hat)/d(u), the measured air data
        ``air_data`` = [Va alpha beta] (m/s, rad, rad; ``Simulator.measured_air_data()``) and
        the IMU's ``specific_force`` (3,) (m/s^2, body FRD; ``Simulator.imu()[1]``), which
        only the air-data estimator reads (``config.air_data``; None without one)."""
        if getattr(air_data, "shape", None) != (3,):
            raise ValueError(f"air_data must be an array [Va alpha beta] of shape (3,), got {air_data!r}")
        if self.air_data is not None and getattr(specific_force, "shape", None) != (3,):
            raise ValueError(f"specific_force must be an array [fx fy fz] of shape (3,), got {specific_force!r}")
        pn, pe, pd, u, v, w, e0, e1, e2, e3, p, q, r = x13.tolist()
        air = air_data.tolist()  # [Va alpha beta] as floats
        Va_measured, alpha = air[0], air[1]
        n = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
        e = (e0 / n, e1 / n, e2 / n, e3 / n)
        if self.air_data is None:
            Va = self.airspeed.update(Va_measured, math.sqrt(u * u + v * v + w * w))
        else:  # the command that acted since the last step: this controller's last output
            Va = self.air_data.update(air, specific_force, e, (p, q, r), float(self.pid.u[ELEVATOR]),
                                      float(self.pid.u[THROTTLE]))
        p_ned = (pn, pe, pd)
        v_ned = rotate(e, (u, v, w))
        wind = self.wind.update(v_ned, e, air)
        ref = self.guidance.reference(t, p_ned, v_ned, e, Va, alpha, wind)
        v_ref = rotate_inverse(e, ref.v_ned)
        att = attitude_error(e, ref.e)
        signals = (  # every signal of ERROR_NAMES, in its order
            ref.p_ned[0] - pn, ref.p_ned[1] - pe, ref.p_ned[2] - pd,  # pn pe pd
            v_ref[0] - u, v_ref[1] - v, v_ref[2] - w,  # u v w
            -p, -q, -r,  # p q r: the rate reference is zero
            att[0], att[1], att[2],  # phi theta psi
            ref.Va - Va,  # Va: airspeed hold on the estimated Va
            ref.h + pd,  # h
            ref.h + pd + (ref.Va * ref.Va - Va * Va) / (2.0 * self.config.gravity_mps2),  # E: TECS's total energy
            v_ned[2] - ref.v_ned[2],  # hdot: climb rate -vd, reference minus measurement
        )
        errors = self._channel_errors(signals)
        events: tuple[str, ...] = ()
        if ref.motor_cut and not self._motor_cut:
            self._motor_cut = True
            events = ("motor_cut",)
        feedforward = ref.elevator_feedforward_rad
        if self._elevator_feedforward is not None:  # eq 32's velocity form: the feed-forward's increment
            self.pid.m[ELEVATOR] += feedforward - self._elevator_feedforward
        self._elevator_feedforward = feedforward
        command = self.pid.step(errors, self.channel_sensitivity(sensitivity), adapt=not self._motor_cut,
                                alpha_margin=ref.alpha_margin_rad)
        if self._motor_cut:
            self.pid.hold_at_lower_limit(THROTTLE)
            command = self.pid.u.copy()
        reference = np.array((*ref.p_ned, *v_ref, *ref.e, 0.0, 0.0, 0.0))
        return ControllerOutput(command, reference, self.pid.gains.copy(), errors, events, signals,
                                np.array(wind.wind_ned), np.array((Va, air[1], air[2])))
