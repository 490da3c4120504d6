"""The excitation is a seeded pure function of time on all four inputs."""
import numpy as np
import pytest
from pydantic import ValidationError

from tailsitter_wnn_id.excitation import ExcitationConfig, excitation_command, excitation_signal

TRIM = np.array([0.002, 0.01, 0.34, -0.0003])
TIMES = np.arange(0.0, 20.0, 0.01)


def _signals(config, seed):
    return np.array([excitation_signal(t, config, seed) for t in TIMES])


def test_same_time_and_seed_give_the_same_command_other_seed_another():
    config = ExcitationConfig()
    a = np.array([excitation_command(t, TRIM, config, 3) for t in TIMES])
    b = np.array([excitation_command(t, TRIM, config, 3) for t in TIMES[::-1]])[::-1]  # any call order
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, np.array([excitation_command(t, TRIM, config, 4) for t in TIMES]))


def test_trim_before_start_then_every_input_moves():
    config = ExcitationConfig(start_s=1.0)
    commands = np.array([excitation_command(t, TRIM, config, 0) for t in TIMES])
    np.testing.assert_array_equal(commands[TIMES < 1.0], np.broadcast_to(TRIM, commands[TIMES < 1.0].shape))
    assert np.all(commands[TIMES >= 1.0].std(axis=0) > 0.0)


def test_multisine_has_the_stated_rms_and_uncorrelated_inputs():
    config = ExcitationConfig(start_s=0.0, period_s=10.0)
    s = _signals(config, 1)[TIMES < 10.0]  # one full period
    np.testing.assert_allclose(np.sqrt((s**2).mean(axis=0)), 1.0, rtol=1e-9)
    correlation = np.corrcoef(s.T)
    np.testing.assert_allclose(correlation - np.eye(4), 0.0, atol=1e-9)  # disjoint harmonics


@pytest.mark.parametrize("kind, pattern", [("3211", [1, 1, 1, -1, -1, 1, -1]), ("doublet", [1, -1])])
def test_sequences_excite_one_input_at_a_time_with_the_pattern(kind, pattern):
    config = ExcitationConfig(kind=kind, start_s=0.0, unit_s=0.5, gap_s=0.5)
    s = _signals(config, 2)
    assert np.all((s != 0).sum(axis=1) <= 1)
    for q in range(4):
        active = s[:, q][s[:, q] != 0]
        units = active.reshape(-1, 50)[:, 0]  # 50 samples per 0.5 s unit
        sign = units[0]
        np.testing.assert_array_equal(units[: len(pattern)], sign * np.array(pattern))


def test_bad_excitation_config_is_named():
    with pytest.raises(ValidationError, match="amplitude"):
        ExcitationConfig(amplitude=[0.1, 0.1])
    with pytest.raises(ValidationError, match="f_min_hz"):
        ExcitationConfig(f_min_hz=2.95, f_max_hz=3.0)
