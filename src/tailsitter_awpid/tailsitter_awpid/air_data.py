"""Air-data estimator: the pitot and vanes fused with the IMU's specific force (an extended Kalman filter).

The pitot reads the airspeed with 0.2 m/s of noise (the sim's sensor model); the gusts it must
follow move it by about 0.07 m/s per 10 ms step (light turbulence). The IMU sees the air
through the forces it puts on the vehicle: with the throttle and elevator known, the specific
force along body x reads the drag and the propeller's inflow term (d f_x / d Va = -0.50 /s at
the level trim) and along body z the lift (d f_z / d alpha = -49.5 m/s^2 per rad). So the
specific force is an air-data sensor through the vehicle's own model, and the filter weighs it
against the pitot and vanes by their noises.

State (body FRD, relative to the air): s = [u_r v_r w_r k_m k_T], the air-relative velocity
(m/s) and two model scales: k_m = m_model / m (the mass the model is wrong by) and k_T (the
thrust term of eq 13 the model is wrong by). Both start at 1 and drift slowly, so that the
pitot, not the model, holds the low frequency: a vehicle heavier or weaker than the model
biases the model's force, and the filter moves k_m, k_T until the model agrees with the pitot.

Prediction (rigid-body kinematics, B&M eq 3.14 with the wind's rate as process noise):

    v_r(k) = v_r(k-1) + dt (f(k-1) + R(e)^T g - omega x v_r(k-1))        f: measured specific force

Measurements at step k (u(k-1) the command that acted since step k-1):

    Va_pitot = |v_r|,  alpha_vane = atan2(w_r, u_r),  beta_vane = asin(v_r / |v_r|)   (B&M eq 2.8)
    f_x = k_m (k_T T_dt + T_Va + X_aero + X_slip) / m_model                  (eq 13, B&M eq 4.18-4.19)
    f_z = k_m (Z_aero + Z_slip) / m_model                                    (eq 15)

with T_dt = 1/2 rho S_prop C_prop (k_motor delta_t)^2 and T_Va = -1/2 rho S_prop C_prop Va^2
(eq 13's two terms), the free-stream aerodynamics of B&M eqs 4.9-4.11 and the slipstream on the
surfaces: the compiled kernels of ``tailsitter_sim.dynamics`` with the vehicle file's
coefficients (the flight computer knows the vehicle file, not the perturbed plant). Each
measurement updates the state in turn (sequential scalar updates, linearised at the current
estimate by central differences).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from tailsitter_sim.dynamics import longitudinal_aero, slipstream_surfaces
from tailsitter_sim.frames import rotation_rows
from tailsitter_sim.params import C_PROP, GRAVITY, K_MOTOR, MASS, RHO, S_PROP
from tailsitter_sim.plant import Plant

from .config import AirDataEstimator as AirDataConfig

N_STATE = 5
SCALE_MIN, SCALE_MAX = 0.5, 2.0  # bounds of k_m and k_T (a model wrong by more than x2 is not this filter's case)


@njit(cache=True, fastmath=False, error_model="numpy")
def _specific_force(u_r, v_r, w_r, k_m, k_T, q, delta_e, delta_t, P):
    """(f_x, f_z) m/s^2 of the model at the air-relative velocity (m/s), scales, pitch rate
    q (rad/s), elevator (rad) and throttle (0..1): eq 13 and eq 15 over the model's mass."""
    Va = math.sqrt(u_r * u_r + v_r * v_r + w_r * w_r)
    alpha = math.atan2(w_r, u_r)
    half = 0.5 * P[RHO] * P[S_PROP] * P[C_PROP]
    thrust = k_T * half * (P[K_MOTOR] * delta_t) ** 2 - half * Va * Va  # eq 13
    fx, fz, _ = longitudinal_aero(Va, alpha, q, delta_e, P)
    sx, _, sz, _, _, _ = slipstream_surfaces(thrust, 0.0, delta_e, 0.0, P)
    scale = k_m / P[MASS]
    return scale * (thrust + fx + sx), scale * (fz + sz)


@njit(cache=True, fastmath=False, error_model="numpy")
def _propagate(C, F, Q, FC):
    """Covariance prediction C <- F C F^T + diag(Q) in place, ``F`` (5, 5) the state
    transition's Jacobian, ``Q`` (5,) the process variances, ``FC`` a (5, 5) work array. C is
    symmetric: its upper triangle is computed and mirrored."""
    for i in range(N_STATE):
        for j in range(N_STATE):
            acc = 0.0
            for k in range(N_STATE):
                acc += F[i, k] * C[k, j]
            FC[i, j] = acc
    for i in range(N_STATE):
        for j in range(i, N_STATE):
            acc = 0.0
            for k in range(N_STATE):
                acc += FC[i, k] * F[j, k]
            C[i, j] = acc
            C[j, i] = acc
        C[i, i] += Q[i]


@njit(cache=True, fastmath=False, error_model="numpy")
def _quadratic_form(C, H):
    """H C H^T of the (5, 5) covariance ``C`` and a Jacobian row ``H`` (5,)."""
    acc = 0.0
    for i in range(N_STATE):
        for j in range(N_STATE):
            acc += H[i] * C[i, j] * H[j]
    return acc


@njit(cache=True, fastmath=False, error_model="numpy")
def _scalar_update(s, C, H, innovation, variance, CH, K):
    """Kalman update of state ``s`` (5,) and covariance ``C`` (5, 5) in place by one scalar
    measurement with Jacobian row ``H`` (5,), innovation z - h(s) and noise ``variance``;
    ``CH``, ``K`` (5,) work arrays (C H^T and the gain). Joseph form,
    C <- (I - K H) C (I - K H)^T + K R K^T, which for a scalar measurement and symmetric C is
    C - K (C H)^T - (C H) K^T + (H C H^T + R) K K^T for any gain K: computed on C's upper
    triangle and mirrored, so C stays symmetric."""
    for i in range(N_STATE):
        acc = 0.0
        for k in range(N_STATE):
            acc += C[i, k] * H[k]
        CH[i] = acc
    HCH = 0.0
    for i in range(N_STATE):
        HCH += H[i] * CH[i]
    total = HCH + variance  # the innovation's variance H C H^T + R
    for i in range(N_STATE):
        K[i] = CH[i] / total
        s[i] += K[i] * innovation
    for i in range(N_STATE):
        for j in range(i, N_STATE):
            c = C[i, j] - K[i] * CH[j] - CH[i] * K[j] + total * K[i] * K[j]
            C[i, j] = c
            C[j, i] = c


@njit(cache=True, fastmath=False, error_model="numpy")
def _remember(prev, accel, e, rates, g):
    """``prev`` <- this step's [f_x f_y f_z g_x g_y g_z p q r] for the next prediction: the
    measured specific force ``accel`` (3,), gravity ``g`` (m/s^2) in body axes from the attitude
    ``e`` (body -> NED) and the body ``rates`` (rad/s)."""
    down = rotation_rows(e[0], e[1], e[2], e[3])[2]  # R(e)^T (0, 0, 1): R's bottom row (B&M eq 4.19's gravity)
    prev[0], prev[1], prev[2] = accel[0], accel[1], accel[2]
    prev[3], prev[4], prev[5] = g * down[0], g * down[1], g * down[2]
    prev[6], prev[7], prev[8] = rates[0], rates[1], rates[2]


@njit(cache=True, fastmath=False, error_model="numpy")
def air_data_step(s, C, Q, R, prev, air, accel, e, rates, delta_e, delta_t, P, dt, monitor, fault):
    """One filter step in place -> the estimated airspeed (m/s): predict with ``prev`` =
    [f_x f_y f_z g_x g_y g_z p q r] of the last step (specific force and gravity in body axes,
    m/s^2; rates rad/s), then update with ``air`` = [Va alpha beta] (m/s, rad), ``accel`` =
    measured specific force (3,), the pitch rate of ``rates`` and the elevator and throttle that
    acted, and remember this step's ``accel``, attitude ``e`` and ``rates`` in ``prev``. ``Q`` (5,)
    process variances per step, ``R`` (5,) measurement variances [pitot, alpha, beta, f_x, f_z].
    ``monitor`` (1,): the low-passed pitot innovation (m/s), updated in place; ``fault`` = [gain,
    threshold in its standard deviations, the scales' extra variance per step while over it]."""
    u, v, w = s[0], s[1], s[2]
    p0, q0, r0 = prev[6], prev[7], prev[8]
    # predict: v_r' = f + g_b - omega x v_r (B&M eq 3.14, the wind's rate as noise)
    s[0] = u + dt * (prev[0] + prev[3] - (q0 * w - r0 * v))
    s[1] = v + dt * (prev[1] + prev[4] - (r0 * u - p0 * w))
    s[2] = w + dt * (prev[2] + prev[5] - (p0 * v - q0 * u))
    F = np.eye(N_STATE)
    F[0, 1], F[0, 2] = dt * r0, -dt * q0
    F[1, 0], F[1, 2] = -dt * r0, dt * p0
    F[2, 0], F[2, 1] = dt * q0, -dt * p0
    FC = np.empty((N_STATE, N_STATE))
    _propagate(C, F, Q, FC)
    H, CH, K = np.zeros(N_STATE), np.empty(N_STATE), np.empty(N_STATE)
    # pitot and vanes (B&M eq 2.8)
    Va = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
    H[0], H[1], H[2] = s[0] / Va, s[1] / Va, s[2] / Va
    innovation = air[0] - Va
    # the pitot disagreeing with the model for longer than its noise explains: the vehicle
    # changed (a thrust loss), so the scales may move fast until it agrees again
    gain = fault[0]
    monitor[0] += gain * (innovation - monitor[0])
    spread = math.sqrt((_quadratic_form(C, H) + R[0]) * gain / (2.0 - gain))  # the low-pass's deviation without a fault
    if abs(monitor[0]) > fault[1] * spread:
        C[3, 3] += fault[2]
        C[4, 4] += fault[2]
    _scalar_update(s, C, H, innovation, R[0], CH, K)
    H[:] = 0.0
    uw = s[0] * s[0] + s[2] * s[2]
    H[0], H[2] = -s[2] / uw, s[0] / uw
    d_alpha = air[1] - math.atan2(s[2], s[0])
    d_alpha = math.atan2(math.sin(d_alpha), math.cos(d_alpha))  # wrapped to [-pi, pi]
    _scalar_update(s, C, H, d_alpha, R[1], CH, K)
    H[:] = 0.0
    Va = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
    H[1] = 1.0 / Va  # d(asin(v/Va))/dv near beta = 0, enough for the update's direction
    _scalar_update(s, C, H, air[2] - math.asin(max(-1.0, min(1.0, s[1] / Va))), R[2], CH, K)
    # specific force along body x and z through the model (eq 13, eq 15)
    q = rates[1]
    for axis in range(2):
        fx, fz = _specific_force(s[0], s[1], s[2], s[3], s[4], q, delta_e, delta_t, P)
        h = fx if axis == 0 else fz
        for i in range(N_STATE):
            step = 1e-4 if i < 3 else 1e-5
            s_i = s[i]
            s[i] = s_i + step
            hp = _specific_force(s[0], s[1], s[2], s[3], s[4], q, delta_e, delta_t, P)[axis]
            s[i] = s_i - step
            hm = _specific_force(s[0], s[1], s[2], s[3], s[4], q, delta_e, delta_t, P)[axis]
            s[i] = s_i  # restored exactly (s + step - 2 step + step need not round back to s)
            H[i] = (hp - hm) / (2.0 * step)
        _scalar_update(s, C, H, accel[2 * axis] - h, R[3 + axis], CH, K)
    for i in (3, 4):
        s[i] = min(SCALE_MAX, max(SCALE_MIN, s[i]))
    _remember(prev, accel, e, rates, P[GRAVITY])
    return math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])


class AirDataEKF:
    """Airspeed and angle of attack from the pitot, the vanes and the IMU (module docstring).

    ``update`` once per step with the measured air data, specific force, attitude, rates and the
    command that acted since the last step; returns the estimated airspeed (m/s)."""

    def __init__(self, cfg: AirDataConfig, dt_s: float) -> None:
        self.dt_s = dt_s
        self.params = Plant(cfg.vehicle).params
        self.retune(cfg)
        self.state: np.ndarray | None = None  # [u_r v_r w_r k_m k_T]
        self.covariance = np.zeros((N_STATE, N_STATE))
        self._prev = np.zeros(9)  # last step's [f, g_b, omega]
        self._monitor = np.zeros(1)  # m/s, the low-passed pitot innovation

    def retune(self, cfg: AirDataConfig) -> None:
        """New noises and drift rates from the next update on; the state is kept."""
        self.cfg = cfg
        dt = self.dt_s
        gust = cfg.gust_rate_mps_per_sqrt_s
        drift = cfg.scale_drift_per_sqrt_s
        self.process = np.array([gust[0] ** 2 * dt, gust[1] ** 2 * dt, gust[2] ** 2 * dt,
                                 drift ** 2 * dt, drift ** 2 * dt])
        self.noise = np.array([cfg.pitot_noise_mps, cfg.vane_noise_rad, cfg.vane_noise_rad,
                               cfg.accel_noise_mps2, cfg.accel_noise_mps2]) ** 2
        self.fault = np.array([dt / (cfg.fault_window_s + dt), cfg.fault_threshold_sigma,
                               cfg.fault_scale_rate_per_sqrt_s ** 2 * dt])

    @property
    def alpha(self) -> float:
        """Estimated angle of attack (rad)."""
        return math.atan2(self.state[2], self.state[0])

    @property
    def scales(self) -> tuple[float, float]:
        """(k_m, k_T): the estimated mass ratio m_model / m and thrust scale."""
        return float(self.state[3]), float(self.state[4])

    def update(self, air_data: tuple[float, float, float], specific_force: np.ndarray,
               e: tuple[float, float, float, float], rates: tuple[float, float, float],
               delta_e: float, delta_t: float) -> float:
        """One step: measured [Va alpha beta] (m/s, rad), specific force (m/s^2, body FRD),
        attitude (body -> NED), body rates (rad/s), the elevator (rad) and throttle (0..1) that
        acted since the last step -> estimated airspeed (m/s)."""
        Va, alpha, beta = air_data
        if self.state is None:
            ca, cb = math.cos(alpha), math.cos(beta)
            self.state = np.array([Va * ca * cb, Va * math.sin(beta), Va * math.sin(alpha) * cb, 1.0, 1.0])
            velocity = self.cfg.pitot_noise_mps ** 2
            scale = self.cfg.initial_scale_sigma ** 2
            self.covariance = np.diag([velocity, velocity, velocity, scale, scale])
            _remember(self._prev, np.asarray(specific_force, dtype=np.float64), e, rates, self.params[GRAVITY])
            return Va
        return air_data_step(self.state, self.covariance, self.process, self.noise, self._prev, tuple(air_data),
                             np.asarray(specific_force, dtype=np.float64), e, rates, delta_e, delta_t,
                             self.params, self.dt_s, self._monitor, self.fault)
