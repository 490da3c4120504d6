"""Vehicle parameter files: pydantic models, validation and loading.

A vehicle is a YAML file (units in the comments of each shipped file and in the field
descriptions here). Shipped vehicles live in ``tailsitter_sim/vehicles/`` and are loaded by
name (``load_vehicle("vbat")``); any other file by path. Every bad, missing or unknown key is
reported as a ``VehicleConfigError`` that names it.
"""
from __future__ import annotations

import importlib.resources
import math
from functools import lru_cache
from pathlib import Path

import yaml
from pydantic import Field, ValidationError, model_validator

from .validation import FrozenConfig as _Section
from .validation import error_lines


class VehicleConfigError(ValueError):
    """A vehicle file is missing, unreadable, or has a bad, missing or unknown key."""


class Physical(_Section):
    mass: float = Field(gt=0, description="kg")
    gravity: float = Field(gt=0, description="m/s^2")
    rho: float = Field(gt=0, description="air density, kg/m^3")
    Jx: float = Field(gt=0, description="kg m^2, about body x (forward)")
    Jy: float = Field(gt=0, description="kg m^2, about body y (right)")
    Jz: float = Field(gt=0, description="kg m^2, about body z (down)")
    Jxz: float = Field(description="kg m^2, product of inertia")

    @model_validator(mode="after")
    def _inertia_is_physical(self):
        if self.Jx * self.Jz <= self.Jxz ** 2:
            raise ValueError("Jx*Jz must exceed Jxz^2 (Gamma > 0)")
        return self


class Geometry(_Section):
    S: float = Field(gt=0, description="wing area, m^2")
    b: float = Field(gt=0, description="span, m")
    c: float = Field(gt=0, description="mean chord, m")


class Aerodynamics(_Section):
    """Coefficients of eqs 13-18 (dimensionless, per rad) and the lift blend of B&M eq 4.9."""

    e: float = Field(gt=0, le=1, description="Oswald efficiency")
    M: float = Field(gt=0, description="sigmoid transition rate, 1/rad")
    alpha0: float = Field(gt=0, description="stall angle of the sigmoid blend, rad")
    C_L0: float
    C_La: float
    C_Lq: float
    C_Lde: float
    C_Dp: float = Field(ge=0)
    C_Dq: float
    C_Dde: float
    C_m0: float
    C_ma: float
    C_mq: float
    C_mde: float
    C_Y0: float
    C_Yb: float
    C_Yp: float
    C_Yr: float
    C_Yda: float
    C_Ydr: float
    C_l0: float
    C_lb: float
    C_lp: float
    C_lr: float
    C_lda: float
    C_ldr: float
    C_n0: float
    C_nb: float
    C_np: float
    C_nr: float
    C_nda: float
    C_ndr: float


class Propeller(_Section):
    """First-edition B&M propeller (eq 13, 16): thrust 1/2 rho S_prop C_prop ((k_motor dt)^2 - Va^2)."""

    S_prop: float = Field(ge=0, description="propeller disc area, m^2")
    C_prop: float = Field(ge=0, description="dimensionless")
    k_motor: float = Field(ge=0, description="exit speed at full throttle, m/s")
    k_Tp: float = Field(ge=0, description="propeller torque constant, N m s^2/rad^2")
    k_Omega: float = Field(ge=0, description="propeller speed at full throttle, rad/s")


class Slipstream(_Section):
    """Control surfaces in the propeller slipstream (momentum theory)."""

    enabled: bool
    A_prop: float = Field(gt=0, description="actuator-disc area for momentum theory, m^2")
    surface_fraction: float = Field(
        ge=0, le=1, description="share of the surface-deflection terms that sees the slipstream")


class HighAlphaDrag(_Section):
    """Drag blended to a flat plate beyond stall, physical through 90 deg and beyond."""

    enabled: bool
    C_D90: float = Field(gt=0, description="flat-plate drag coefficient at alpha = 90 deg")


class HighAlphaMoment(_Section):
    """Pitching moment blended to a bounded flat-plate form beyond stall: C_m90 sin(alpha)."""

    enabled: bool
    C_m90: float = Field(lt=0, description="pitching-moment coefficient at alpha = 90 deg (nose down)")


class TailSitter(_Section):
    slipstream: Slipstream
    high_alpha_drag: HighAlphaDrag
    high_alpha_moment: HighAlphaMoment


class Actuators(_Section):
    """Symmetric surface limits in rad; throttle is always limited to 0..1."""

    delta_a_max: float = Field(gt=0, description="rad")
    delta_e_max: float = Field(gt=0, description="rad")
    delta_r_max: float = Field(gt=0, description="rad")


class Ground(_Section):
    """Flat ground at pd = 0 on which the vehicle stands on its tail."""

    max_touchdown_speed: float = Field(gt=0, description="vertical speed above which touchdown is a crash, m/s")
    max_tilt: float = Field(gt=0, lt=math.pi, description="body x axis from vertical above which touchdown is a crash, rad")


class Vehicle(_Section):
    name: str
    description: str
    physical: Physical
    geometry: Geometry
    aerodynamics: Aerodynamics
    propeller: Propeller
    tailsitter: TailSitter | None = None
    actuators: Actuators
    ground: Ground


def _format_validation_error(source: str, err: ValidationError) -> str:
    return f"invalid vehicle file {source}:\n" + "\n".join(f"  {line}" for line in error_lines(err))


def vehicle_from_dict(data: dict, source: str = "<dict>") -> Vehicle:
    """Validate a parsed vehicle mapping; raises VehicleConfigError naming each bad key."""
    if not isinstance(data, dict):
        raise VehicleConfigError(f"invalid vehicle file {source}: top level must be a mapping")
    try:
        return Vehicle.model_validate(data)
    except ValidationError as err:
        raise VehicleConfigError(_format_validation_error(source, err)) from None


def shipped_vehicles() -> list[str]:
    """Names of the vehicle files shipped in tailsitter_sim/vehicles/."""
    folder = importlib.resources.files("tailsitter_sim") / "vehicles"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


@lru_cache(maxsize=32)
def _parsed(text: str):
    """A vehicle file's YAML, parsed once per text: every Simulator builds two plants and a
    campaign worker flies many flights, and parsing costs milliseconds where validating the
    mapping costs a fraction of one. Read-only (``Vehicle.model_validate`` does not change it)."""
    return yaml.safe_load(text)


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """Load a shipped vehicle by name ("aerosonde", "vbat") or any vehicle YAML file by path."""
    text_name = str(name_or_path)
    if text_name in shipped_vehicles():
        resource = importlib.resources.files("tailsitter_sim") / "vehicles" / f"{text_name}.yaml"
        text, source = resource.read_text(), f"{text_name}.yaml"
    else:
        path = Path(name_or_path)
        if not path.is_file():
            raise VehicleConfigError(
                f"vehicle {text_name!r} is neither a shipped vehicle {shipped_vehicles()} nor a file")
        text, source = path.read_text(), str(path)
    try:
        data = _parsed(text)
    except yaml.YAMLError as err:
        raise VehicleConfigError(f"vehicle file {source} is not valid YAML: {err}") from None
    return vehicle_from_dict(data, source)
