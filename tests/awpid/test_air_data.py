"""The air-data estimator (tailsitter_awpid.air_data): noise, bias, a step in airspeed, and a
vehicle that is not the model's (the pitot keeps the model's scales honest)."""
import numpy as np
import pytest
from tailsitter_sim import Plant, trim_level

from tailsitter_awpid.air_data import AirDataEKF, _propagate, _scalar_update
from tailsitter_bringup.flight.config import load_phase
from tailsitter_bringup.flight.flight import Flight

DT = 0.01
CRUISE = load_phase("cruise").controller.air_data
FROZEN_SCALES = CRUISE.model_copy(update={"scale_drift_per_sqrt_s": 0.0, "initial_scale_sigma": 0.0,
                                         "fault_scale_rate_per_sqrt_s": 0.0})


def cruise_errors(seconds, perturbation=None, air_data=CRUISE, seed=3):
    """(estimate - true Va, pitot - true Va, the filter) over a cruise in light turbulence with
    sensor noise, after the first 2 s."""
    sim = {"turbulence": "light", "sensor_noise": {"enabled": True}, "perturbation": perturbation or {}}
    cfg = load_phase("cruise", overrides={"sim": sim, "duration_s": seconds,
                                          "controller": {"air_data": air_data.model_dump()}})
    flight = Flight(cfg, seed)
    estimate, pitot = [], []
    while not flight.done:
        step = flight.step()
        estimate.append(step.output.air_data[0] - step.Va)
        pitot.append(step.air_data[0] - step.Va)
    start = int(2.0 / DT)
    return np.array(estimate[start:]), np.array(pitot[start:]), flight.source.air_data


def test_in_light_turbulence_the_estimate_has_less_noise_than_the_pitot_and_no_bias():
    error, pitot, _ = cruise_errors(12.0)
    rms = np.sqrt(np.mean(error ** 2))
    assert np.sqrt(np.mean(pitot ** 2)) == pytest.approx(0.2, abs=0.02)  # the probe's noise
    assert rms < 0.07  # 0.058 measured: the IMU's 0.05 m/s^2 through d(f)/d(Va) and d(f)/d(alpha)
    assert abs(error.mean()) < 0.01


def test_it_tracks_a_step_in_airspeed():
    """A 1 m/s headwind appears at once (a gust front): the vehicle flies on at its trim
    command, its airspeed jumps by 1 m/s and then decays as the drag slows it."""
    plant = Plant("vbat")
    trim = trim_level(plant, 7.2)
    rng = np.random.default_rng(0)
    ekf = AirDataEKF(CRUISE, DT)
    x, wind = trim.x13.copy(), np.zeros(3)
    errors = []
    for k in range(500):
        if k == 100:
            wind = np.array([-1.0, 0.0, 0.0])  # the air moves south: a headwind for the north-flying vehicle
        truth = np.array(plant.air_data(x, wind))
        air = truth + rng.normal(size=3) * (0.2, 0.02, 0.02)
        force = plant.specific_force(x, trim.delta, wind) + rng.normal(size=3) * 0.05
        Va = ekf.update(tuple(air), force, tuple(x[6:10]), tuple(x[10:13]), trim.delta[1], trim.delta[2])
        errors.append(Va - truth[0])
        x = plant.rk4_step(x, trim.delta, DT, wind)
    errors = np.array(errors)
    assert abs(errors[100]) > 0.2  # the step is news to the filter: its first estimate is still behind
    assert np.all(np.abs(errors[102:]) < 0.25)  # within 0.02 s it has caught up
    assert abs(errors[120:].mean()) < 0.03 and np.sqrt(np.mean(errors[120:] ** 2)) < 0.08


@pytest.mark.parametrize("perturbation,scale,expected", [({"mass_scale": 1.25}, 0, 0.8), ({"thrust_scale": 0.8}, 1, 0.8)])
def test_on_a_vehicle_unlike_its_model_the_pitot_keeps_the_estimate_unbiased(perturbation, scale, expected):
    error, _, ekf = cruise_errors(20.0, perturbation)
    assert abs(ekf.scales[scale] - expected) < 0.05  # the model's scale found from the pitot
    assert abs(error.mean()) < 0.01 and np.sqrt(np.mean(error ** 2)) < 0.07


def test_with_its_scales_frozen_the_model_would_bias_the_estimate_on_a_heavier_vehicle():
    """What the scale states are for: the same filter holding the model's mass lets the model
    pull the airspeed 0.2-0.6 m/s off (the throttle's force read as drag)."""
    error, _, _ = cruise_errors(20.0, {"mass_scale": 1.25}, FROZEN_SCALES)
    assert abs(error.mean()) > 0.1


@pytest.mark.parametrize("rate", [CRUISE.fault_scale_rate_per_sqrt_s, 0.0])
def test_a_thrust_loss_in_flight_is_found_from_the_pitot_within_a_fraction_of_a_second(rate):
    """Calm air, the thrust drops to 0.7 at 1 s: the pitot's innovation stays on one side for
    longer than its noise explains, the thrust scale is freed and found within 0.15 s. Without
    that (rate 0) the model reads the lost thrust as drag and the estimate is more than
    0.1 m/s high for 1.2 s (0.61 m/s at most), which the throttle flies."""
    cfg = load_phase("cruise", overrides={"duration_s": 3.0, "sim": {
        "faults": [{"t": 1.0, "kind": "thrust_scale", "value": 0.7}]},
        "controller": {"air_data": {"fault_scale_rate_per_sqrt_s": rate}}})
    flight = Flight(cfg, 0)
    errors = []
    while not flight.done:
        step = flight.step()
        errors.append(step.output.air_data[0] - step.Va)
    late = np.abs(np.array(errors[120:]))  # from 0.2 s after the fault on
    if rate > 0.0:
        assert late.max() < 0.1 and abs(flight.source.air_data.scales[1] - 0.7) < 0.01
    else:
        assert late.max() > 0.4


def test_the_in_place_kernels_equal_the_textbook_matrix_forms():
    """_propagate is F C F^T + diag(Q) and _scalar_update the Joseph form
    (I - K H) C (I - K H)^T + K R K^T with K = C H^T / (H C H^T + R), to rounding, and both
    leave C exactly symmetric."""
    rng = np.random.default_rng(1)
    root = rng.normal(size=(5, 5))
    C0 = root @ root.T + 0.1 * np.eye(5)
    F, Q, H = np.eye(5) + 0.01 * rng.normal(size=(5, 5)), rng.uniform(0.1, 1.0, 5), rng.normal(size=5)
    C = C0.copy()
    _propagate(C, F, Q, np.empty((5, 5)))
    assert np.allclose(C, F @ C0 @ F.T + np.diag(Q), rtol=1e-13, atol=1e-13) and np.array_equal(C, C.T)
    s0, innovation, variance = rng.normal(size=5), 0.3, 0.04
    K = C0 @ H / (H @ C0 @ H + variance)
    A = np.eye(5) - np.outer(K, H)
    s, C = s0.copy(), C0.copy()
    _scalar_update(s, C, H, innovation, variance, np.empty(5), np.empty(5))
    assert np.allclose(s, s0 + K * innovation, rtol=1e-13, atol=1e-13)
    assert np.allclose(C, A @ C0 @ A.T + variance * np.outer(K, K), rtol=1e-12, atol=1e-12)
    assert np.array_equal(C, C.T)
