"""Vehicle perturbations and in-flight faults: what each one does to the plant, and only that.

Physics checks compare the perturbed plant with the nominal one at the same state and
command: each perturbation must change exactly the terms it names by exactly its factor.
"""
import math

import numpy as np
import pytest
from pydantic import ValidationError

from tailsitter_sim import Plant, SimConfig, Simulator, trim_hover, trim_level
from tailsitter_sim import dynamics as dyn
from tailsitter_sim.frames import x13_from_state12
from tailsitter_sim.params import C, K_MOTOR, PARAM_NAMES, S
from tailsitter_sim.clock import step_at
from tailsitter_sim.perturbation import Perturbation, perturbed_vehicle

VBAT = Plant("vbat")
HOVER = trim_hover(VBAT)
CRUISE = trim_level(VBAT, 7.2, pd=-30.0)
# a state with free-stream air and slipstream: climbing at 5 m/s, pitched 20 deg below vertical
CLIMB = x13_from_state12([0, 0, -20, 5.0, 0.3, 1.0, 0.1, -0.2, 0.05, 0.1, 1.2, 0.3])
CHANNEL = {"delta_a": 0, "delta_e": 1, "delta_r": 3}


def perturbed(**perturbation) -> Plant:
    return Plant(perturbed_vehicle(VBAT.vehicle, Perturbation.model_validate(perturbation)))


def sim_with(**config) -> Simulator:
    return Simulator("vbat", SimConfig.model_validate(config), seed=0)


def test_the_nominal_perturbation_is_the_vehicle_itself():
    assert perturbed_vehicle(VBAT.vehicle, Perturbation()) is VBAT.vehicle
    sim = sim_with()
    assert np.array_equal(sim.plant.params, sim.nominal_plant.params)
    assert sim.plant.params is not sim.nominal_plant.params  # a fault must never reach the nominal plant


def test_mass_scale_raises_the_hover_thrust_term_by_the_same_factor():
    k = VBAT.vehicle.propeller.k_motor
    heavy = trim_hover(perturbed(mass_scale=1.25))
    assert (k * heavy.delta[2]) ** 2 == pytest.approx(1.25 * (k * HOVER.delta[2]) ** 2, rel=1e-9)
    # the simulator integrates the heavy vehicle; its nominal plant still trims as before
    sim = sim_with(perturbation={"mass_scale": 1.25})
    assert np.array_equal(trim_hover(sim.nominal_plant).delta, HOVER.delta)
    assert trim_hover(sim.plant).delta[2] == pytest.approx(heavy.delta[2], rel=1e-12)


def test_thrust_scale_scales_the_thrust_at_the_same_command():
    weak = perturbed(thrust_scale=0.8)
    # on the tail at rest (Va = 0) the whole x force above the weight is thrust
    gx = dyn.gravity_force(HOVER.x13, VBAT.params)[0]
    thrust = VBAT.forces_moments(HOVER.x13, HOVER.delta)[0] - gx
    assert weak.forces_moments(HOVER.x13, HOVER.delta)[0] - gx == pytest.approx(0.8 * thrust, rel=1e-12)
    # in the air the commanded term (k_motor dt)^2 scales; the -Va^2 term is the airframe's
    va, dt = 7.2, 0.6
    nominal, _ = dyn.propeller(va, dt, VBAT.params)
    scaled, torque = dyn.propeller(va, dt, weak.params)
    c = 0.5 * VBAT.vehicle.physical.rho * VBAT.vehicle.propeller.S_prop * VBAT.vehicle.propeller.C_prop
    assert scaled + c * va * va == pytest.approx(0.8 * (nominal + c * va * va), rel=1e-12)
    assert torque == dyn.propeller(va, dt, VBAT.params)[1]  # the roll torque stays


@pytest.mark.parametrize("surface", ["delta_a", "delta_e", "delta_r"])
@pytest.mark.parametrize("x13, delta", [(HOVER.x13, HOVER.delta), (CLIMB, CRUISE.delta)],
                         ids=["slipstream only", "free stream and slipstream"])
def test_surface_effectiveness_scales_that_surfaces_whole_increment(surface, x13, delta):
    half = perturbed(surface_effectiveness={surface: 0.5})
    deflected = np.array(delta, dtype=float)
    deflected[CHANNEL[surface]] += 0.1

    def increment(plant):
        return plant.forces_moments(x13, deflected) - plant.forces_moments(x13, delta)

    nominal = increment(VBAT)
    assert np.max(np.abs(nominal)) > 1e-3  # the surface has authority here (slipstream at rest)
    np.testing.assert_allclose(increment(half), 0.5 * nominal, rtol=1e-9, atol=1e-14)
    # the other surfaces' derivatives are untouched: the same increment with another surface
    other = next(s for s in CHANNEL if s != surface)
    moved = np.array(delta, dtype=float)
    moved[CHANNEL[other]] += 0.1
    np.testing.assert_allclose(half.forces_moments(x13, moved) - half.forces_moments(x13, delta),
                               VBAT.forces_moments(x13, moved) - VBAT.forces_moments(x13, delta), rtol=1e-9, atol=1e-14)


def test_elevator_effectiveness_halves_its_pitching_moment_with_slipstream():
    half = perturbed(surface_effectiveness={"delta_e": 0.5})
    up = HOVER.delta + [0.0, 0.1, 0.0, 0.0]
    nominal = VBAT.forces_moments(HOVER.x13, up)[4] - VBAT.forces_moments(HOVER.x13, HOVER.delta)[4]
    thrust, _ = dyn.propeller(0.0, HOVER.delta[2], VBAT.params)
    ts = VBAT.vehicle.tailsitter.slipstream
    expected = ts.surface_fraction * thrust / ts.A_prop * VBAT.params[S] * VBAT.params[C] * \
        VBAT.vehicle.aerodynamics.C_mde * 0.1  # Va = 0: all of it is the slipstream's
    assert nominal == pytest.approx(expected, rel=1e-12)
    halved = half.forces_moments(HOVER.x13, up)[4] - half.forces_moments(HOVER.x13, HOVER.delta)[4]
    assert halved == pytest.approx(0.5 * expected, rel=1e-12)


def test_cm0_offset_adds_its_pitching_moment():
    offset = -0.02
    shifted = perturbed(cm0_offset=offset)
    va, alpha, _ = VBAT.air_data(CRUISE.x13)
    qbar = 0.5 * VBAT.vehicle.physical.rho * va * va
    change = shifted.forces_moments(CRUISE.x13, CRUISE.delta) - VBAT.forces_moments(CRUISE.x13, CRUISE.delta)
    # C_m0 enters C_m's linear part, which the high-alpha blend weights by (1 - sigma)
    blend = 1.0 - dyn.sigma(alpha, VBAT.params[dyn.M_SIGMOID], VBAT.params[dyn.ALPHA0])
    assert blend > 0.99
    assert change[4] == pytest.approx(qbar * VBAT.params[S] * VBAT.params[C] * offset * blend, rel=1e-9)
    assert np.array_equal(change[[0, 1, 2, 3, 5]], np.zeros(5))


def test_inertia_scale_divides_the_angular_acceleration():
    heavy = perturbed(inertia_scale=2.0)
    x = CLIMB.copy()
    x[10:13] = 0.0  # no gyroscopic terms: the rates' derivatives are J^-1 times the moments
    nominal = VBAT.derivatives(x, CRUISE.delta)
    scaled = heavy.derivatives(x, CRUISE.delta)
    np.testing.assert_allclose(scaled[10:13], nominal[10:13] / 2.0, rtol=1e-12)
    assert np.array_equal(scaled[:10], nominal[:10])


@pytest.mark.parametrize("rate_hz", [100.0, 250.0, 30.0])
def test_fault_step_is_the_first_boundary_at_or_after_t(rate_hz):
    for k in range(3000):
        assert step_at(k / rate_hz, rate_hz) == k
        assert step_at(k / rate_hz + 1e-9, rate_hz) == k + 1
    assert step_at(0.5, 100.0) == 50 and step_at(0.505, 100.0) == 51 and step_at(0.3, 100.0) == 30


def _fly(sim: Simulator, steps: int, command) -> tuple[list, list]:
    sim.reset(CRUISE.x13, CRUISE.delta)
    states, events = [], []
    for k in range(steps):
        events += [(k, ev) for ev in sim.step(command(k))]
        states.append(sim.x13.copy())
    return states, events


def _doublet(k):
    return CRUISE.delta + [0.0, 0.02 * math.sin(0.1 * k), 0.0, 0.01 * math.cos(0.07 * k)]


def test_a_fault_acts_from_its_step_exactly_and_is_deterministic():
    fault = {"t": 0.5, "kind": "thrust_scale", "value": 0.7}
    sim = sim_with(faults=[fault])
    states, events = _fly(sim, 100, _doublet)
    plain, no_events = _fly(sim_with(), 100, _doublet)
    assert no_events == []
    assert [(k, ev.t, ev.kind) for k, ev in events] == [(50, 0.5, "fault")]
    assert "thrust_scale 0.7" in events[0][1].detail and events[0][1].values == {"value": 0.7}
    # step k advances [k/100, (k+1)/100): the first 50 steps are the nominal flight bit for bit
    assert all(np.array_equal(a, b) for a, b in zip(states[:50], plain[:50]))
    assert not np.array_equal(states[50], plain[50])
    assert sim.plant.params[K_MOTOR] == VBAT.params[K_MOTOR] * math.sqrt(0.7)
    assert np.array_equal(sim.nominal_plant.params, VBAT.params)
    again, events_again = _fly(sim, 100, _doublet)  # reset undoes the fault; it happens again
    assert all(np.array_equal(a, b) for a, b in zip(states, again))
    assert [(k, ev) for k, ev in events_again] == events


def test_a_fault_scale_is_relative_to_the_start_and_replaces_the_earlier_one():
    sim = sim_with(perturbation={"surface_effectiveness": {"delta_e": 0.8}},
                   faults=[{"t": 0.2, "kind": "surface_effectiveness", "channel": "delta_e", "value": 0.5},
                           {"t": 0.1, "kind": "surface_effectiveness", "channel": "delta_e", "value": 0.25}])
    start = sim.plant.params.copy()
    c_mde = sim.plant.vehicle.aerodynamics.C_mde
    assert c_mde == VBAT.vehicle.aerodynamics.C_mde * 0.8
    index = PARAM_NAMES.index("C_mde")
    _, events = _fly(sim, 30, _doublet)
    assert [(k, ev.values["value"]) for k, ev in events] == [(10, 0.25), (20, 0.5)]  # time order
    assert sim.plant.params[index] == c_mde * 0.5
    changed = np.flatnonzero(sim.plant.params != start)
    assert [sim.plant.params[i] / start[i] for i in changed] == [0.5] * 3  # C_Lde, C_Dde, C_mde


def test_faults_of_the_same_step_apply_in_list_order():
    sim = sim_with(faults=[{"t": 0.104, "kind": "thrust_scale", "value": 0.5},
                           {"t": 0.1, "kind": "thrust_scale", "value": 0.9},
                           {"t": 0.101, "kind": "thrust_scale", "value": 0.6}])
    _, events = _fly(sim, 12, _doublet)
    assert [(k, ev.values["value"]) for k, ev in events] == [(10, 0.9), (11, 0.5), (11, 0.6)]
    assert sim.plant.params[K_MOTOR] == VBAT.params[K_MOTOR] * math.sqrt(0.6)


@pytest.mark.parametrize("lag", [0.0, 0.05])
def test_surface_stuck_holds_the_surface_while_the_command_moves(lag):
    sim = sim_with(actuator_lag={"delta_e": lag},
                   faults=[{"t": 0.3, "kind": "surface_stuck", "channel": "delta_e", "value": 0.1}])
    sim.reset(CRUISE.x13, CRUISE.delta)
    positions, commanded = [], []
    for k in range(60):
        command = _doublet(k) + [0.0, 0.2 * math.sin(0.3 * k), 0.0, 0.0]
        commanded.append(command[1])
        events = sim.step(command)
        assert [ev.kind for ev in events] == (["fault"] if k == 30 else [])
        positions.append((sim.delta.copy(), sim.command.copy()))
    assert all(delta[1] == 0.1 and held[1] == 0.1 for delta, held in positions[30:])
    assert len(set(np.round(commanded[30:], 6))) > 20  # the command kept moving
    assert positions[29][0][1] != 0.1
    # the other inputs still follow their commands
    assert positions[-1][1][3] == pytest.approx(_doublet(59)[3], abs=1e-15)


def test_a_stuck_throttle_holds_its_value_through_rejected_commands():
    sim = sim_with(faults=[{"t": 0.0, "kind": "surface_stuck", "channel": "delta_t", "value": 0.3}])
    sim.reset(CRUISE.x13, CRUISE.delta)
    events = sim.step(CRUISE.delta)
    assert [ev.kind for ev in events] == ["fault"] and "delta_t at 0.3" in events[0].detail
    assert [ev.kind for ev in sim.step([np.nan, 0, 1, 0])] == ["rejected_command"]
    assert sim.command[2] == 0.3 and sim.delta[2] == 0.3


@pytest.mark.parametrize("config, key", [
    ({"perturbation": {"mass_scale": -1.0}}, "perturbation.mass_scale"),
    ({"perturbation": {"inertia_scale": 0.0}}, "perturbation.inertia_scale"),
    ({"perturbation": {"thrust_scale": float("nan")}}, "perturbation.thrust_scale"),
    ({"perturbation": {"surface_effectiveness": {"delta_e": -0.5}}}, "perturbation.surface_effectiveness.delta_e"),
    ({"perturbation": {"cm0_offset": float("inf")}}, "perturbation.cm0_offset"),
    ({"perturbation": {"mass": 1.2}}, "perturbation.mass"),
    ({"faults": [{"t": -0.1, "kind": "thrust_scale", "value": 0.5}]}, "faults.0.thrust_scale.t"),
    ({"faults": [{"t": float("nan"), "kind": "thrust_scale", "value": 0.5}]}, "faults.0.thrust_scale.t"),
    ({"faults": [{"t": 1, "kind": "thrust_scale", "value": 0.5},
                 {"t": 1, "kind": "thrust_scale", "value": 0.0}]}, "faults.1.thrust_scale.value"),
    ({"faults": [{"t": 1, "kind": "surface_effectiveness", "channel": "delta_t", "value": 0.5}]},
     "faults.0.surface_effectiveness.channel"),
    ({"faults": [{"t": 1, "kind": "surface_stuck", "channel": "flap", "value": 0.1}]}, "faults.0.surface_stuck.channel"),
    ({"faults": [{"t": 1, "kind": "engine_fire"}]}, "faults.0"),
    ({"faults": [{"t": 1, "kind": "thrust_scale"}]}, "faults.0.thrust_scale.value"),
])
def test_bad_perturbations_and_faults_name_the_key(config, key):
    with pytest.raises(ValidationError) as err:
        SimConfig.model_validate(config)
    assert key in [".".join(map(str, e["loc"])) for e in err.value.errors()]


def test_a_stuck_value_beyond_the_limits_is_named():
    config = SimConfig.model_validate({"faults": [{"t": 0, "kind": "thrust_scale", "value": 0.5},
                                                  {"t": 1, "kind": "surface_stuck", "channel": "delta_e", "value": 0.5}]})
    with pytest.raises(ValueError, match=r"sim\.faults\.1\.value: delta_e stuck at 0\.5 is beyond"):
        Simulator("vbat", config)
