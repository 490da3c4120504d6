"""The phase schema: ONE pydantic model for every phase file (phases/*.yaml).

A phase file composes the other packages' models: ``sim`` is tailsitter_sim's SimConfig,
``identifiers`` holds tailsitter_wnn_id's WNNConfig / RLSConfig, ``excitation`` its
ExcitationConfig, ``controller`` tailsitter_awpid's ControllerConfig. Unknown keys are
rejected; every error names the bad key by its dotted path. No ROS import: each node rebuilds
its own section from ROS parameters with the same models.

``presets`` maps a name to a partial phase (a nested mapping) merged over the file before
validation (``--preset NAME``); the file itself is the default preset.

A channel set (``controller.channels``, or ``controller.channel_sets.<name>`` in a mission)
may be written ``{from_phase: NAME}``: phase NAME's ``controller.channels`` (NAME a shipped
phase or a file, relative to the referring file's folder), under NAME's preset of the name
the referring phase is loaded with if NAME defines one (else NAME's default), with any
channels written beside ``from_phase`` merged over them. So the mission flies the single
phases' channels and cannot drift from them.
"""
from __future__ import annotations

import copy
import importlib.resources
from pathlib import Path
from typing import Any, Iterator, Literal, Union

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from tailsitter_awpid import live as awpid_live
from tailsitter_awpid.command import make_command_source
from tailsitter_awpid.config import ControllerConfig
from tailsitter_sim import Plant, SimConfig
from tailsitter_sim.frames import STATE_NAMES, x13_from_state12
from tailsitter_sim.clock import StepSchedule, step_at
from tailsitter_sim.perturbation import SurfaceStuckFault, stuck_value_problems
from tailsitter_sim.ros.topics import parameter_event_name
from tailsitter_sim.validation import error_lines
from tailsitter_wnn_id.excitation import ExcitationConfig
from tailsitter_wnn_id import live as wnn_id_live
from tailsitter_wnn_id.factory import IdentifierBank, check_update_periods, identifier_configs

from ..command_source import load_command_source

PHASES = ("identification", "takeoff", "cruise", "landing", "mission")


class PhaseConfigError(ValueError):
    """A phase name, file, preset or key is bad; the message names it."""


class StrictModel(BaseModel):
    """Unknown keys, NaN and infinities are errors."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class InitialState(StrictModel):
    """The paper's 12-state initial condition (Tables 1, 3, 5): m, m/s, rad/s, rad (NED/FRD)."""

    pn: float
    pe: float
    pd: float
    u: float
    v: float
    w: float
    p: float
    q: float
    r: float
    phi: float
    theta: float
    psi: float
    velocity_relative_to: Literal["ground", "air"] = Field(
        "ground", description="u v w over the ground (the plant's state), or relative to the air at t = 0: "
        "the air's velocity then (steady wind plus the first gust sample) is added (flight.initial_x13)")
    notes: str = Field("", description="how the table's values were read")

    @model_validator(mode="after")
    def _air_relative_start_is_airborne(self) -> "InitialState":
        if self.velocity_relative_to == "air" and self.pd >= 0.0:
            raise ValueError(f"velocity_relative_to: air needs an airborne start (pd < 0 m), got pd = {self.pd}")
        return self

    def y12(self) -> np.ndarray:
        return np.array([getattr(self, name) for name in STATE_NAMES])

    def x13(self) -> np.ndarray:
        return x13_from_state12(self.y12())


class Command(StrictModel):
    """Actuator command: surfaces in rad, throttle 0..1."""

    delta_a: float
    delta_e: float
    delta_t: float = Field(ge=0, le=1)
    delta_r: float

    def array(self) -> np.ndarray:
        return np.array([self.delta_a, self.delta_e, self.delta_t, self.delta_r])


InitialCommand = Union[Literal["trim_hover", "trim_level"], Command]
"""u(-1): explicit, or the plant's trim (tailsitter_sim.trim) at the initial state's attitude."""


class IdentifiersConfig(StrictModel):
    """Which identifiers run (name -> config of tailsitter_wnn_id) and which one drives the
    controller's gain adaptation with its sensitivity."""

    drive: str
    run: dict[str, Any] = Field(min_length=1)

    @field_validator("run")
    @classmethod
    def _validate_each(cls, run: dict[str, Any]) -> dict[str, Any]:
        return identifier_configs(run, "run")

    @model_validator(mode="after")
    def _drive_runs(self) -> "IdentifiersConfig":
        if self.drive not in self.run:
            raise ValueError(f"drive: {self.drive!r} is not among the identifiers run {sorted(self.run)}")
        return self


class Criterion(StrictModel):
    """Passed when the criterion's value is below ``threshold`` (unit: see metrics.CRITERIA)."""

    threshold: float

    @property
    def limit(self) -> float:
        """The bound the value is judged against (a figure's threshold line)."""
        return self.threshold


class AltitudeHoldCriterion(Criterion):
    """max |h - target_m| over the last window_s of the run."""

    target_m: float
    window_s: float = Field(gt=0)


class WindTiltAllowance(StrictModel):
    """The tilt a wind needs: the allowed tilt at each step is
    min(cap_deg, max(threshold, atan(k |w|^2 / g) + margin_deg)), w the controller's recorded
    horizontal wind estimate (m/s), k = lean_coefficient_per_m (|a_w| = k |w|^2, the hover
    drag per mass: the controller's controller.wind.hover_drag_per_mass_per_m)."""

    margin_deg: float = Field(gt=0, description="deg beyond the wind's lean")
    cap_deg: float = Field(gt=0, le=25.0, description="deg, never more than this")
    lean_coefficient_per_m: float = Field(gt=0, description="1/m, k of |a_w| = k |w|^2")
    gravity_mps2: float = Field(9.81, gt=0)


class TiltCriterion(Criterion):
    """Max tilt after lift-off (deg); with ``wind``, the max of tilt minus its wind allowance
    above ``threshold`` (WindTiltAllowance), plus ``threshold``: below ``threshold`` exactly
    when the tilt stayed below the allowance at every step, and the plain max tilt in calm air."""

    wind: WindTiltAllowance | None = None


class RMSCriterion(Criterion):
    """RMS of a tracking error from settle_s after the start to the end."""

    settle_s: float = Field(0.0, ge=0)


class MinimumCriterion(StrictModel):
    """Passed when the criterion's value is above ``minimum`` (a lower bound)."""

    minimum: float

    @property
    def limit(self) -> float:
        """The bound the value is judged against (a figure's threshold line)."""
        return self.minimum


class LegCriterion(Criterion):
    """Over the route's straight legs, from settle_s after each leg's start."""

    settle_s: float = Field(0.0, ge=0)


class CriteriaConfig(StrictModel):
    """The success criteria of a phase (each optional; metrics.CRITERIA computes them)."""

    identification_warmup_s: float = Field(2.0, ge=0, description="s excluded from identification RMS")
    altitude_hold_error: AltitudeHoldCriterion | None = None
    horizontal_drift: Criterion | None = None
    tilt_after_liftoff: TiltCriterion | None = None
    rms_airspeed_error: RMSCriterion | None = None
    rms_altitude_error: RMSCriterion | None = None
    rms_roll_error: RMSCriterion | None = None
    rms_pitch_error: RMSCriterion | None = None
    rms_yaw_error: RMSCriterion | None = None
    touchdown_vertical_speed: Criterion | None = None
    touchdown_tilt: Criterion | None = None
    bounce_height: Criterion | None = None
    front_transition_altitude_loss: Criterion | None = None
    back_transition_altitude_loss: Criterion | None = None
    transition_min_height: MinimumCriterion | None = None
    front_transition_duration: Criterion | None = None
    back_transition_duration: Criterion | None = None
    leg_cross_track_rms: LegCriterion | None = None
    landing_distance_from_pad: Criterion | None = None
    no_abort: Criterion | None = None

    def items(self) -> Iterator[tuple[str, Criterion | MinimumCriterion]]:
        for name in type(self).model_fields:
            spec = getattr(self, name)
            if isinstance(spec, (Criterion, MinimumCriterion)):
                yield name, spec


class ParameterChange(StrictModel):
    """One scheduled change: at ``t`` (s of sim time), ``node``'s parameter ``name`` := ``value``."""

    t: float = Field(ge=0, description="s; acts from the first step boundary at or after it")
    node: Literal["awpid", "wnn_id"]
    name: str = Field(description="the parameter as the node declares it, e.g. controller.channels.delta_e.gains.kp")
    value: Union[bool, int, float, str]

    def event_name(self) -> str:
        """The event that announces it: ``parameter:<node>/<name>=<value>``."""
        return parameter_event_name(self.node, self.name, self.value)


LIVE_APPLY = {"awpid": awpid_live.apply, "wnn_id": wnn_id_live.apply}
"""node -> the function that applies one of its live parameters (the node's own, ROS-free)."""


class PhaseConfig(StrictModel):
    """One phase run: vehicle, sim, initial condition, identifiers, controller, criteria."""

    phase: Literal["identification", "takeoff", "cruise", "landing", "mission"]
    description: str
    preset: str = Field("default", description="the preset this configuration was resolved with")
    vehicle: str = Field(description="shipped vehicle name or path (tailsitter_sim.load_vehicle)")
    sim: SimConfig
    initial_state: InitialState
    initial_command: InitialCommand
    identifiers: IdentifiersConfig
    controller: ControllerConfig | None = None
    excitation: ExcitationConfig | None = None
    duration_s: float = Field(gt=0)
    criteria: CriteriaConfig
    deviations: list[str] = Field(description="every deviation from the paper's tables, and why")
    parameter_schedule: list[ParameterChange] = Field(
        default_factory=list, description="live parameter changes at sim times (flight.parameters)")
    command_source: str | None = Field(
        None, description="'package.module:factory' of a controller of your own, flown in process instead of "
                          "the AWPID (tailsitter_bringup.command_source, docs/extending.md); None: the phase's own")

    @model_validator(mode="after")
    def _sections_match_phase(self) -> "PhaseConfig":
        if self.phase == "identification":
            if self.excitation is None or self.controller is not None:
                raise ValueError("identification: needs an 'excitation' section and no 'controller'")
        elif self.controller is None:
            raise ValueError(f"{self.phase}: needs a 'controller' section")
        elif abs(self.controller.dt_s * self.sim.rate_hz - 1.0) > 1e-9:
            raise ValueError(f"controller.dt_s {self.controller.dt_s} differs from 1 / sim.rate_hz {1 / self.sim.rate_hz}")
        else:
            for path, vehicle in self.controller.air_data_vehicles().items():
                if vehicle != self.vehicle:  # the flight computer's model is of the vehicle it flies
                    raise ValueError(f"controller.{path}.vehicle: {vehicle!r} is not the phase's vehicle {self.vehicle!r}")
        check_update_periods(self.identifiers.run, self.sim.rate_hz, "identifiers.run")
        if round(self.duration_s * self.sim.rate_hz) < 1:
            raise ValueError(f"duration_s {self.duration_s} s is shorter than one step "
                             f"(1 / sim.rate_hz = {1 / self.sim.rate_hz} s)")
        return self

    @model_validator(mode="after")
    def _faults_within_phase(self) -> "PhaseConfig":
        steps = round(self.duration_s * self.sim.rate_hz)
        for index, fault in enumerate(self.sim.faults):
            if step_at(fault.t, self.sim.rate_hz) >= steps:
                raise ValueError(f"sim.faults.{index}.t: {fault.t} s is after the last step boundary "
                                 f"{(steps - 1) / self.sim.rate_hz} s of the phase (duration_s {self.duration_s} s): "
                                 "the fault would never act")
        if any(isinstance(fault, SurfaceStuckFault) for fault in self.sim.faults):
            plant = Plant(self.vehicle)
            problems = stuck_value_problems(self.sim.faults, plant.delta_min, plant.delta_max)
            if problems:
                raise ValueError("; ".join(f"sim.{problem}" for problem in problems))
        return self

    @field_validator("command_source")
    @classmethod
    def _command_source_imports(cls, spec: str | None) -> str | None:
        if spec is not None:
            load_command_source(spec)  # ValueError naming the spec: an import error, no such factory
        return spec

    @model_validator(mode="after")
    def _schedule_applies(self) -> "PhaseConfig":
        """Every scheduled change acts within the phase and is one its node accepts, in time
        order (checked on the phase's own controller and identifiers)."""
        if not self.parameter_schedule:
            return self
        steps = round(self.duration_s * self.sim.rate_hz)
        targets = {"awpid": make_command_source(self.controller, self.excitation, np.zeros(4), 0),
                   "wnn_id": IdentifierBank(self.identifiers.run, 0)}
        due = StepSchedule(((c.t, (i, c)) for i, c in enumerate(self.parameter_schedule)), self.sim.rate_hz)
        for k, (index, change) in due.pending:
            if k >= steps:
                raise ValueError(f"parameter_schedule.{index}.t: {change.t} s is after the last step boundary "
                                 f"{(steps - 1) / self.sim.rate_hz} s of the phase: the change would never act")
            try:
                LIVE_APPLY[change.node](targets[change.node], change.name, change.value)
            except ValueError as err:
                raise ValueError(f"parameter_schedule.{index} ({change.node}): {err}") from None
        return self

    def resolved_yaml(self) -> str:
        """The validated configuration as YAML (what a run folder keeps)."""
        return yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False)


DISCRIMINATORS = ("kind", "law")
"""Keys that choose the model of a mapping (a guidance ``kind``, an adaptation ``law``, ...)."""


def _same_model(base: dict, override: dict) -> bool:
    """Whether ``override`` keeps the model ``base`` is: no discriminator changes value."""
    return all(override[key] == base[key] for key in DISCRIMINATORS if key in override and key in base)


def deep_merge(base: dict, override: dict) -> dict:
    """``override`` merged over ``base``: nested mappings merged, everything else replaced, and a
    mapping that names another model (another ``kind`` or ``law``) replaces the base's whole,
    since the other model's keys do not apply (``adaptation: {law: none}`` over a ``mit`` law)."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict) and _same_model(out[key], value):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def phase_file(name_or_path: str | Path) -> tuple[str, str]:
    """(text, source) of a shipped phase (``takeoff``) or of a phase file path."""
    name = str(name_or_path)
    if name in PHASES:
        resource = importlib.resources.files("tailsitter_bringup") / "phases" / f"{name}.yaml"
        return resource.read_text(), f"phases/{name}.yaml"
    path = Path(name_or_path)
    if not path.is_file():
        raise PhaseConfigError(f"phase {name!r}: neither one of {list(PHASES)} nor a file")
    return path.read_text(), str(path)


CHANNELS_FROM = "from_phase"
"""The key of a channel set that takes another phase file's ``controller.channels``."""


def _read_phase(name_or_path: str | Path) -> tuple[dict, dict[str, dict], str]:
    """(raw mapping without its presets, the presets, source) of a phase file;
    PhaseConfigError naming the file, or its bad preset, if it is not one."""
    text, source = phase_file(name_or_path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise PhaseConfigError(f"{source}: not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise PhaseConfigError(f"{source}: the top level must be a mapping")
    presets = data.pop("presets", None) or {}
    if not isinstance(presets, dict):
        raise PhaseConfigError(f"{source}: presets must map each preset's name to a partial phase")
    for name, partial in presets.items():
        if not isinstance(partial, dict):
            raise PhaseConfigError(f"{source}: presets.{name} must be a mapping (a partial phase), not {partial!r}")
    return data, presets, source


def _referenced_channels(name: Any, preset: str, where: str, base: Path | None) -> dict:
    """Phase ``name``'s ``controller.channels`` under its preset ``preset`` (its default if it
    has none of that name); a relative file name is taken from ``base`` (the referring file's
    folder; None for a shipped phase); ``where`` names the referring key in errors."""
    if not isinstance(name, str):
        raise PhaseConfigError(f"{where}: {name!r} is not a phase name or file")
    if name not in PHASES and base is not None:  # an absolute name stays itself under /
        name = str(base / name)
    try:
        data, presets, source = _read_phase(name)
    except PhaseConfigError as err:
        raise PhaseConfigError(f"{where}: {err}") from None
    controller = data.get("controller")
    channels = controller.get("channels") if isinstance(controller, dict) else None
    if not isinstance(channels, dict) or CHANNELS_FROM in channels:
        raise PhaseConfigError(f"{where}: {source} has no controller.channels of its own to take")
    if preset != "default" and preset in presets:
        return deep_merge({"controller": controller}, presets[preset])["controller"]["channels"]
    return channels


def resolve_channel_references(data: dict, source: str, preset: str, base: Path | None = None) -> None:
    """Replace, in place, each ``{from_phase: NAME, ...}`` channel set of ``data`` (the phase
    of ``source`` with its preset ``preset`` and any overrides merged) by NAME's channels with
    the rest merged over them (:func:`_referenced_channels`; ``base`` its relative files' folder)."""
    controller = data.get("controller")
    if not isinstance(controller, dict):
        return
    sets = controller.get("channel_sets")
    places = [("controller.channels", controller, "channels")]
    if isinstance(sets, dict):
        places += [(f"controller.channel_sets.{name}", sets, name) for name in sets]
    for where, parent, key in places:
        written = parent.get(key)
        if isinstance(written, dict) and CHANNELS_FROM in written:
            extra = {k: v for k, v in written.items() if k != CHANNELS_FROM}
            taken = _referenced_channels(written[CHANNELS_FROM], preset, f"{source}: {where}.{CHANNELS_FROM}", base)
            parent[key] = deep_merge(taken, extra)


def load_phase(name_or_path: str | Path, preset: str = "default", overrides: dict | None = None) -> PhaseConfig:
    """Load, merge ``preset`` and ``overrides`` (nested mapping) and validate a phase.

    Raises PhaseConfigError naming the bad file, preset or key.
    """
    data, presets, source = _read_phase(name_or_path)
    if preset != "default":
        if preset not in presets:
            raise PhaseConfigError(f"{source}: preset {preset!r} not defined; presets: {['default', *presets]}")
        data = deep_merge(data, presets[preset])
        data["preset"] = preset
    data.setdefault("preset", preset)  # a resolved file keeps the preset it was made with
    if overrides:
        data = deep_merge(data, overrides)
    base = None if str(name_or_path) in PHASES else Path(source).parent
    resolve_channel_references(data, source, preset, base)
    try:
        return PhaseConfig.model_validate(data)
    except ValidationError as err:
        raise PhaseConfigError(f"{source} (preset {preset}): {'; '.join(error_lines(err))}") from None


def phase_presets(name_or_path: str | Path) -> list[str]:
    """Names of the presets a phase file offers (always starting with 'default')."""
    return ["default", *_read_phase(name_or_path)[1]]
