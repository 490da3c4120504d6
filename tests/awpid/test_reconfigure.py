"""Configuration changed in flight: exact effect of a live change, refusals that change nothing."""
import copy

import numpy as np
import pytest
from tailsitter_sim import Plant, trim_level
from tailsitter_sim.ros.params import flatten

from tailsitter_awpid import Controller
from tailsitter_awpid.config import CHANNELS, AirDataEstimator, WindEstimator, is_live
from tailsitter_bringup.flight.config import load_phase

DT = 0.01
ELEVATOR = CHANNELS.index("delta_e")


MIT_CRUISE = load_phase("cruise", "paper_scheme").controller


class Cruise:
    """The shipped cruise under the MIT rule (preset paper_scheme: a law that reads the
    sensitivity) flown on the plant, one step at a time, with a fixed sensitivity."""

    def __init__(self, sensitivity=None):
        self.plant = Plant("vbat")
        self.controller = Controller(MIT_CRUISE, trim_level(self.plant, 7.2).delta)
        self.x = np.array([0, 0, -10.0, 7.2, 0, 0, 1, 0, 0, 0, 0, 0, 0])
        self.S = np.zeros((12, 4)) if sensitivity is None else sensitivity
        self.k = 0

    def step(self):
        out = self.controller.step(self.k * DT, self.x, self.S, np.array(self.plant.air_data(self.x)),
                                   self.plant.specific_force(self.x, self.controller.pid.u))
        self.x = self.plant.rk4_step(self.x, out.command, DT)
        self.k += 1
        return out

    def fly(self, steps):
        return [self.step() for _ in range(steps)]


def test_a_new_elevator_kp_mid_cruise_changes_the_next_command_exactly_as_eq32():
    flight = Cruise()
    flight.fly(150)
    twin = copy.deepcopy(flight)
    pid = flight.controller.pid
    m, e1, e2, ki, kd = pid.m[ELEVATOR], pid.e1[ELEVATOR], pid.e2[ELEVATOR], *pid.gains[ELEVATOR, 1:]
    assert flight.controller.update({"channels.delta_e.gains.kp": -6.0}) == ["channels.delta_e.gains.kp"]
    out = flight.step()
    e = out.errors[ELEVATOR]
    # zero sensitivity: the MIT rule leaves the gains; eq 32 with kp = -6 from the kept memory
    expected = m + ((-6.0 * (e - e1) + ki * e) + kd * (e - 2.0 * e1 + e2))
    assert -0.4 < expected < 0.4  # inside the limits: no clip
    assert out.command[ELEVATOR] == expected
    assert out.gains[ELEVATOR, 0] == -6.0
    before = twin.step()
    assert before.command[ELEVATOR] != out.command[ELEVATOR]
    assert np.array_equal(np.delete(before.command, ELEVATOR), np.delete(out.command, ELEVATOR))


@pytest.mark.parametrize("changes, named", [
    ({"channels.delta_e.gains.kp": -9.0}, r"channels\.delta_e.*gains\.kp = -9\.0 lies outside"),  # bounds -7.5..-2.5
    ({"channels.delta_e.adaptation.learning_rates.ki": -1.0}, r"channels\.delta_e\.adaptation.*learning_rates\.ki"),
    ({"guidance.airspeed_mps": float("nan")}, r"guidance\.cruise_tecs\.airspeed_mps"),
    ({"channels.delta_e.gains.kpp": 1.0}, r"channels\.delta_e\.gains\.kpp: no such key"),
    ({"channels.delta_e.error": {"theta": 1.0}}, r"channels\.delta_e\.error cannot change in flight"),
    ({"channels.delta_e.sensitivity_output": "theta"}, r"channels\.delta_e\.sensitivity_output cannot"),
    ({"channels.delta_e.adaptation": {"law": "none"}}, r"channels\.delta_e\.adaptation\.law cannot"),
    ({"guidance": load_phase("landing").controller.guidance.model_dump()}, r"guidance\.kind cannot"),
    ({"dt_s": 0.02}, r"dt_s cannot"),
])
def test_a_refused_change_names_its_key_and_the_flight_goes_on_unchanged(changes, named):
    flight = Cruise(np.full((12, 4), 0.3))  # adapting: the gains move every step
    flight.fly(100)
    twin = copy.deepcopy(flight)
    config = flight.controller.config
    with pytest.raises(ValueError, match=named):
        flight.controller.update(changes)
    assert flight.controller.config is config
    for out, ref in zip(flight.fly(100), twin.fly(100)):
        assert np.array_equal(out.command, ref.command) and np.array_equal(out.gains, ref.gains)


def test_an_unchanged_configuration_changes_nothing():
    flight = Cruise(np.full((12, 4), 0.3))
    flight.fly(100)
    twin = copy.deepcopy(flight)
    assert flight.controller.reconfigure(MIT_CRUISE) == []
    for out, ref in zip(flight.fly(100), twin.fly(100)):
        assert np.array_equal(out.command, ref.command) and np.array_equal(out.gains, ref.gains)


def test_new_bounds_clip_the_adapted_gains_and_new_rates_act_on_the_next_step():
    flight = Cruise(np.full((12, 4), 0.3))
    flight.fly(100)
    pid = flight.controller.pid
    adapted = pid.gains.copy()
    kp = adapted[0, 0]
    assert kp != 1.1  # delta_a's kp has moved off its start
    memory, history = pid.m.copy(), (pid.e1.copy(), pid.e2.copy())
    changed = flight.controller.update({"channels.delta_a.gain_min.kp": 1.1, "channels.delta_a.gain_max.kp": 1.1,
                                        "channels.delta_t.adaptation.learning_rates.kp": 0.0})
    assert changed == ["channels.delta_a.gain_min.kp", "channels.delta_a.gain_max.kp",
                       "channels.delta_t.adaptation.learning_rates.kp"]
    assert pid.gains[0, 0] == 1.1  # clipped into [1.1, 1.1]
    np.testing.assert_array_equal(np.delete(pid.gains.ravel(), 0), np.delete(adapted.ravel(), 0))  # the rest kept
    np.testing.assert_array_equal(pid.m, memory)  # the PID state is kept
    np.testing.assert_array_equal(pid.e1, history[0])
    throttle_kp = pid.gains[2, 0]
    gains = np.array([out.gains for out in flight.fly(50)])
    assert np.all(gains[:, 0, 0] == 1.1) and np.all(gains[:, 2, 0] == throttle_kp)
    assert np.any(gains[-1, 2, 1] != gains[0, 2, 1])  # the throttle's ki still adapts


def test_guidance_setpoints_change_and_the_latches_stay():
    flight = Cruise()
    flight.fly(100)
    twin = copy.deepcopy(flight)
    start = flight.controller.guidance.start
    before = flight.step().reference[0]
    twin.step()
    flight.controller.update({"guidance.airspeed_mps": 8.0})
    out, ref = flight.step(), twin.step()
    assert out.signals["Va"] - ref.signals["Va"] == pytest.approx(0.8, abs=1e-12)
    assert flight.controller.guidance.start[2:] == start[2:]  # altitude and heading still the start's
    # the reference position goes on along the track without a jump (7.2 m/s until now, then 8)
    assert out.reference[0] - before == pytest.approx(7.2 * DT, abs=1e-9)
    assert flight.step().reference[0] - out.reference[0] == pytest.approx(8.0 * DT, abs=1e-9)


def test_takeoff_target_and_hover_heading_change_in_flight():
    cfg = load_phase("takeoff").controller
    assert cfg.guidance.target_altitude_m == 10.0
    controller = Controller(cfg, np.zeros(4))
    x = np.array([0, 0, -10.0, 0, 0, 0, *[np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0], 0, 0, 0])  # at 10 m
    for k in range(10):
        controller.step(k * DT, x, np.zeros((12, 4)), np.zeros(3))
    twin = copy.deepcopy(controller)
    controller.update({"guidance.target_altitude_m": 20.0, "guidance.outer.heading_rad": 0.5})
    assert controller.guidance.heading == 0.5 and twin.guidance.heading == 0.0
    for k in range(10, 110):  # held at 10 m for 1 s: the reference starts up toward the new target
        out = controller.step(k * DT, x, np.zeros((12, 4)), np.zeros(3))
        ref = twin.step(k * DT, x, np.zeros((12, 4)), np.zeros(3))
    assert -ref.reference[2] == 10.0 and -out.reference[2] > 10.2


@pytest.mark.parametrize("phase,preset", [(phase, preset) for phase in ("takeoff", "landing", "cruise")
                                          for preset in ("default", "paper_scheme")])
def test_what_may_change_in_flight(phase, preset):
    cfg = load_phase(phase, preset).controller
    fixed = {name for name in flatten(cfg, "") if not is_live(cfg, name)}
    per_channel = {"error", "limits", "sensitivity_output", "sensitivity_sign", "zero_error_history", "adaptation.law"}
    channel_fixed = {f"channels.{ch}.{f}" for ch in CHANNELS for f in per_channel}
    error_terms = {name for name in fixed if ".error." in name}  # the error weights, one name each
    observer = {f"wind.{name}" for name in WindEstimator.model_fields}  # built once: the wind observer
    if cfg.air_data is not None:  # and the air-data estimator
        observer |= {f"air_data.{name}" for name in AirDataEstimator.model_fields}
    assert fixed == {"dt_s", "gravity_mps2", "guidance.kind"} | observer | (channel_fixed - {
        f"channels.{ch}.error" for ch in CHANNELS}) | error_terms
    assert is_live(cfg, "channels.delta_e.gains.kp")
    rates = {"mit": "learning_rates.kd", "lyapunov": "rates.kd", "none": None}[cfg.channels.delta_a.adaptation.law]
    assert rates is None or is_live(cfg, f"channels.delta_a.adaptation.{rates}")
