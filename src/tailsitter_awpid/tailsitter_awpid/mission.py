"""The VTOL mission's mode manager: take-off, front transition, route, back transition, hover
back to the pad, landing, each mode flown by its own :class:`~.controller.Controller`.

Modes (config.MissionGuidance, in flying order; config.MISSION_MODES):

    takeoff -> front_transition -> fixed_wing -> back_transition -> hover -> landing
    any mode's timeout, a transition's or the route's altitude loss -> abort (hover in place)

A mode is a guidance (guidance.GUIDANCE: the take-off and landing of the single phases, the
transitions, the route) with a channel set (gains and error composition: hover and level
flight give the four PIDs different roles, docs/control.md). Each mode gets its own
Controller, built when the mode is entered, so its guidance latches the state at the entry
as in a single phase. The switch is bumpless: the new controller's PIDs start from the
command that flew until then, with their error history restarted from the next error (no
proportional or derivative kick).

The exit conditions are checked after the step's command: a mode entered at step k flies from
step k + 1, and its ``mode:<name>`` event is reported with step k + 1, the first step it
flies. An abort also reports ``abort:<reason>``; in fixed-wing flight ``segment:<kind><i>``
marks the step from which the route's segment i (``line`` or ``arc``, route.py) is
followed. :class:`MissionOutput` carries the mode each step flew in.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .attitude import rotate
from .config import ControllerConfig, MissionGuidance
from .controller import THROTTLE, Controller, ControllerOutput

ABORT = "abort"
ABORT_MODE_NAME = "hover"  # what an abort flies: hover holding the abort position
MODE_EVENT, ABORT_EVENT, SEGMENT_EVENT = "mode:", "abort:", "segment:"
"""Event prefixes: the mode flown from that step on, an abort and its reason, a route segment."""


@dataclass(slots=True)
class MissionOutput(ControllerOutput):
    """A :class:`~.controller.ControllerOutput` plus ``mode``, the mode this step flew in."""

    mode: str = ""


def mode_name(key: str) -> str:
    """The published name of mode ``key`` (config.MISSION_MODES): ``abort`` flies as hover."""
    return ABORT_MODE_NAME if key == ABORT else key


def belly_heading(e) -> float:
    """The hover heading (rad, where the belly faces) that the attitude ``e`` pitches into:
    the course of the horizontal part of body x + body z (the belly itself in hover, the nose
    in level flight; right for pitch angles between -45 and 135 deg)."""
    bx, bz = rotate(e, (1.0, 0.0, 0.0)), rotate(e, (0.0, 0.0, 1.0))
    return math.atan2(bx[1] + bz[1], bx[0] + bz[0])


class MissionController:
    """The mission's command source: ``step(t, x13, sensitivity, air_data, specific_force)`` like Controller's,
    returning :class:`MissionOutput`. ``config.guidance`` is a config.MissionGuidance."""

    def __init__(self, config: ControllerConfig, initial_command: np.ndarray) -> None:
        if not isinstance(config.guidance, MissionGuidance):
            raise ValueError("MissionController: controller.guidance.kind must be 'mission'")
        self.config = config
        self.mission: MissionGuidance = config.guidance
        self.pad = (self.mission.pad.pn, self.mission.pad.pe)
        self.key = ""  # the mode flying (config.MISSION_MODES)
        self.controller: Controller | None = None
        self._pending: list[str] = []  # events of the next step
        self.hover_throttle = float(initial_command[THROTTLE])  # the phase's initial command: trim_hover
        self._enter("takeoff", np.asarray(initial_command, dtype=float))

    @property
    def mode(self) -> str:
        return mode_name(self.key)

    def _mode_config(self, key: str, e) -> ControllerConfig:
        mode = self.mission.modes()[key]
        guidance = mode.guidance
        if e is not None and hasattr(guidance, "outer"):  # a hover mode: keep the belly where it faces
            outer = guidance.outer.model_copy(update={"heading_rad": belly_heading(e)})
            guidance = guidance.model_copy(update={"outer": outer})
        if key == "hover":
            guidance = guidance.model_copy(update={"target": self.pad})
        elif key == "landing":
            guidance = guidance.model_copy(update={"hold_position": self.pad})
        elif key == ABORT:
            guidance = guidance.model_copy(update={"target": None})
        return self.config.model_copy(update={"guidance": guidance, "channels": self.config.channels_named(mode.channels),
                                              "wind": mode.wind or self.config.wind,
                                              "air_data": mode.air_data or self.config.air_data, "channel_sets": {}})

    def _enter(self, key: str, command: np.ndarray, e=None) -> None:
        """Fly mode ``key`` from the next step, from ``command`` and the attitude ``e`` (None:
        the start, where the phase file's heading holds)."""
        if key == "back_transition":  # the thrust hand-over: up to a share of the hover trim at once
            command = command.copy()
            share = self.mission.back_transition.throttle_from_hover_trim
            command[THROTTLE] = max(command[THROTTLE], share * self.hover_throttle)
        self.controller = Controller(self._mode_config(key, e), command)
        if e is not None:  # bumpless: from the command that flew, the history from the next error
            self.controller.reseed(None, command)
        self.key = key
        self._t0: float | None = None  # s, the first step in the mode
        self._h0: float | None = None  # m, the altitude at that step
        self._settled_since: float | None = None
        self._segment: int | None = None  # the route segment followed (fixed_wing)
        self._pending.append(MODE_EVENT + mode_name(key))

    def _abort(self, reason: str, command: np.ndarray, e) -> None:
        self._pending.append(ABORT_EVENT + reason)
        self._enter(ABORT, command, e)

    def _settled(self, t: float, ok: bool, settle_s: float) -> bool:
        """``ok`` has held for settle_s (s) up to ``t``."""
        if not ok:
            self._settled_since = None
            return False
        if self._settled_since is None:
            self._settled_since = t
        return t - self._settled_since >= settle_s - 1e-9

    def _next(self, t: float, p_ned, v_ned, Va: float, alpha: float) -> tuple[str | None, str | None]:
        """(next mode, abort reason) after this step; (None, None) to stay."""
        m, key = self.mission, self.key
        elapsed, h = t - self._t0 + self.config.dt_s, -p_ned[2]  # s flown in the mode with this step
        speed = math.sqrt(v_ned[0] ** 2 + v_ned[1] ** 2 + v_ned[2] ** 2)
        ground_speed = math.hypot(v_ned[0], v_ned[1])
        if key in (ABORT,) or (key == "landing" and self.controller.guidance.motor_cut):
            return None, None
        mode = m.modes()[key]
        if elapsed >= mode.timeout_s - 1e-9 and key != "back_transition":
            return ABORT, f"{key}_timeout"
        if key == "takeoff":
            ok = (abs(h - mode.guidance.target_altitude_m) <= mode.altitude_tolerance_m
                  and speed <= mode.speed_tolerance_mps)
            return ("front_transition" if self._settled(t, ok, mode.settle_s) else None), None
        if key == "front_transition":
            if h < self._h0 - mode.max_altitude_loss_m:
                return ABORT, "front_transition_altitude_loss"
            done = (elapsed >= mode.min_duration_s - 1e-9 and Va >= mode.transition_airspeed_mps
                    and alpha <= mode.max_alpha_rad)
            return ("fixed_wing" if done else None), None
        if key == "fixed_wing":
            if h < mode.guidance.altitude_m - mode.max_altitude_loss_m:
                return ABORT, "fixed_wing_altitude_loss"
            path = self.controller.guidance.path
            last = path.index == len(path.segments) - 1
            brake = m.back_transition.distance_m(ground_speed)  # PX4: from the ground speed
            return ("back_transition" if last and path.to_go_m <= brake else None), None
        if key == "back_transition":
            if h < self._h0 - mode.max_altitude_loss_m:
                return ABORT, "back_transition_altitude_loss"
            slow = elapsed >= mode.guidance.pitch_up_s - 1e-9 and ground_speed <= mode.exit_ground_speed_mps
            return ("hover" if slow or elapsed >= mode.timeout_s - 1e-9 else None), None  # its timeout ends it
        if key == "hover":
            near = math.hypot(p_ned[0] - self.pad[0], p_ned[1] - self.pad[1]) <= mode.capture_radius_m
            ok = near and speed <= mode.speed_tolerance_mps
            return ("landing" if self._settled(t, ok, mode.settle_s) else None), None
        return None, None

    def step(self, t: float, x13: np.ndarray, sensitivity: np.ndarray, air_data: np.ndarray,
             specific_force: np.ndarray | None = None) -> MissionOutput:
        """u(k) from the active mode's controller (Controller.step's arguments), then the
        mode's exit conditions on the measured state."""
        events, self._pending = self._pending, []
        flying = self.mode
        out = self.controller.step(t, x13, sensitivity, air_data, specific_force)
        events.extend(out.events)
        if self.key == "fixed_wing" and self.controller.guidance.path.index != self._segment:
            path = self.controller.guidance.path
            self._segment = path.index
            events.append(f"{SEGMENT_EVENT}{path.segment.kind}{path.index}")
        e = x13[6:10] / np.linalg.norm(x13[6:10])
        p_ned = (float(x13[0]), float(x13[1]), float(x13[2]))
        v_ned = rotate(tuple(e.tolist()), tuple(x13[3:6].tolist()))
        if self._t0 is None:
            self._t0, self._h0 = t, -p_ned[2]
        Va = float(out.air_data[0])  # the airspeed the step flew on
        key, reason = self._next(t, p_ned, v_ned, Va, float(air_data[1]))
        if reason is not None:
            self._abort(reason, out.command, tuple(e.tolist()))
        elif key is not None:
            self._enter(key, out.command, tuple(e.tolist()))
        return MissionOutput(out.command, out.reference, out.gains, out.errors, tuple(events), out.signal_values,
                             out.wind_ned, out.air_data, flying)
