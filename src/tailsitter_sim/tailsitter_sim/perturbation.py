"""Vehicle perturbations and in-flight faults: the plant's departures from its vehicle file.

``Perturbation`` (``SimConfig.perturbation``) changes the vehicle the simulator integrates for
the whole flight; ``perturbed_vehicle`` builds that vehicle once. Whoever stands for the
flight computer (trim, initial command, controller, identifiers) keeps the nominal vehicle.
The faults (``SimConfig.faults``) change the plant at a sim time: ``Simulator.step`` applies
each at the first step boundary at or after its ``t`` (``clock.step_at``), before the substeps.

Scales are relative to the flight's start (the perturbed vehicle): a later fault of the same
kind and channel replaces the earlier one's scale instead of compounding it.
"""
from __future__ import annotations

import math
from typing import Annotated, Literal, Union

from pydantic import Field

from .frames import INPUT_NAMES
from .validation import FrozenConfig
from .vehicle import Vehicle

SURFACES = ("delta_a", "delta_e", "delta_r")

# Every aerodynamic coefficient multiplying a surface's deflection (eqs 13-18). The slipstream
# terms (dynamics.slipstream_surfaces) use the same coefficients, so a scale on them covers both.
SURFACE_DERIVATIVES = {
    "delta_a": ("C_Yda", "C_lda", "C_nda"),
    "delta_e": ("C_Lde", "C_Dde", "C_mde"),
    "delta_r": ("C_Ydr", "C_ldr", "C_ndr"),
}


def _scale(description: str):
    return Field(1.0, gt=0, description=description)


class SurfaceEffectiveness(FrozenConfig):
    """Scale on every control derivative of each surface (dimensionless, > 0; 1 = nominal)."""

    delta_a: float = _scale("aileron: C_Yda, C_lda, C_nda")
    delta_e: float = _scale("elevator: C_Lde, C_Dde, C_mde")
    delta_r: float = _scale("rudder: C_Ydr, C_ldr, C_ndr")


class Perturbation(FrozenConfig):
    """The plant's vehicle against the vehicle file: scales (dimensionless, > 0) and an offset."""

    mass_scale: float = _scale("mass (weight and translational inertia)")
    inertia_scale: float = _scale("Jx, Jy, Jz and Jxz together")
    thrust_scale: float = _scale(
        "the propeller's thrust term (k_motor delta_t)^2: k_motor times sqrt(scale); the roll torque stays")
    surface_effectiveness: SurfaceEffectiveness = SurfaceEffectiveness()
    cm0_offset: float = Field(0.0, description="added to C_m0 (dimensionless): a CG shift's pitching moment")


def perturbed_vehicle(vehicle: Vehicle, perturbation: Perturbation) -> Vehicle:
    """``vehicle`` with ``perturbation`` applied (the vehicle itself for the nominal one)."""
    if perturbation == Perturbation():
        return vehicle
    ph, prop, aero = vehicle.physical, vehicle.propeller, vehicle.aerodynamics
    s = perturbation.inertia_scale
    physical = ph.model_copy(update={"mass": ph.mass * perturbation.mass_scale,
                                     "Jx": ph.Jx * s, "Jy": ph.Jy * s, "Jz": ph.Jz * s, "Jxz": ph.Jxz * s})
    propeller = prop.model_copy(update={"k_motor": prop.k_motor * math.sqrt(perturbation.thrust_scale)})
    coefficients = {name: getattr(aero, name) * getattr(perturbation.surface_effectiveness, surface)
                    for surface, names in SURFACE_DERIVATIVES.items() for name in names}
    coefficients["C_m0"] = aero.C_m0 + perturbation.cm0_offset
    return vehicle.model_copy(update={"physical": physical, "propeller": propeller,
                                      "aerodynamics": aero.model_copy(update=coefficients)})


class _Fault(FrozenConfig):
    t: float = Field(ge=0, description="s of sim time; acts from the first step boundary at or after it")


class ThrustScaleFault(_Fault):
    """From t on the thrust term is ``value`` times the flight's start (as ``thrust_scale``)."""

    kind: Literal["thrust_scale"]
    value: float = Field(gt=0, description="dimensionless, > 0")


class SurfaceEffectivenessFault(_Fault):
    """From t on the surface's control derivatives are ``value`` times the flight's start."""

    kind: Literal["surface_effectiveness"]
    channel: Literal["delta_a", "delta_e", "delta_r"]
    value: float = Field(gt=0, description="dimensionless, > 0")


class SurfaceStuckFault(_Fault):
    """From t on the input stays at ``value`` whatever is commanded (the actuator lag bypassed:
    it jumps there at t). ``delta_t`` is a throttle stuck at ``value`` (0..1)."""

    kind: Literal["surface_stuck"]
    channel: Literal["delta_a", "delta_e", "delta_t", "delta_r"]
    value: float = Field(description="rad for a surface, 0..1 for delta_t; within the vehicle's limits")


Fault = Annotated[Union[ThrustScaleFault, SurfaceEffectivenessFault, SurfaceStuckFault], Field(discriminator="kind")]


def stuck_value_problems(faults, delta_min, delta_max) -> list[str]:
    """``faults.N.value: ...`` for each surface_stuck fault whose value is beyond the limits
    ``delta_min``/``delta_max`` ([da de dt dr], rad and 0..1, e.g. ``Plant.delta_min``)."""
    problems = []
    for index, fault in enumerate(faults):
        if isinstance(fault, SurfaceStuckFault):
            i = INPUT_NAMES.index(fault.channel)
            if not delta_min[i] <= fault.value <= delta_max[i]:
                problems.append(f"faults.{index}.value: {fault.channel} stuck at {fault.value} is beyond the "
                                f"vehicle's limits [{delta_min[i]}, {delta_max[i]}]")
    return problems
