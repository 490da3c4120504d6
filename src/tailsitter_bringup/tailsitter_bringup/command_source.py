"""The command source: the one object that turns each step's measurements into u(k).

The in-process loop (docs/architecture.md) calls, at every step k,

    out = source.step(t_k, x13_meas_k, sensitivity_k, air_data_meas_k, specific_force_k)

and flies ``out.command``; the AWPID :class:`tailsitter_awpid.Controller` is one. A controller
of your own flies beside it through the same two names (docs/extending.md):

- :class:`CommandSource`: ``step(t, x13, sensitivity, air_data, specific_force) -> CommandOutput``;
- :data:`CommandSourceFactory`: ``factory(cfg, initial_command) -> CommandSource``, called
  once per flight with the resolved phase and u(-1), the (4,) command the plant was trimmed
  with (``flight.flight.initial_command``); :func:`awpid` is the project's.

``load_command_source("package.module:factory")`` imports a factory by name (ValueError naming
what is wrong), so a campaign variant or a CLI flag can name a user's controller.
ROS-free: the awpid node's core (``tailsitter_awpid.node.ControllerCore``) wraps the same step.
"""
from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from .flight.config import PhaseConfig


@runtime_checkable
class CommandOutput(Protocol):
    """What one step returns.

    command: (4,) u(k) = delta_a, delta_e (rad), delta_t (0..1), delta_r (rad), finite.
    reference: (13,) the x13-shaped reference tracked at this instant [pn pe pd (NED, m),
        u v w (body FRD of the measured attitude, m/s), e0..e3 (body -> NED), p q r (rad/s)];
        the tracking metrics are computed against it. None in open loop.
    gains: (4, 3) kp ki kd per channel as used for this command (the recording's
        ``awpid/gains``); None in open loop.
    events: names of events of this step (e.g. "motor_cut"), usually ().
    """

    command: np.ndarray
    reference: np.ndarray | None
    gains: np.ndarray | None
    events: tuple[str, ...]


@runtime_checkable
class CommandSource(Protocol):
    """One command per step, from the measured state and what the identifier knows."""

    def step(self, t: float, x13: np.ndarray, sensitivity: np.ndarray,
             air_data: np.ndarray, specific_force: np.ndarray) -> CommandOutput:
        """u(k) at ``t`` = k / rate_hz (s) from the measured x13 (``Simulator.measured_x13``),
        the drive identifier's (12, 4) sensitivity d(y_hat)/d(u) for this step, the
        measured air data [Va alpha beta] (m/s, rad, rad) and the IMU's specific force
        [ax ay az] (m/s^2, body FRD; ``Simulator.imu()[1]``). Called once per step, in order."""


CommandSourceFactory = Callable[["PhaseConfig", np.ndarray], CommandSource]
"""``factory(cfg, initial_command)``: a fresh command source for one flight of phase ``cfg``."""


def awpid(cfg: "PhaseConfig", initial_command: np.ndarray) -> CommandSource:
    """The project's controller as a factory: the AWPID of the phase's ``controller`` section."""
    from tailsitter_awpid import Controller
    if cfg.controller is None:
        raise ValueError(f"phase {cfg.phase}: no controller section (open-loop phase)")
    return Controller(cfg.controller, initial_command)


def load_command_source(spec: str) -> CommandSourceFactory:
    """The factory named ``"package.module:attribute"``; ValueError naming the spec when the
    module cannot be imported or has no such callable."""
    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"command source {spec!r}: expected 'package.module:factory'")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001 - whatever the user's module raises, name it
        raise ValueError(f"command source {spec!r}: cannot import {module_name}: "
                         f"{type(exc).__name__}: {exc}") from None
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise ValueError(f"command source {spec!r}: {module_name} has no callable {attribute!r}")
    return factory


__all__ = ["CommandOutput", "CommandSource", "CommandSourceFactory", "awpid", "load_command_source"]
