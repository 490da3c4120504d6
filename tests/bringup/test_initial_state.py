"""The phase's initial state over the ground or relative to the air (flight.initial_x13)."""
import numpy as np
import pytest

from tailsitter_bringup.flight.config import PhaseConfigError, load_phase
from tailsitter_bringup.flight.flight import Flight, initial_x13


def cruise(turbulence: str, relative_to: str):
    return load_phase("cruise", overrides={"sim": {"turbulence": turbulence},
                                           "initial_state": {"velocity_relative_to": relative_to}})


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_an_air_relative_start_flies_its_airspeed_in_the_first_gust(seed):
    air = Flight(cruise("light", "air"), seed).sim
    ground = Flight(cruise("light", "ground"), seed).sim
    assert air.air_data()[0] == pytest.approx(7.2, abs=1e-9)  # Table 3's u is the airspeed
    assert np.allclose(air.air_data()[1:], 0.0, atol=1e-9)  # alpha = beta = 0 as printed
    # over the ground the same seed starts off its airspeed by the gust along the path
    assert abs(ground.air_data()[0] - 7.2) > 0.05
    assert np.allclose(air.air_ned, ground.air_ned)  # the same air at t = 0


def test_without_wind_both_readings_are_the_same_state():
    cfg = cruise("none", "air")
    assert np.array_equal(initial_x13(cfg, Flight(cfg, 0).sim), cfg.initial_state.x13())


def test_an_air_relative_start_on_the_ground_is_refused_naming_the_key():
    with pytest.raises(PhaseConfigError, match="velocity_relative_to"):
        load_phase("takeoff", overrides={"initial_state": {"velocity_relative_to": "air"}})
