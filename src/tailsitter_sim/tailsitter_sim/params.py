"""Flat float64 parameter vector that the compiled plant kernels read.

The kernels in ``dynamics`` are numba-compiled scalar code; they take the vehicle as one
float array indexed by the integer constants below (compile-time constants to numba), in the
order of ``PARAM_NAMES``. ``pack_vehicle`` is the only place that builds it.
"""
from __future__ import annotations

import numpy as np

from .vehicle import Vehicle

PARAM_NAMES = (
    "mass", "gravity", "rho", "Jy",
    "Gamma1", "Gamma2", "Gamma3", "Gamma4", "Gamma5", "Gamma6", "Gamma7", "Gamma8",
    "S", "b", "c", "AR",
    "e", "M", "alpha0",
    "C_L0", "C_La", "C_Lq", "C_Lde", "C_Dp", "C_Dq", "C_Dde",
    "C_m0", "C_ma", "C_mq", "C_mde",
    "C_Y0", "C_Yb", "C_Yp", "C_Yr", "C_Yda", "C_Ydr",
    "C_l0", "C_lb", "C_lp", "C_lr", "C_lda", "C_ldr",
    "C_n0", "C_nb", "C_np", "C_nr", "C_nda", "C_ndr",
    "S_prop", "C_prop", "k_motor", "k_Tp", "k_Omega",
    "slipstream_on", "A_prop", "surface_fraction",
    "high_alpha_on", "C_D90",
    "high_alpha_moment_on", "C_m90",
)
(MASS, GRAVITY, RHO, JY,
 GAMMA1, GAMMA2, GAMMA3, GAMMA4, GAMMA5, GAMMA6, GAMMA7, GAMMA8,
 S, B, C, AR,
 E_OSWALD, M_SIGMOID, ALPHA0,
 C_L0, C_LA, C_LQ, C_LDE, C_DP, C_DQ, C_DDE,
 C_M0, C_MA, C_MQ, C_MDE,
 C_Y0, C_YB, C_YP, C_YR, C_YDA, C_YDR,
 C_LL0, C_LLB, C_LLP, C_LLR, C_LLDA, C_LLDR,
 C_N0, C_NB, C_NP, C_NR, C_NDA, C_NDR,
 S_PROP, C_PROP, K_MOTOR, K_TP, K_OMEGA,
 SLIPSTREAM_ON, A_PROP, SURFACE_FRACTION,
 HIGH_ALPHA_ON, C_D90,
 HIGH_ALPHA_MOMENT_ON, C_M90) = range(len(PARAM_NAMES))


def gammas(Jx: float, Jy: float, Jz: float, Jxz: float) -> tuple[float, ...]:
    """Gamma1..Gamma8 of Beard & McLain eq 3.13 (the seed's printed definitions are wrong)."""
    Gamma = Jx * Jz - Jxz ** 2
    return (
        Jxz * (Jx - Jy + Jz) / Gamma,
        (Jz * (Jz - Jy) + Jxz ** 2) / Gamma,
        Jz / Gamma,
        Jxz / Gamma,
        (Jz - Jx) / Jy,
        Jxz / Jy,
        ((Jx - Jy) * Jx + Jxz ** 2) / Gamma,
        Jx / Gamma,
    )


def pack_vehicle(vehicle: Vehicle) -> np.ndarray:
    """The parameter vector of ``vehicle`` in ``PARAM_NAMES`` order (units as in the YAML)."""
    ph, geo, aero, prop = vehicle.physical, vehicle.geometry, vehicle.aerodynamics, vehicle.propeller
    values = {
        "mass": ph.mass, "gravity": ph.gravity, "rho": ph.rho, "Jy": ph.Jy,
        "S": geo.S, "b": geo.b, "c": geo.c, "AR": geo.b ** 2 / geo.S,
        "S_prop": prop.S_prop, "C_prop": prop.C_prop, "k_motor": prop.k_motor,
        "k_Tp": prop.k_Tp, "k_Omega": prop.k_Omega,
        "slipstream_on": 0.0, "A_prop": 1.0, "surface_fraction": 0.0,
        "high_alpha_on": 0.0, "C_D90": 0.0,
        "high_alpha_moment_on": 0.0, "C_m90": 0.0,
    }
    values.update(zip(("Gamma1", "Gamma2", "Gamma3", "Gamma4", "Gamma5", "Gamma6", "Gamma7", "Gamma8"),
                      gammas(ph.Jx, ph.Jy, ph.Jz, ph.Jxz)))
    values.update(aero.model_dump())
    if vehicle.tailsitter is not None:
        ts = vehicle.tailsitter
        slip, drag, moment = ts.slipstream, ts.high_alpha_drag, ts.high_alpha_moment
        if slip.enabled:
            values.update(slipstream_on=1.0, A_prop=slip.A_prop, surface_fraction=slip.surface_fraction)
        if drag.enabled:
            values.update(high_alpha_on=1.0, C_D90=drag.C_D90)
        if moment.enabled:
            values.update(high_alpha_moment_on=1.0, C_m90=moment.C_m90)
    return np.array([float(values[name]) for name in PARAM_NAMES])
