"""The AWPID controller on the real plant (no identifier: a finite-difference sensitivity)."""
import dataclasses
import math
import typing

import numpy as np
import pytest
from tailsitter_sim import Plant, trim_hover, trim_level

from tailsitter_awpid import Controller
from tailsitter_awpid.attitude import rotate
from tailsitter_awpid.config import CHANNELS, ERROR_NAMES, Y12_NAMES, ChannelConfig, ErrorName, OutputName
from tailsitter_bringup.flight.config import load_phase

DT = 0.01
STILL_AIR = np.zeros(3)  # [Va alpha beta] standing or hovering in still air
LEVEL_FORCE = np.array([0.0, 0.0, -9.81])  # the IMU's specific force in level, unaccelerated flight


def linear_sensitivity(plant, x13, delta):
    """(12, 4) d y(k+1) / d u(k) ~ dt * d(xdot)/d(delta) for the velocity and rate rows."""
    B = np.zeros((13, 4))
    for j in range(4):
        d = np.zeros(4)
        d[j] = 1e-5
        B[:, j] = (plant.derivatives(x13, delta + d) - plant.derivatives(x13, delta - d)) / 2e-5
    S = np.zeros((12, 4))
    S[3:6] = DT * B[3:6]
    S[6:9] = DT * B[10:13]
    return S


def fly(phase, x0, u0, seconds, sensitivity=None, preset="default"):
    """Fly the phase's controller on the plant; ``sensitivity`` is an array or a callable of k."""
    plant = Plant("vbat")
    controller = Controller(load_phase(phase, preset).controller, u0)
    S = linear_sensitivity(plant, x0, u0) if sensitivity is None else sensitivity
    x, outs, u = x0.copy(), [], u0
    for k in range(int(seconds / DT)):
        out = controller.step(k * DT, x, S(k) if callable(S) else S, np.array(plant.air_data(x)),
                              plant.specific_force(x, u))
        outs.append(out)
        u = out.command
        x = plant.rk4_step(x, out.command, DT)
    return x, outs


def test_hover_recovers_from_an_offset_and_a_climb():
    trim = trim_hover(Plant("vbat"))
    x0 = trim.x13.copy()  # hovering at 10 m, the take-off's target altitude
    x0[3] = 1.0  # but climbing at 1 m/s (body x is up)
    x0[4] = 0.5  # and drifting east at 0.5 m/s (body y is east)
    x_end, outs = fly("takeoff", x0, trim.delta, 15.0)
    assert np.hypot(x_end[0], x_end[1]) < 0.05  # back over the start position it latched
    assert -x_end[2] == pytest.approx(10.0, abs=0.05)  # and back down at the target altitude
    assert np.linalg.norm(x_end[3:6]) < 0.05


def test_cruise_holds_altitude_speed_and_heading_from_table3():
    plant = Plant("vbat")
    trim = trim_level(plant, 7.2)
    x0 = np.array([0, 0, -10.0, 7.2, 0, 0, 1, 0, 0, 0, 0, 0, 0])  # Table 3: alpha = 0
    x, outs = fly("cruise", x0, trim.delta, 10.0, linear_sensitivity(plant, trim.x13, trim.delta))
    assert -x[2] == pytest.approx(10.0, abs=0.1)
    assert np.linalg.norm(x[3:6]) == pytest.approx(7.2, abs=0.05)
    v_ned = rotate(tuple(x[6:10]), tuple(x[3:6]))
    assert abs(math.atan2(v_ned[1], v_ned[0])) < 0.01


def test_gains_adapt_within_bounds_and_reference_is_x13_shaped():
    plant = Plant("vbat")
    trim = trim_level(plant, 7.2)
    x0 = np.array([0, 0, -10.0, 7.2, 0, 0, 1, 0, 0, 0, 0, 0, 0])
    cfg = load_phase("cruise", "paper_scheme").controller  # the MIT rule on every channel
    _, outs = fly("cruise", x0, trim.delta, 5.0, linear_sensitivity(plant, trim.x13, trim.delta), "paper_scheme")
    gains = np.array([o.gains for o in outs])
    assert np.any(gains[-1] != gains[0])  # the table start was off trim: something adapted
    lo = np.array([c.gain_min.as_tuple() for c in cfg.channels.ordered()])
    hi = np.array([c.gain_max.as_tuple() for c in cfg.channels.ordered()])
    assert np.all(gains >= lo) and np.all(gains <= hi)
    ref = outs[-1].reference
    assert ref.shape == (13,) and np.linalg.norm(ref[6:10]) == pytest.approx(1.0)


def test_channel_sensitivity_picks_each_channels_row():
    cfg = load_phase("cruise").controller
    controller = Controller(cfg, np.zeros(4))
    S = np.arange(48.0).reshape(12, 4)
    # p / delta_a, q / delta_e, u / delta_t, r / delta_r, each with sign +1
    assert controller.channel_sensitivity(S).tolist() == [S[6, 0], S[7, 1], S[3, 2], S[8, 3]]
    flipped = cfg.model_copy(update={"channels": cfg.channels.model_copy(
        update={"delta_r": cfg.channels.delta_r.model_copy(update={"sensitivity_sign": -1})})})
    assert Controller(flipped, np.zeros(4)).channel_sensitivity(S).tolist() == [S[6, 0], S[7, 1], S[3, 2], -S[8, 3]]


def test_landing_cuts_the_motor_on_contact():
    trim = trim_hover(Plant("vbat"))
    cfg = load_phase("landing").controller
    controller = Controller(cfg, trim.delta)
    x = trim.x13.copy()
    x[2] = 0.0  # standing on the ground
    confirm = cfg.guidance.motor_cut_confirm_steps
    for k in range(confirm):
        out = controller.step(k * DT, x, np.zeros((12, 4)), STILL_AIR)
        assert out.events == (() if k < confirm - 1 else ("motor_cut",))
    assert out.command[2] == cfg.channels.delta_t.limits[0]
    again = controller.step(DT, x, np.ones((12, 4)), STILL_AIR)
    assert again.events == () and again.command[2] == cfg.channels.delta_t.limits[0]
    np.testing.assert_array_equal(again.gains, out.gains)  # no adaptation after the cut


def test_landing_does_not_cut_the_motor_on_a_noisy_sample():
    trim = trim_hover(Plant("vbat"))
    cfg = load_phase("landing").controller
    controller = Controller(cfg, trim.delta)
    x = trim.x13.copy()
    for k in range(50):  # 1 cm above the ground, every other sample measured 1 cm below
        x[2] = 0.01 if k % 2 else -0.01
        out = controller.step(k * DT, x, np.zeros((12, 4)), STILL_AIR)
        assert out.events == ()
    assert out.command[2] > cfg.channels.delta_t.limits[0]


def test_an_uninformative_sensitivity_cannot_destabilise_the_loop():
    # In closed loop the identifiers' d(y_hat)/du often has the wrong sign (docs/control.md).
    # With a random one ten times the plant's true magnitude and learning rates 10^4 times
    # the phase's (at the phase's own the gains move by 0.1 % of their range), the elevator's
    # gains sweep from bound to bound; the bounds must still keep the Table 3 cruise flying.
    base = load_phase("cruise", "paper_scheme").controller.channels  # the MIT rule on every channel
    fast = {name: {"adaptation": {"learning_rates": {
        g: 1e4 * v for g, v in getattr(base, name).adaptation.learning_rates.model_dump().items()}}}
            for name in CHANNELS}
    cfg = load_phase("cruise", "paper_scheme", overrides={"controller": {"channels": fast}}).controller
    plant = Plant("vbat")
    trim = trim_level(plant, 7.2)
    noise = np.random.default_rng(5).normal(scale=5.0, size=(1000, 12, 4))
    controller = Controller(cfg, trim.delta)
    x = np.array([0, 0, -10.0, 7.2, 0, 0, 1, 0, 0, 0, 0, 0, 0])
    gains, u = [], trim.delta
    for k in range(1000):
        out = controller.step(k * DT, x, noise[k], np.array(plant.air_data(x)), plant.specific_force(x, u))
        gains.append(out.gains)
        u = out.command
        x = plant.rk4_step(x, out.command, DT)
    assert -x[2] == pytest.approx(10.0, abs=0.1)
    assert np.linalg.norm(x[3:6]) == pytest.approx(7.2, abs=0.05)
    gains = np.array(gains)
    lo = np.array([c.gain_min.as_tuple() for c in cfg.channels.ordered()])
    hi = np.array([c.gain_max.as_tuple() for c in cfg.channels.ordered()])
    assert np.all(gains >= lo) and np.all(gains <= hi)
    elevator = CHANNELS.index("delta_e")
    swept = (gains[:, elevator].max(axis=0) - gains[:, elevator].min(axis=0)) / (hi - lo)[elevator]
    assert np.all(swept > 0.9), swept


def test_air_data_of_the_wrong_shape_is_rejected_by_name():
    controller = Controller(load_phase("cruise").controller, np.zeros(4))
    x = np.array([0, 0, -10.0, 7.2, 0, 0, 1, 0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="air_data"):
        controller.step(0.0, x, np.zeros((12, 4)), np.array([7.2, 0.0]), LEVEL_FORCE)


def test_the_error_signals_are_named_and_compose_the_channel_errors():
    cfg = load_phase("cruise").controller
    controller = Controller(cfg, np.zeros(4))
    x = np.array([0, 0, -10.0, 7.2, 0, 0, 1, 0, 0, 0, 0.0, 0.02, 0])
    controller.step(0.0, x, np.zeros((12, 4)), np.array([7.2, 0.0, 0.0]), LEVEL_FORCE)  # latches h_ref = 10 m
    x[2] = -9.0  # 1 m low
    out = controller.step(0.01, x, np.zeros((12, 4)), np.array([6.7, 0.0, 0.0]), LEVEL_FORCE)  # and 0.5 m/s slow (pitot)
    assert tuple(out.signals) == ERROR_NAMES
    assert out.signals["h"] == 1.0 and out.signals["q"] == -0.02 and out.signals["p"] == 0.0
    Va = 7.2 - out.signals["Va"]  # the filtered airspeed
    assert out.signals["E"] == pytest.approx(1.0 + (7.2 ** 2 - Va ** 2) / (2 * 9.81))  # total energy, m
    # delta_t's error is {E: 0.4, Va: 0.7}: the weighted sum of those two signals, in that order
    assert out.errors[CHANNELS.index("delta_t")] == 0.0 + 0.4 * out.signals["E"] + 0.7 * out.signals["Va"]


def test_the_schema_names_are_the_declared_signal_names():
    assert typing.get_args(ErrorName) == ERROR_NAMES and typing.get_args(OutputName) == Y12_NAMES
    channel = load_phase("cruise").controller.channels.delta_t.model_dump()
    with pytest.raises(ValueError, match="error.airspeed"):
        ChannelConfig.model_validate({**channel, "error": {"airspeed": 1.0}})


def test_reseed_by_channel_name_restarts_only_that_pid():
    cfg = load_phase("cruise").controller
    x = np.array([0, 0, -10.0, 7.2, 0, 0, 1, 0, 0, 0, 0, 0, 0])
    air, S = np.array([7.2, 0.0, 0.0]), np.zeros((12, 4))
    controller, twin = Controller(cfg, np.full(4, 0.1)), Controller(cfg, np.full(4, 0.1))
    for c in (controller, twin):
        c.step(0.0, x, S, air, LEVEL_FORCE)
    controller.reseed(["delta_e"], u=[0.05])
    x[11] = 0.3  # a pitch rate: a new error on delta_e (and nowhere else)
    out, ref = controller.step(0.01, x, S, air, LEVEL_FORCE), twin.step(0.01, x, S, air, LEVEL_FORCE)
    e = CHANNELS.index("delta_e")
    assert out.command[e] == 0.05 + out.gains[e, 1] * out.errors[e]  # from 0.05, without the P kick
    assert ref.command[e] != out.command[e]
    others = [j for j in range(4) if j != e]
    np.testing.assert_array_equal(out.command[others], ref.command[others])
    with pytest.raises(ValueError, match="channels"):
        controller.reseed(["elevator"])


def test_the_elevator_feedforward_enters_by_its_increment_and_restarts_bumpless():
    cfg = load_phase("takeoff").controller
    trim = trim_hover(Plant("vbat"))
    x, u0, S = trim.x13.copy(), trim.delta, np.zeros((12, 4))
    controller, twin = Controller(cfg, u0), Controller(cfg, u0)
    trims = iter([0.0, -0.1, -0.15, -0.2])

    def with_trim(reference):
        def shifted(*args):
            return dataclasses.replace(reference(*args), elevator_feedforward_rad=next(trims))
        return shifted

    controller.guidance.reference = with_trim(controller.guidance.reference)
    e = CHANNELS.index("delta_e")
    steps = [(controller.step(k * DT, x, S, STILL_AIR), twin.step(k * DT, x, S, STILL_AIR)) for k in range(2)]
    assert steps[0][0].command[e] == steps[0][1].command[e]  # the first trim is latched, not a step
    assert steps[1][0].command[e] - steps[1][1].command[e] == pytest.approx(-0.1)  # then its increment
    for c in (controller, twin):
        c.reseed(["delta_e"], u=[0.05])
    out, ref = controller.step(0.02, x, S, STILL_AIR), twin.step(0.02, x, S, STILL_AIR)
    assert out.command[e] == ref.command[e]  # after a reseed the trim restarts from the next value
    out, ref = controller.step(0.03, x, S, STILL_AIR), twin.step(0.03, x, S, STILL_AIR)
    assert out.command[e] - ref.command[e] == pytest.approx(-0.05)
