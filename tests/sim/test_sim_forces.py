"""Each force/moment group against values worked out independently from the book's equations.

The expected values are written here in the form the paper and Beard & McLain print them
(Euler-angle gravity, q c / (2 Va) damping terms, the original sigmoid), not the kernels'
rearranged form, so a sign or factor slip in either shows up.
"""
import math

import numpy as np
import pytest

from tailsitter_sim import Plant, trim_hover
from tailsitter_sim import dynamics as dyn
from tailsitter_sim.frames import x13_from_state12

AEROSONDE = Plant("aerosonde")
P = AEROSONDE.params
m, g, rho, S, b, c = 11.0, 9.81, 1.2682, 0.55, 2.8956, 0.18994
AR = b * b / S
PHI, THETA, PSI = 0.2, 0.1, 0.3
U, V, W, P_, Q, R = 20.0, 2.0, 3.0, 0.1, 0.2, 0.3
DA, DE, DT, DR = 0.05, -0.1, 0.6, 0.02
X = x13_from_state12([0, 0, -50, U, V, W, P_, Q, R, PHI, THETA, PSI])
VA = math.sqrt(U * U + V * V + W * W)
ALPHA = math.atan(W / U)
BETA = math.asin(V / VA)
QBAR = 0.5 * rho * VA * VA
ZERO3 = np.zeros(3)


def book_sigma(alpha, M=50.0, alpha0=0.47):
    """B&M eq 4.10 as printed."""
    num = 1 + math.exp(-M * (alpha - alpha0)) + math.exp(M * (alpha + alpha0))
    return num / ((1 + math.exp(-M * (alpha - alpha0))) * (1 + math.exp(M * (alpha + alpha0))))


def book_CL_CD(alpha):
    s = book_sigma(alpha)
    CL = (1 - s) * (0.23 + 5.61 * alpha) + s * 2 * math.copysign(1, alpha) * math.sin(alpha) ** 2 * math.cos(alpha)
    CD = 0.0 + (0.23 + 5.61 * alpha) ** 2 / (math.pi * 0.9 * AR)
    return CL, CD


def test_air_data():
    Va, alpha, beta, *_ = dyn.air_data(X, ZERO3, ZERO3)
    assert (Va, alpha, beta) == pytest.approx((VA, ALPHA, BETA), rel=1e-14)
    # the wind is subtracted: flying in a headwind of the body's own NED velocity gives Va = 0
    still = AEROSONDE.air_data(X, wind_ned=dyn_ned_velocity(X))
    assert still == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def dyn_ned_velocity(x):
    out = np.empty(13)
    dyn.rigid_body_into(out, x, np.zeros(6), P)
    return out[0:3]


def test_sigma_matches_book_and_does_not_overflow():
    for alpha in (-0.6, -0.47, -0.1, 0.0, 0.3, 0.47, 0.9):
        assert dyn.sigma(alpha, 50.0, 0.47) == pytest.approx(book_sigma(alpha), abs=1e-14)
    assert dyn.sigma(math.pi, 500.0, 0.47) == 1.0  # the printed form gives inf/inf here


def test_gravity_group():
    fx, fy, fz = dyn.gravity_force(X, P)
    expected = (-m * g * math.sin(THETA), m * g * math.cos(THETA) * math.sin(PHI),
                m * g * math.cos(THETA) * math.cos(PHI))  # eqs 13-15
    assert (fx, fy, fz) == pytest.approx(expected, rel=1e-13)
    x30 = x13_from_state12([0] * 9 + [0, math.radians(30), 0])
    assert dyn.gravity_force(x30, P)[0] == pytest.approx(-53.955, rel=1e-12)  # -11 * 9.81 * 0.5


def test_longitudinal_group():
    fx, fz, mm = dyn.longitudinal_aero(VA, ALPHA, Q, DE, P)
    CL, CD = book_CL_CD(ALPHA)
    ca, sa = math.cos(ALPHA), math.sin(ALPHA)
    CX, CXq, CXde = -CD * ca + CL * sa, -0.0 * ca + 7.95 * sa, -0.0135 * ca + 0.13 * sa
    CZ, CZq, CZde = -CD * sa - CL * ca, -0.0 * sa - 7.95 * ca, -0.0135 * sa - 0.13 * ca
    k = c / (2 * VA) * Q
    assert fx == pytest.approx(QBAR * S * (CX + CXq * k + CXde * DE), rel=1e-13)
    assert fz == pytest.approx(QBAR * S * (CZ + CZq * k + CZde * DE), rel=1e-13)
    assert mm == pytest.approx(QBAR * S * c * (0.0135 - 2.74 * ALPHA - 38.21 * k - 0.99 * DE), rel=1e-13)
    assert fz < 0  # lift at positive alpha points up (-z): C_Z = -C_D sin a - C_L cos a


def test_lateral_group():
    fy, l, n = dyn.lateral_aero(VA, BETA, P_, R, DA, DR, P)
    kp, kr = b / (2 * VA) * P_, b / (2 * VA) * R
    assert fy == pytest.approx(QBAR * S * (-0.98 * BETA + 0.075 * DA + 0.19 * DR), rel=1e-13)
    assert l == pytest.approx(QBAR * S * b * (-0.13 * BETA - 0.51 * kp + 0.25 * kr + 0.17 * DA + 0.0024 * DR),
                              rel=1e-13)
    assert n == pytest.approx(QBAR * S * b * (0.073 * BETA + 0.069 * kp - 0.095 * kr - 0.011 * DA - 0.069 * DR),
                              rel=1e-13)


def test_propeller_group():
    thrust, torque = dyn.propeller(VA, DT, P)
    assert thrust == pytest.approx(0.5 * rho * 0.2027 * 1.0 * ((80 * DT) ** 2 - VA ** 2), rel=1e-13)
    assert dyn.propeller(0.0, 0.5, P)[0] == pytest.approx(205.651312, rel=1e-9)  # 0.5*1.2682*0.2027*40^2
    assert torque == 0.0  # first-edition Aerosonde: k_Tp = 0
    vbat = Plant("vbat").params
    k_Tp, k_Omega = 4.7e-8, 1400.0
    assert dyn.propeller(5.0, 0.7, vbat)[1] == pytest.approx(-k_Tp * (k_Omega * 0.7) ** 2, rel=1e-13)


def test_slipstream_group_is_momentum_theory():
    vbat = Plant("vbat")
    thrust = 12.0
    Va = 3.0
    V_s = math.sqrt(Va ** 2 + 2 * thrust / (1.225 * 0.038))  # far-wake speed
    dq = 0.1 * 0.5 * 1.225 * (V_s ** 2 - Va ** 2)  # surface_fraction * extra dynamic pressure
    fx, fy, fz, l, mm, n = dyn.slipstream_surfaces(thrust, DA, DE, DR, vbat.params)
    Sv, bv, cv = 0.6, 1.5, 0.4
    expected = (-dq * Sv * 0.01 * DE, dq * Sv * (0.0 * DA + 0.15 * DR), -dq * Sv * 0.35 * DE,
                dq * Sv * bv * (0.15 * DA + 0.004 * DR), dq * Sv * cv * (-0.5) * DE,
                dq * Sv * bv * (-0.005 * DA - 0.06 * DR))
    assert (fx, fy, fz, l, mm, n) == pytest.approx(expected, rel=1e-12)
    assert dyn.slipstream_surfaces(thrust, DA, DE, DR, P) == (0.0,) * 6  # off for the Aerosonde


def test_total_is_the_sum_of_the_groups():
    fm = AEROSONDE.forces_moments(X, [DA, DE, DT, DR])
    gx, gy, gz = dyn.gravity_force(X, P)
    ax, az, am = dyn.longitudinal_aero(VA, ALPHA, Q, DE, P)
    ay, al, an = dyn.lateral_aero(VA, BETA, P_, R, DA, DR, P)
    thrust, torque = dyn.propeller(VA, DT, P)
    np.testing.assert_allclose(fm, [gx + ax + thrust, gy + ay, gz + az, al + torque, am, an], rtol=1e-14)


def test_high_alpha_drag_stays_physical_through_90_deg():
    vbat = Plant("vbat").params
    for alpha in np.linspace(-math.pi, math.pi, 73):
        CL, CD = dyn.lift_drag_coefficients(alpha, vbat)
        assert 0 < CD <= 0.035 + 1.2 + 1e-12  # at most C_Dp + C_D90
        assert abs(CL) < 1.6
    assert dyn.lift_drag_coefficients(math.pi / 2, vbat)[1] == pytest.approx(0.035 + 1.2, rel=1e-9)


def test_zero_airspeed_is_finite():
    vbat = Plant("vbat")
    x = trim_hover(vbat).x13
    fm = vbat.forces_moments(x, [0.1, -0.1, 0.0, 0.1])
    assert np.all(np.isfinite(fm))
    np.testing.assert_allclose(fm, [-1.5 * 9.81, 0, 0, 0, 0, 0], atol=1e-12)  # only weight, along -x


ALPHAS = np.linspace(-math.pi, math.pi, 62_832)[1:]  # (-pi, pi], step 1e-4 rad


def test_pitch_moment_is_the_books_linear_one_for_the_aerosonde():
    for alpha in ALPHAS[::100]:
        assert dyn.pitch_moment_coefficient(alpha, P) == 0.0135 + -2.74 * alpha  # C_m0 + C_ma alpha, bit for bit


def test_high_alpha_pitch_moment_is_bounded_and_continuous():
    vbat = Plant("vbat").params
    C_m = np.array([dyn.pitch_moment_coefficient(a, vbat) for a in ALPHAS])
    assert np.abs(C_m).max() == pytest.approx(0.5, abs=1e-9)  # |C_m90| at +-90 deg (linear: 1.9 at 180 deg)
    assert np.abs(np.diff(C_m)).max() < 1e-4  # slope below 1 per rad: no jump anywhere
    assert abs(dyn.pitch_moment_coefficient(math.pi, vbat) - dyn.pitch_moment_coefficient(-math.pi, vbat)) < 1e-12
    assert np.all(C_m[(ALPHAS > 0.3) & (ALPHAS < math.pi - 0.01)] < 0)  # nose down: restoring towards alpha = 0
    assert np.all(C_m[(ALPHAS < -0.3) & (ALPHAS > -math.pi + 0.01)] > 0)


def test_high_alpha_pitch_moment_leaves_the_attached_range_alone():
    vbat = Plant("vbat").params
    attached = ALPHAS[np.abs(ALPHAS) <= 0.1]  # half the stall angle alpha0 = 0.2 rad
    linear = 0.02 - 0.6 * attached
    C_m = np.array([dyn.pitch_moment_coefficient(a, vbat) for a in attached])
    assert np.abs(C_m - linear).max() < 1e-3
    alpha_trim = math.radians(1.386)
    assert dyn.pitch_moment_coefficient(alpha_trim, vbat) == pytest.approx(0.02 - 0.6 * alpha_trim, abs=1e-5)


def test_elevator_holds_the_worst_gust_moment_in_hover():
    """In hover a 3-sigma light gust (4.4 m/s) from any direction in the pitch plane makes less
    pitching moment than the full elevator in the slipstream (the linear C_m gave 3x more)."""
    vbat = Plant("vbat")
    trim = trim_hover(vbat)
    thrust, _ = dyn.propeller(0.0, trim.delta[2], vbat.params)
    authority = abs(dyn.slipstream_surfaces(thrust, 0.0, 0.4, 0.0, vbat.params)[4])
    worst = max(abs(vbat.forces_moments(trim.x13, trim.delta, gust_body=4.4 * np.array([math.cos(a), 0, math.sin(a)]))[4])
                for a in np.linspace(-math.pi, math.pi, 361))
    assert worst < 0.8 * authority
