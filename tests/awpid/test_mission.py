"""The mission's route geometry, its configuration errors, the bumpless hand-over and the mode
sequence (tailsitter_awpid.route, .mission; phases/mission.yaml)."""
import math

import numpy as np
import pytest

from tailsitter_awpid.config import Waypoint
from tailsitter_awpid.mission import MissionController, belly_heading
from tailsitter_awpid.route import PathTracker, build_path, route_problems
from tailsitter_bringup.flight.config import PhaseConfigError, load_phase
from tailsitter_bringup.flight.runner import run_inprocess

G = 9.81


def _route(*points):
    return [Waypoint(pn=p[0], pe=p[1], turn_radius_m=p[2] if len(p) > 2 else 0.0) for p in points]


def test_a_corner_is_an_arc_tangent_to_both_legs():
    segments = build_path(_route((0, 0), (100, 0, 20), (100, 100)))
    line0, arc, line1 = segments
    assert (line0.kind, arc.kind, line1.kind) == ("line", "arc", "line")
    assert line0.length == pytest.approx(80.0) and line1.length == pytest.approx(80.0)  # R tan(45 deg) = 20
    assert arc.length == pytest.approx(20 * math.pi / 2) and arc.sign == 1.0  # a right turn
    assert arc.center == pytest.approx((80.0, 20.0))


def test_the_tracker_gives_cross_track_course_and_distance_to_go():
    tracker = PathTracker(build_path(_route((0, 0), (100, 0, 20), (100, 100))))
    point = tracker.update((50.0, 2.0))  # 2 m east of the northbound leg: right of it
    assert point.cross_track == pytest.approx(2.0) and point.course == pytest.approx(0.0)
    assert tracker.to_go_m == pytest.approx(30 + 10 * math.pi + 80)
    point = tracker.update((80.0 + 20 * math.sin(0.5), 20 - 20 * math.cos(0.5)))  # on the arc
    assert tracker.index == 1 and point.cross_track == pytest.approx(0.0, abs=1e-9)
    assert point.curvature == pytest.approx(1 / 20) and point.course == pytest.approx(0.5)


def test_a_turn_tighter_than_the_bank_limit_allows_names_the_waypoint():
    problems = route_problems(_route((0, 0), (100, 0, 10), (100, 100)), 7.2, 0.35, G, "route")
    assert len(problems) == 1
    assert problems[0].startswith("route.waypoints.1.turn_radius_m: 10.0 m is tighter than the bank limit allows")
    assert "14.48 m" in problems[0]  # 7.2^2 / (9.81 tan 0.35)


def test_overlapping_arcs_and_a_reversal_at_one_point_are_errors():
    overlap = route_problems(_route((0, 0), (100, 0, 30), (100, 40, 30), (0, 40)), 7.2, 0.35, G, "r")
    assert any("r.waypoints.2: the leg from waypoint 1 is 40.0 m" in p for p in overlap)
    reversal = route_problems(_route((0, 0), (100, 0, 30), (0, 0)), 7.2, 0.35, G, "r")
    assert any("reversal at one point" in p for p in reversal)


@pytest.mark.parametrize("override, message", [
    ({"fixed_wing": {"guidance": {"waypoints": [{"pn": 0, "pe": 0}, {"pn": 180, "pe": 0, "turn_radius_m": 10},
                                                {"pn": 180, "pe": 80, "turn_radius_m": 30}, {"pn": 0, "pe": 0}]}}},
     "guidance.fixed_wing.guidance.waypoints.1.turn_radius_m: 10.0 m is tighter than the bank limit allows"),
    ({"pad": {"pn": 0.0, "pe": 0.0, "h_m": -2.0}}, "guidance.mission.pad: Value error, h_m: -2.0 m is below the ground"),
    ({"back_transition": {"deceleration_mps2": 0.1}}, "guidance.back_transition: starts"),
])
def test_an_unreachable_mission_is_a_configuration_error_naming_the_item(override, message):
    with pytest.raises(PhaseConfigError, match=message.replace(".", r"\.").replace("(", r"\(")):
        load_phase("mission", overrides={"controller": {"guidance": override}})


def test_the_hand_over_is_bumpless():
    cfg = load_phase("mission").controller
    mission = MissionController(cfg, np.array([0.0, 0.0, 0.5, 0.0]))
    command = np.array([0.05, -0.1, 0.6, 0.02])
    mission.controller.reseed(None, command)  # what a mode change does
    pid = mission.controller.pid
    error = np.array([0.1, -0.2, 0.3, 0.05])
    u = pid.step(error, np.zeros(4))
    assert u == pytest.approx(np.clip(command + pid.gains[:, 1] * error, pid.u_min, pid.u_max))  # u + ki e: no kick


def test_the_belly_heading_is_the_hover_heading_and_the_level_course():
    from tailsitter_sim.frames import quaternion_tuple_from_euler as q
    assert belly_heading(q(0.0, math.pi / 2, 0.7)) == pytest.approx(0.7)  # hover: the belly
    assert belly_heading(q(0.0, 0.02, -2.7)) == pytest.approx(-2.7)  # level flight: the nose


@pytest.mark.slow
def test_the_mission_flies_its_modes_in_order_and_a_timeout_aborts_to_hover():
    run = run_inprocess(load_phase("mission", overrides={"duration_s": 22.0}), seed=0)
    modes = [name for _, name in run.record.events if name.startswith("mode:")]
    assert modes == ["mode:takeoff", "mode:front_transition", "mode:fixed_wing"]
    short = {"duration_s": 16.0, "controller": {"guidance": {"front_transition": {"timeout_s": 1.0}}}}
    aborted = run_inprocess(load_phase("mission", overrides=short), seed=0)
    names = [name for _, name in aborted.record.events if ":" in name and not name.startswith("divergence")]
    assert names == ["mode:takeoff", "mode:front_transition", "abort:front_transition_timeout", "mode:hover"]
    no_abort = next(c for c in aborted.metrics["criteria"] if c["name"] == "no_abort")
    assert not no_abort["passed"] and aborted.metrics["verdict"] == "failed"
    assert not aborted.record.events or all(name != "crash" for _, name in aborted.record.events)


def test_freezing_the_mission_freezes_every_channel_set():
    from tailsitter_awpid.config import frozen_adaptation
    frozen = frozen_adaptation(load_phase("mission").controller)
    sets = [frozen.channels, *frozen.channel_sets.values()]
    assert len(sets) == 4 and all(ch.adaptation.law == "none" for s in sets for ch in s.ordered())


def test_the_back_transition_starts_its_throttle_from_a_share_of_the_hover_trim():
    from tailsitter_sim.frames import quaternion_tuple_from_euler as q
    cfg = load_phase("mission").controller
    share = cfg.guidance.back_transition.throttle_from_hover_trim
    assert 0.0 < share <= 1.0
    trim = np.array([0.0, 0.0, 0.7, 0.0])
    mission = MissionController(cfg, trim)
    level = q(0.0, 0.02, 0.0)
    mission._enter("back_transition", np.array([0.01, -0.02, 0.1, 0.0]), level)  # the throttle at 0.1 in level flight
    assert mission.controller.pid.u == pytest.approx([0.01, -0.02, share * 0.7, 0.0])
    mission._enter("back_transition", np.array([0.0, 0.0, 0.9, 0.0]), level)  # already above: kept
    assert mission.controller.pid.u[2] == pytest.approx(0.9)
