"""The phase's command source, chosen in one place: the AWPID :class:`Controller`, the
mission's :class:`~.mission.MissionController` (guidance kind ``mission``), or in the
identification phase the open-loop excitation around u(-1). The in-process flight and the
awpid node both build theirs here, so they make the same choice and the same numbers.

A command source has ``step(t, x13, sensitivity, air_data, specific_force)`` -> an output with ``command``
(4,), ``reference`` (13,) and ``gains`` (4, 3) (both None in open loop) and ``events`` (names).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tailsitter_wnn_id.excitation import ExcitationConfig, excitation_command

from .config import ControllerConfig, MissionGuidance
from .controller import Controller
from .mission import MissionController


@dataclass(frozen=True)
class OpenLoopOutput:
    """One open-loop step: the command only."""

    command: np.ndarray
    reference: None = None
    gains: None = None
    events: tuple[str, ...] = ()


class ExcitationSource:
    """The seeded excitation (tailsitter_wnn_id.excitation) around ``u_trim`` (4,)."""

    def __init__(self, config: ExcitationConfig, u_trim: np.ndarray, seed: int) -> None:
        self.config, self.u_trim, self.seed = config, np.array(u_trim, dtype=float), int(seed)

    def step(self, t: float, x13: np.ndarray, sensitivity: np.ndarray, air_data: np.ndarray,
             specific_force: np.ndarray | None = None) -> OpenLoopOutput:
        return OpenLoopOutput(excitation_command(t, self.u_trim, self.config, self.seed))


def make_command_source(controller: ControllerConfig | None, excitation: ExcitationConfig | None,
                        initial_command: np.ndarray, seed: int):
    """The controller when the phase has one, else the excitation around ``initial_command``."""
    if controller is not None and isinstance(controller.guidance, MissionGuidance):
        return MissionController(controller, initial_command)
    if controller is not None:
        return Controller(controller, initial_command)
    if excitation is not None:
        return ExcitationSource(excitation, initial_command, seed)
    raise ValueError("neither a controller nor an excitation section")
