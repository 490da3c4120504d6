"""The campaign file: the axes whose product is the set of flights (docs/campaigns.md).

::

    name: smoke
    phases: [takeoff, cruise]            # shipped phase names (or phase file paths)
    seeds: {start: 0, count: 4}          # or a list of seeds
    turbulence: [none, light]            # sim.turbulence levels
    sensor_noise: [true]                 # sim.sensor_noise.enabled
    overrides: {duration_s: 2.0}         # nested phase overrides for every run (optional)
    perturbations:                       # name -> plant perturbation set
      nominal: {}
      heavy: {mass_scale: 1.25}
      thrust_loss: {faults: [{t: 10.0, kind: thrust_scale, value: 0.7}]}
      laggy: {actuator_lag: {delta_e: 0.05}}
    variants:                            # name -> how the controller differs
      adaptive: {}
      frozen: {freeze_adaptation: true}
      paper: {preset: paper}
      rls: {overrides: {identifiers: {drive: rls}}}
      detuned: {gain_scale: {kp: 0.5, ki: 0.5}}   # every channel's starting kp, ki x0.5
    recovery: {tuned: frozen, detuned: detuned_frozen, adapted: detuned}   # optional

Unknown keys are errors and every error names its key. The values of a perturbation set and
of the overrides are validated by the phase schema when the run set is resolved
(``runset.resolve``), before any flight.
"""
from __future__ import annotations

import importlib.resources
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from tailsitter_sim import SimConfig
from tailsitter_sim.validation import error_lines

TurbulenceLevel = SimConfig.model_fields["turbulence"].annotation
"""The sim's turbulence levels (one definition: tailsitter_sim.SimConfig)."""

NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]*$"
"""Campaign, perturbation and variant names: they become CSV cells, labels and file names."""

SIM_KEYS_OF_PERTURBATION_SET = ("actuator_lag", "wind_ned")
"""Perturbation-set keys that are SimConfig keys of their own (sim.<key>); ``faults`` goes to
sim.faults and every other key to sim.perturbation.<key>."""


class CampaignFileError(ValueError):
    """The campaign file is unreadable or a key is bad; the message names it."""


class StrictModel(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class SeedRange(StrictModel):
    """Seeds start, start + 1, ..., start + count - 1."""

    start: int = Field(ge=0)
    count: int = Field(ge=1)


class PerturbationSet(BaseModel):
    """One named plant perturbation: ``sim.perturbation`` keys, ``faults`` (sim.faults) and the
    sim's own ``actuator_lag`` / ``wind_ned``. The phase schema validates the values."""

    model_config = ConfigDict(extra="allow", frozen=True)

    faults: list[Any] | None = None
    actuator_lag: Any = None
    wind_ned: Any = None

    def phase_overrides(self) -> dict:
        """The nested phase overrides of this set ({} for the nominal, empty set)."""
        sim: dict[str, Any] = {key: getattr(self, key) for key in SIM_KEYS_OF_PERTURBATION_SET
                               if getattr(self, key) is not None}
        if self.model_extra:
            sim["perturbation"] = dict(self.model_extra)
        if self.faults is not None:
            sim["faults"] = list(self.faults)
        return {"sim": sim} if sim else {}


class GainScale(StrictModel):
    """Factors on every channel's starting kp, ki, kd (dimensionless, > 0)."""

    kp: float = Field(1.0, gt=0)
    ki: float = Field(1.0, gt=0)
    kd: float = Field(1.0, gt=0)


class Variant(StrictModel):
    """How the controller of a variant differs: a preset of the phase file, nested overrides
    merged over it, ``gain_scale`` (every channel's starting gains times these factors, the
    bounds kept: a detuned start) and ``freeze_adaptation`` (every channel's adaptation law
    ``none``; the identifiers still learn)."""

    preset: str = "default"
    overrides: dict[str, Any] = Field(default_factory=dict)
    gain_scale: GainScale = Field(default_factory=GainScale)
    freeze_adaptation: bool = False


class Recovery(StrictModel):
    """Three variants whose main tracking RMS gives the share of a detuned start's RMS gap that
    the adaptation wins back (summary.md): ``tuned`` and ``detuned`` frozen, ``adapted`` the
    detuned start adapting."""

    tuned: str
    detuned: str
    adapted: str


def _unique(values: list, what: str) -> list:
    repeated = sorted({str(v) for v in values if values.count(v) > 1})
    if repeated:
        raise ValueError(f"{what} repeated: {', '.join(repeated)}")
    return values


AXIS_OWNED_KEYS = (("sim", "turbulence"), ("sim", "sensor_noise", "enabled"), ("sim", "perturbation"),
                   ("sim", "faults"))
"""Phase keys the campaign's axes set: an override may not set them too."""


def _sets_key(overrides: dict, path: tuple[str, ...]) -> bool:
    node: Any = overrides
    for key in path:
        if not isinstance(node, dict) or key not in node:
            return False
        node = node[key]
    return True


class Campaign(StrictModel):
    """A campaign file (module docstring)."""

    name: str = Field(pattern=NAME_PATTERN)
    description: str = ""
    phases: list[str] = Field(min_length=1, description="shipped phase names or phase file paths")
    seeds: SeedRange | list[int] = Field(description="{start, count} or a list of seeds >= 0")
    turbulence: list[TurbulenceLevel] = Field(["none"], min_length=1)  # type: ignore[valid-type]
    sensor_noise: list[bool] = Field([False], min_length=1)
    overrides: dict[str, Any] = Field(default_factory=dict, description="nested phase overrides, every run")
    perturbations: dict[str, PerturbationSet] = Field(
        default_factory=lambda: {"nominal": PerturbationSet()}, min_length=1)
    variants: dict[str, Variant] = Field(default_factory=lambda: {"default": Variant()}, min_length=1)
    recovery: Recovery | None = Field(None, description="variants compared by summary.md's recovery table")

    @field_validator("phases", "turbulence", "sensor_noise")
    @classmethod
    def _no_repeats(cls, values: list, info) -> list:
        return _unique(values, info.field_name)

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, seeds: SeedRange | list[int]) -> SeedRange | list[int]:
        if isinstance(seeds, list):
            if not seeds:
                raise ValueError("seeds: the list is empty")
            if min(seeds) < 0:
                raise ValueError(f"seeds must be >= 0, got {min(seeds)}")
            _unique(seeds, "seeds")
        return seeds

    @field_validator("perturbations", "variants")
    @classmethod
    def _names(cls, named: dict, info) -> dict:
        for name in named:
            if not re.match(NAME_PATTERN, name):
                raise ValueError(f"{info.field_name}: name {name!r} must match {NAME_PATTERN}")
        return named

    @model_validator(mode="after")
    def _recovery_names_variants(self) -> "Campaign":
        if self.recovery is not None:
            for role, name in self.recovery.model_dump().items():
                if name not in self.variants:
                    raise ValueError(f"recovery.{role}: {name!r} is not a variant ({', '.join(self.variants)})")
        return self

    @model_validator(mode="after")
    def _overrides_leave_axes_alone(self) -> "Campaign":
        owned = list(AXIS_OWNED_KEYS)
        for key in SIM_KEYS_OF_PERTURBATION_SET:
            if any(getattr(p, key) is not None for p in self.perturbations.values()):
                owned.append(("sim", key))
        sources = [("overrides", self.overrides)]
        sources += [(f"variants.{name}.overrides", v.overrides) for name, v in self.variants.items()]
        for where, overrides in sources:
            for path in owned:
                if _sets_key(overrides, path):
                    raise ValueError(f"{where}: sets {'.'.join(path)}, which the campaign's axes set "
                                     "(turbulence, sensor_noise, perturbations)")
        return self

    def seed_list(self) -> list[int]:
        if isinstance(self.seeds, SeedRange):
            return list(range(self.seeds.start, self.seeds.start + self.seeds.count))
        return list(self.seeds)


def shipped_campaigns() -> list[str]:
    """Names of the campaign files shipped in tailsitter_bringup/campaigns."""
    folder = importlib.resources.files("tailsitter_bringup") / "campaigns"
    return sorted(Path(entry.name).stem for entry in folder.iterdir() if entry.name.endswith(".yaml"))


def campaign_path(name_or_path: str | Path) -> Path:
    """The path of a campaign file, or of a shipped campaign given by name (``smoke``)."""
    path = Path(name_or_path)
    if path.exists() or str(name_or_path) not in shipped_campaigns():
        return path
    return Path(str(importlib.resources.files("tailsitter_bringup") / "campaigns" / f"{name_or_path}.yaml"))


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file; CampaignFileError names the file and the bad key."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as err:
        raise CampaignFileError(f"{path}: cannot read ({err.strerror}); the shipped campaigns are "
                                f"{', '.join(shipped_campaigns())}") from None
    except yaml.YAMLError as err:
        raise CampaignFileError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise CampaignFileError(f"{path}: the top level must be a mapping")
    try:
        return Campaign.model_validate(data)
    except ValidationError as err:
        raise CampaignFileError(f"{path}: {'; '.join(error_lines(err))}") from None
