"""A phase's parameter_schedule: changes at step boundaries through the nodes' own live
parameter functions, validated by the phase schema, announced as events."""
import numpy as np
import pytest

from tailsitter_bringup.flight.config import PhaseConfigError, load_phase
from tailsitter_bringup.flight.runner import fly

KP = "controller.channels.delta_e.gains.kp"


def _cruise(schedule=(), duration=2.0):
    return load_phase("cruise", overrides={"duration_s": duration, "parameter_schedule": list(schedule)})


def test_a_scheduled_gain_acts_from_its_step_and_not_before():
    base = fly(_cruise(), 0)
    kp = _cruise().controller.channels.delta_e.gains.kp
    changed = fly(_cruise([{"t": 1.0, "node": "awpid", "name": KP, "value": 1.4 * kp}]), 0)
    k = 100  # t = 1.0 s at 100 Hz
    assert np.array_equal(base.commands[:k], changed.commands[:k])
    assert not np.array_equal(base.commands[k], changed.commands[k])
    # replaced at the boundary, then adapted once by eqs 33-35 before u(k) (a tiny step)
    assert changed.gains[k, 1, 0] == pytest.approx(1.4 * kp, rel=1e-6)
    assert base.gains[k, 1, 0] == pytest.approx(kp, rel=1e-3)
    assert (1.0, f"parameter:awpid/{KP}={1.4 * kp!r}") in changed.events


def test_an_identifier_learning_rate_changes_in_flight():
    base = fly(_cruise(), 0)
    changed = fly(_cruise([{"t": 0.5, "node": "wnn_id", "name": "identifiers.run.wnn.mu_w", "value": 0.5}]), 0)
    assert np.array_equal(base.estimates["wnn"][:51], changed.estimates["wnn"][:51])
    assert not np.array_equal(base.estimates["wnn"], changed.estimates["wnn"])


@pytest.mark.parametrize("change, message", [
    ({"t": 0.5, "node": "awpid", "name": "controller.channels.delta_e.gains.kq", "value": 1.0},
     r"parameter_schedule\.0 \(awpid\).*kq"),
    ({"t": 0.5, "node": "awpid", "name": "controller.dt_s", "value": 0.02}, r"parameter_schedule\.0 \(awpid\).*dt_s"),
    ({"t": 0.5, "node": "awpid", "name": KP, "value": float("nan")}, r"parameter_schedule\.0\.value"),
    ({"t": 5.0, "node": "awpid", "name": KP, "value": -1.5}, r"parameter_schedule\.0\.t.*never act"),
    ({"t": 0.5, "node": "wnn_id", "name": "identifiers.run.wnn.n_wavelets", "value": 4},
     r"parameter_schedule\.0 \(wnn_id\).*n_wavelets"),
    ({"t": 0.5, "node": "sim", "name": "sim.rate_hz", "value": 50.0}, r"parameter_schedule\.0\.node"),
])
def test_a_bad_change_is_a_configuration_error_naming_it(change, message):
    with pytest.raises(PhaseConfigError, match=message):
        _cruise([change])
