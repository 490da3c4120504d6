"""Adaptation laws chosen per channel by data: the table, the law interface, frozen = MIT at rate 0."""
import copy
import typing

import numpy as np
import pytest
from tailsitter_sim import Plant, trim_level

from tailsitter_awpid import Controller
from tailsitter_awpid.adaptation import LAWS, FrozenGains, MitRule, make_laws
from tailsitter_awpid.config import CHANNELS, Adaptation, ControllerConfig, frozen_adaptation
from tailsitter_awpid.pid import AdaptiveIncrementalPID
from tailsitter_bringup.flight.config import load_phase

DT = 0.01
ELEVATOR = CHANNELS.index("delta_e")


def cruise(adaptation: dict | None = None) -> ControllerConfig:
    """The shipped cruise's controller under the MIT rule on every channel (preset paper_scheme)
    with the ``adaptation`` of some channels replaced."""
    data = load_phase("cruise", "paper_scheme").controller.model_dump()
    for name, law in (adaptation or {}).items():
        data["channels"][name]["adaptation"] = law
    return ControllerConfig.model_validate(data)


def fly(cfg, steps=300):
    """Commands and gains of the cruise flown on the plant with a random (seeded) sensitivity."""
    plant = Plant("vbat")
    trim = trim_level(plant, 7.2)
    controller = Controller(cfg, trim.delta)
    sensitivity = np.random.default_rng(3).normal(scale=0.5, size=(steps, 12, 4))
    x = np.array([0, 0, -10.0, 7.2, 0, 0, 1, 0, 0, 0, 0, 0, 0])
    commands, gains, u = [], [], trim.delta
    for k in range(steps):
        out = controller.step(k * DT, x, sensitivity[k], np.array(plant.air_data(x)), plant.specific_force(x, u))
        u = out.command
        commands.append(out.command)
        gains.append(out.gains)
        x = plant.rk4_step(x, out.command, DT)
    return np.array(commands), np.array(gains)


def test_every_law_of_the_schema_has_a_class_and_no_other():
    union = typing.get_args(typing.get_args(Adaptation)[0])
    assert {typing.get_args(model.model_fields["law"].annotation)[0] for model in union} == set(LAWS)


def test_frozen_gains_fly_exactly_like_the_mit_rule_with_zero_learning_rates():
    frozen = cruise({name: {"law": "none"} for name in CHANNELS})
    zero = cruise({name: {"law": "mit", "learning_rates": {"kp": 0.0, "ki": 0.0, "kd": 0.0}}
                   for name in CHANNELS})
    commands_frozen, gains_frozen = fly(frozen)
    commands_zero, _ = fly(zero)
    np.testing.assert_array_equal(commands_frozen, commands_zero)
    assert np.all(gains_frozen == gains_frozen[0])
    commands_mit, gains_mit = fly(cruise())  # the MIT rule's rates do move the gains and the commands
    assert np.any(gains_mit[-1] != gains_mit[0]) and np.any(commands_mit != commands_frozen)


def test_the_law_is_chosen_per_channel():
    cfg = cruise({"delta_e": {"law": "none"}})
    laws = make_laws([ch.adaptation for ch in cfg.channels.ordered()], cfg.sensitivity_clip)
    assert [(type(law), law.channels.tolist()) for law in laws] == [(MitRule, [0, 2, 3]), (FrozenGains, [1])]
    _, gains = fly(cfg)
    assert np.all(gains[:, ELEVATOR] == gains[0, ELEVATOR])
    others = [j for j in range(4) if j != ELEVATOR]
    assert np.any(gains[-1, others] != gains[0, others])


class Recorder:
    """A law that records what the bank hands it and sets kp to the step count."""

    def __init__(self):
        self.channels = np.array([0])
        self.calls = []

    def update(self, gains, gain_min, gain_max, e, e1, e2, s, unsaturated, alpha_margin):
        self.calls.append((e[0], e1[0], e2[0], s[0], bool(unsaturated[0]), alpha_margin))
        gains[0, 0] = len(self.calls)


def test_a_law_gets_the_error_history_sensitivity_and_saturation_flag_before_eq32():
    law = Recorder()
    pid = AdaptiveIncrementalPID(gains=[(0.0, 1.0, 0.0)], gain_min=[(-10, -10, -10)], gain_max=[(10, 10, 10)],
                                 u_min=[-1.0], u_max=[1.0], u_initial=[0.0], laws=[law])
    outputs = [pid.step(np.array([e]), np.array([s]), alpha_margin=m)[0]
               for e, s, m in ((0.5, 7.0, np.inf), (0.75, 8.0, 0.03), (-0.25, 9.0, -0.01))]
    assert law.calls == [(0.5, 0.5, 0.5, 7.0, True, np.inf),     # the history starts at e(0); u(-1) = 0
                         (0.75, 0.5, 0.5, 8.0, True, 0.03),      # u(0) = 0.5, inside [-1, 1]
                         (-0.25, 0.75, 0.5, 9.0, False, -0.01)]  # u(1) on the upper limit
    # the law's kp acts on the same step: u(0) = 0 + 1 * 0 + 1 * 0.5, u(1) = clip(0.5 + 2 * 0.25 + 0.75)
    assert outputs[:2] == [0.5, 1.0]
    pid.step(np.array([0.0]), np.array([0.0]), adapt=False)
    assert len(law.calls) == 3  # not called while adaptation is off


def test_a_channel_may_have_only_one_law():
    with pytest.raises(ValueError, match="laws"):
        AdaptiveIncrementalPID(gains=[(1, 0, 0)], gain_min=[(0, 0, 0)], gain_max=[(2, 2, 2)], u_min=[-1],
                               u_max=[1], u_initial=[0], laws=[FrozenGains([0]), MitRule([0], [(1, 1, 1)])])


def test_frozen_adaptation_sets_law_none_on_every_channel_and_changes_nothing_else():
    cfg = cruise({"delta_t": {"law": "lyapunov", "rates": {"kp": 0.01, "ki": 0.0, "kd": 0.0},
                              "error_scale": 0.3, "leakage": 0.001}})
    frozen = frozen_adaptation(cfg)
    assert [ch.adaptation.law for ch in frozen.channels.ordered()] == ["none"] * 4
    for before, after in zip(cfg.channels.ordered(), frozen.channels.ordered()):
        assert before.model_copy(update={"adaptation": after.adaptation}) == after
    _, gains = fly(frozen)
    assert np.all(gains == gains[0])


class PythonOnly:
    """A compiled law behind a plain ``update``: the bank calls it from Python, not in its one compiled call."""

    def __init__(self, law):
        self.channels, self.update = law.channels, law.update


def bank_flight(cfg: ControllerConfig, python_only: bool, steps=300):
    """Commands and gains of the cruise controller's PID bank on seeded random errors,
    sensitivities and alpha margins, with its laws stepped in the bank's compiled call or
    (``python_only``) each through its own update."""
    controller = Controller(cfg, trim_level(Plant("vbat"), 7.2).delta)
    pid = controller.pid
    if python_only:
        pid = AdaptiveIncrementalPID(pid.gains, pid.gain_min, pid.gain_max, pid.u_min, pid.u_max, pid.u,
                                     [PythonOnly(law) for law in pid.laws], pid.rho, pid.zero_history)
    rng = np.random.default_rng(5)
    errors, sensitivity = rng.normal(scale=0.05, size=(steps, 4)), rng.normal(scale=0.5, size=(steps, 4))
    margins = rng.uniform(-0.05, 0.2, size=steps)
    commands, gains = [], []
    for k in range(steps):
        commands.append(pid.step(errors[k], sensitivity[k], alpha_margin=margins[k]))
        gains.append(pid.gains.copy())
    return np.array(commands), np.array(gains)


def test_the_banks_one_compiled_call_steps_each_law_as_its_own_update_would():
    cfg = load_phase("cruise").controller  # lyapunov, certainty equivalence (with a stall guard) and none
    mit = cruise()  # the MIT rule on every channel
    for config in (cfg, mit):
        compiled, python = bank_flight(config, False), bank_flight(config, True)
        np.testing.assert_array_equal(compiled[0], python[0])
        np.testing.assert_array_equal(compiled[1], python[1])
        assert np.any(compiled[1][-1] != compiled[1][0])  # the laws did move the gains


def test_a_deep_copy_of_the_bank_keeps_its_laws_rows_in_the_copy():
    controller = Controller(load_phase("cruise").controller, trim_level(Plant("vbat"), 7.2).delta)
    twin = copy.deepcopy(controller)
    twin.update({"channels.delta_a.adaptation.leakage": 0.5})
    law = twin.pid.laws[0]
    assert law.parameters[0, 5] == 0.5 and np.shares_memory(law.parameters, twin.pid._arguments[3])
    assert controller.pid.laws[0].parameters[0, 5] == 0.002
