"""Forces, moments, rigid-body derivatives and the RK4 step: the compiled plant kernels.

Scalar code compiled with numba (``cache=True``, no fastmath, so results are IEEE-exact and
reproducible run to run). Frames: body FRD, world NED. ``P`` is the parameter vector of
``params.pack_vehicle``; ``x`` is x13 = [pn pe pd u v w e0 e1 e2 e3 p q r]; ``delta`` is
[delta_a delta_e delta_t delta_r]; ``wind_ned`` is the steady wind (m/s, NED) and
``gust_body`` the turbulence (m/s, body). Equation numbers: the paper (eq N) or Beard &
McLain, *Small Unmanned Aircraft* (B&M eq N.N). docs/model.md lists every deviation from the
paper's printed equations.
"""
from __future__ import annotations

import math

import numpy as np

from .jit import exact_jit as _jit
from .params import (
    A_PROP, AR, ALPHA0, B, C, C_D90, C_M90, C_DDE, C_DP, C_DQ, C_L0, C_LA, C_LDE, C_LL0, C_LLB,
    C_LLDA, C_LLDR, C_LLP, C_LLR, C_LQ, C_M0, C_MA, C_MDE, C_MQ, C_N0, C_NB, C_NDA, C_NDR,
    C_NP, C_NR, C_PROP, C_Y0, C_YB, C_YDA, C_YDR, C_YP, C_YR, E_OSWALD, GAMMA1, GAMMA2,
    GAMMA3, GAMMA4, GAMMA5, GAMMA6, GAMMA7, GAMMA8, GRAVITY, HIGH_ALPHA_MOMENT_ON, HIGH_ALPHA_ON, JY, K_MOTOR,
    K_OMEGA, K_TP, M_SIGMOID, MASS, RHO, S, S_PROP, SLIPSTREAM_ON, SURFACE_FRACTION,
)

VA_MIN = 1e-9  # m/s: below this airspeed alpha and beta are defined as 0 (forces scale with Va^2)


@_jit
def _logistic(z):
    """1 / (1 + exp(-z)) without overflow."""
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    ez = math.exp(z)
    return ez / (1.0 + ez)


@_jit
def body_to_ned(x, a, b, c):
    """R(e) [a b c]: a body-frame vector in NED, e = x[6:10] (B&M appendix B)."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    return ((e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3) * a + 2 * (e1 * e2 - e3 * e0) * b + 2 * (e1 * e3 + e2 * e0) * c,
            2 * (e1 * e2 + e3 * e0) * a + (e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3) * b + 2 * (e2 * e3 - e1 * e0) * c,
            2 * (e1 * e3 - e2 * e0) * a + 2 * (e2 * e3 + e1 * e0) * b + (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2) * c)


@_jit
def ned_to_body(x, a, b, c):
    """R(e)^T [a b c]: an NED vector in body axes, e = x[6:10]."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    return ((e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3) * a + 2 * (e1 * e2 + e3 * e0) * b + 2 * (e1 * e3 - e2 * e0) * c,
            2 * (e1 * e2 - e3 * e0) * a + (e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3) * b + 2 * (e2 * e3 + e1 * e0) * c,
            2 * (e1 * e3 + e2 * e0) * a + 2 * (e2 * e3 - e1 * e0) * b + (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2) * c)


@_jit
def sigma(alpha, M, alpha0):
    """Blending function of B&M eq 4.10, rewritten overflow-free as 1 - s(-M(a-a0)) s(M(a+a0))."""
    return 1.0 - _logistic(-M * (alpha - alpha0)) * _logistic(M * (alpha + alpha0))


@_jit
def air_data(x, wind_ned, gust_body):
    """Airspeed Va (m/s), alpha, beta (rad) and body airspeed components (B&M eq 2.8).

    alpha = atan2(w_r, u_r) (B&M's atan(w_r/u_r) extended to flying backwards, as a tail-sitter
    does when it descends on its tail); alpha = beta = 0 at Va < VA_MIN (rounding-level airspeed).
    """
    wu, wv, ww = ned_to_body(x, wind_ned[0], wind_ned[1], wind_ned[2])  # steady wind in body axes
    ur = x[3] - wu - gust_body[0]
    vr = x[4] - wv - gust_body[1]
    wr = x[5] - ww - gust_body[2]
    Va = math.sqrt(ur * ur + vr * vr + wr * wr)
    if Va < VA_MIN:
        return Va, 0.0, 0.0, ur, vr, wr
    alpha = math.atan2(wr, ur)
    beta = math.asin(vr / Va)
    return Va, alpha, beta, ur, vr, wr


@_jit
def lift_drag_coefficients(alpha, P):
    """C_L (B&M eq 4.9, linear blended to flat plate) and C_D (B&M eq 4.11, optional flat plate)."""
    s = sigma(alpha, P[M_SIGMOID], P[ALPHA0])
    C_L_linear = P[C_L0] + P[C_LA] * alpha
    sign_alpha = 1.0 if alpha >= 0.0 else -1.0
    sin_a = math.sin(alpha)
    C_L = (1.0 - s) * C_L_linear + s * 2.0 * sign_alpha * sin_a * sin_a * math.cos(alpha)
    C_D = P[C_DP] + C_L_linear * C_L_linear / (math.pi * P[E_OSWALD] * P[AR])
    if P[HIGH_ALPHA_ON] != 0.0:
        C_D = (1.0 - s) * C_D + s * (P[C_DP] + P[C_D90] * sin_a * sin_a)
    return C_L, C_D


@_jit
def pitch_moment_coefficient(alpha, P):
    """Static C_m(alpha): C_m0 + C_ma alpha (eq 17), optionally blended to C_m90 sin(alpha).

    The blend uses the lift's sigma (B&M eq 4.10): beyond stall the centre of pressure moves
    aft towards mid-chord and the moment follows the flat plate's normal force, bounded by
    |C_m90| for every alpha in (-pi, pi] instead of growing with C_ma alpha.
    """
    C_m_linear = P[C_M0] + P[C_MA] * alpha
    if P[HIGH_ALPHA_MOMENT_ON] == 0.0:
        return C_m_linear
    s = sigma(alpha, P[M_SIGMOID], P[ALPHA0])
    return (1.0 - s) * C_m_linear + s * P[C_M90] * math.sin(alpha)


@_jit
def gravity_force(x, P):
    """Weight in body axes (eq 13-15 gravity terms, quaternion form of B&M eq 4.19), N."""
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    mg = P[MASS] * P[GRAVITY]
    return (mg * 2.0 * (e1 * e3 - e2 * e0),
            mg * 2.0 * (e2 * e3 + e1 * e0),
            mg * (e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2))


@_jit
def propeller(Va, delta_t, P):
    """Thrust along body x (eq 13) and propeller roll torque (eq 16, -k_Tp (k_Omega dt)^2)."""
    thrust = 0.5 * P[RHO] * P[S_PROP] * P[C_PROP] * ((P[K_MOTOR] * delta_t) ** 2 - Va * Va)
    torque = -P[K_TP] * (P[K_OMEGA] * delta_t) ** 2
    return thrust, torque


@_jit
def longitudinal_aero(Va, alpha, q, delta_e, P):
    """Free-stream fx, fz (N) and pitching moment m (N m): eqs 13, 15, 17 with C_X, C_Z.

    C_Z = -C_D sin(alpha) - C_L cos(alpha) (the seed prints +C_L cos). The q c/(2Va) terms are
    written as 1/4 rho Va S c (...) q so they vanish with Va instead of dividing by it.
    """
    rho, S_, c = P[RHO], P[S], P[C]
    C_L, C_D = lift_drag_coefficients(alpha, P)
    ca, sa = math.cos(alpha), math.sin(alpha)
    C_X = -C_D * ca + C_L * sa
    C_Xq = -P[C_DQ] * ca + P[C_LQ] * sa
    C_Xde = -P[C_DDE] * ca + P[C_LDE] * sa
    C_Z = -C_D * sa - C_L * ca
    C_Zq = -P[C_DQ] * sa - P[C_LQ] * ca
    C_Zde = -P[C_DDE] * sa - P[C_LDE] * ca
    qbar_S = 0.5 * rho * Va * Va * S_
    damp = 0.25 * rho * Va * S_ * c  # qbar S c / (2 Va)
    fx = qbar_S * (C_X + C_Xde * delta_e) + damp * C_Xq * q
    fz = qbar_S * (C_Z + C_Zde * delta_e) + damp * C_Zq * q
    m = qbar_S * c * (pitch_moment_coefficient(alpha, P) + P[C_MDE] * delta_e) + damp * c * P[C_MQ] * q
    return fx, fz, m


@_jit
def lateral_aero(Va, beta, p, r, delta_a, delta_r, P):
    """Free-stream side force fy (N), roll l and yaw n moments (N m): eqs 14, 16, 18."""
    rho, S_, b = P[RHO], P[S], P[B]
    qbar_S = 0.5 * rho * Va * Va * S_
    damp = 0.25 * rho * Va * S_ * b  # qbar S b / (2 Va)
    fy = (qbar_S * (P[C_Y0] + P[C_YB] * beta + P[C_YDA] * delta_a + P[C_YDR] * delta_r)
          + damp * (P[C_YP] * p + P[C_YR] * r))
    l = (qbar_S * b * (P[C_LL0] + P[C_LLB] * beta + P[C_LLDA] * delta_a + P[C_LLDR] * delta_r)
         + damp * b * (P[C_LLP] * p + P[C_LLR] * r))
    n = (qbar_S * b * (P[C_N0] + P[C_NB] * beta + P[C_NDA] * delta_a + P[C_NDR] * delta_r)
         + damp * b * (P[C_NP] * p + P[C_NR] * r))
    return fy, l, n


@_jit
def slipstream_surfaces(thrust, delta_a, delta_e, delta_r, P):
    """Extra force and moment of the control surfaces in the propeller slipstream.

    Momentum theory: the far-wake speed is V_s = sqrt(Va^2 + 2T/(rho A_prop)), so the wake's
    extra dynamic pressure is 1/2 rho (V_s^2 - Va^2) = T / A_prop. A share ``surface_fraction``
    of it acts on the surface-deflection terms, with the wake along body -x (alpha = beta = 0
    locally). Returns (fx, fy, fz, l, m, n) in body FRD.
    """
    if P[SLIPSTREAM_ON] == 0.0 or thrust <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    dq_S = P[SURFACE_FRACTION] * thrust / P[A_PROP] * P[S]
    b, c = P[B], P[C]
    return (-dq_S * P[C_DDE] * delta_e,
            dq_S * (P[C_YDA] * delta_a + P[C_YDR] * delta_r),
            -dq_S * P[C_LDE] * delta_e,
            dq_S * b * (P[C_LLDA] * delta_a + P[C_LLDR] * delta_r),
            dq_S * c * P[C_MDE] * delta_e,
            dq_S * b * (P[C_NDA] * delta_a + P[C_NDR] * delta_r))


@_jit
def forces_moments_into(out, x, delta, wind_ned, gust_body, P):
    """Total fx fy fz (N) and l m n (N m) in body FRD, written into ``out`` (6,)."""
    delta_a, delta_e, delta_t, delta_r = delta[0], delta[1], delta[2], delta[3]
    Va, alpha, beta, _, _, _ = air_data(x, wind_ned, gust_body)
    p, q, r = x[10], x[11], x[12]
    gx, gy, gz = gravity_force(x, P)
    ax, az, am = longitudinal_aero(Va, alpha, q, delta_e, P)
    ay, al, an = lateral_aero(Va, beta, p, r, delta_a, delta_r, P)
    thrust, torque = propeller(Va, delta_t, P)
    sx, sy, sz, sl, sm, sn = slipstream_surfaces(thrust, delta_a, delta_e, delta_r, P)
    out[0] = gx + ax + thrust + sx
    out[1] = gy + ay + sy
    out[2] = gz + az + sz
    out[3] = al + torque + sl
    out[4] = am + sm
    out[5] = an + sn


@_jit
def rigid_body_into(out, x, fm, P):
    """13 derivatives of x13 under body forces/moments fm (B&M eq 3.14-3.17, appendix B).

    Eq 7 is -Gamma2 qr and eq 9 is -Gamma1 qr (the seed prints +Gamma3 qr and +Gamma1 qr).
    """
    u, v, w = x[3], x[4], x[5]
    e0, e1, e2, e3 = x[6], x[7], x[8], x[9]
    p, q, r = x[10], x[11], x[12]
    out[0], out[1], out[2] = body_to_ned(x, u, v, w)  # eqs 1-3 in quaternion form
    # translation (eqs 4-6)
    mass = P[MASS]
    out[3] = r * v - q * w + fm[0] / mass
    out[4] = p * w - r * u + fm[1] / mass
    out[5] = q * u - p * v + fm[2] / mass
    # attitude: e_dot = 1/2 Omega(omega) e (replaces eqs 10-12)
    out[6] = 0.5 * (-p * e1 - q * e2 - r * e3)
    out[7] = 0.5 * (p * e0 + r * e2 - q * e3)
    out[8] = 0.5 * (q * e0 - r * e1 + p * e3)
    out[9] = 0.5 * (r * e0 + q * e1 - p * e2)
    # rotation (eqs 7-9)
    l, m, n = fm[3], fm[4], fm[5]
    out[10] = P[GAMMA1] * p * q - P[GAMMA2] * q * r + P[GAMMA3] * l + P[GAMMA4] * n
    out[11] = P[GAMMA5] * p * r - P[GAMMA6] * (p * p - r * r) + m / P[JY]
    out[12] = P[GAMMA7] * p * q - P[GAMMA1] * q * r + P[GAMMA4] * l + P[GAMMA8] * n


@_jit
def derivatives_into(out, x, delta, wind_ned, gust_body, P):
    """x13 derivatives written into ``out`` (13,)."""
    fm = np.empty(6)
    forces_moments_into(fm, x, delta, wind_ned, gust_body, P)
    rigid_body_into(out, x, fm, P)


@_jit
def rk4_step(x, delta, wind_ned, gust_body, P, dt):
    """One classical RK4 step of length dt (s), inputs held; quaternion renormalised after."""
    k1 = np.empty(13)
    k2 = np.empty(13)
    k3 = np.empty(13)
    k4 = np.empty(13)
    tmp = np.empty(13)
    derivatives_into(k1, x, delta, wind_ned, gust_body, P)
    for i in range(13):
        tmp[i] = x[i] + 0.5 * dt * k1[i]
    derivatives_into(k2, tmp, delta, wind_ned, gust_body, P)
    for i in range(13):
        tmp[i] = x[i] + 0.5 * dt * k2[i]
    derivatives_into(k3, tmp, delta, wind_ned, gust_body, P)
    for i in range(13):
        tmp[i] = x[i] + dt * k3[i]
    derivatives_into(k4, tmp, delta, wind_ned, gust_body, P)
    x_next = np.empty(13)
    for i in range(13):
        x_next[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    norm = math.sqrt(x_next[6] ** 2 + x_next[7] ** 2 + x_next[8] ** 2 + x_next[9] ** 2)
    for i in range(6, 10):
        x_next[i] /= norm
    return x_next
