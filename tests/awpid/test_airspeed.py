"""The complementary airspeed filter (tailsitter_awpid.airspeed)."""
import numpy as np
import pytest

from tailsitter_awpid.airspeed import ComplementaryAirspeed

DT = 0.01


def test_first_sample_is_the_pitot_reading():
    assert ComplementaryAirspeed(0.05, DT).update(7.5, 7.2) == 7.5


def test_a_change_of_ground_speed_passes_at_once_and_a_wind_change_with_the_time_constant():
    f = ComplementaryAirspeed(0.05, DT)
    f.update(7.2, 7.2)
    assert f.update(7.7, 7.7) == pytest.approx(7.7)  # the vehicle sped up: no lag
    va = [f.update(8.7, 7.7) for _ in range(5)]  # a 1 m/s headwind gust
    gain = DT / (0.05 + DT)
    assert va[0] == pytest.approx(7.7 + gain)
    assert va[-1] == pytest.approx(7.7 + 1.0 - (1.0 - gain) ** 5)


def test_pitot_noise_is_reduced_to_the_low_pass_share():
    rng = np.random.default_rng(0)
    f = ComplementaryAirspeed(0.05, DT)
    out = np.array([f.update(7.2 + 0.2 * n, 7.2) for n in rng.standard_normal(20000)])
    gain = DT / (0.05 + DT)
    assert np.std(out[100:]) == pytest.approx(0.2 * np.sqrt(gain / (2 - gain)), rel=0.05)
