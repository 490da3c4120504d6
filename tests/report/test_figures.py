"""figures: a run with only some topics gets only the figures those topics allow.

That every figure of a full run is written as a PNG is checked on the report of a synthetic
run (test_report.py) and of a recorded one (test_recorded_run.py).
"""
from __future__ import annotations

import numpy as np
from bagfactory import Recorded, odometry, qos, write_bag

from tailsitter_bringup.analysis.bagread import read_run
from tailsitter_bringup.analysis.figures import all_figures


def test_state_only_run_gets_the_trajectory_only(tmp_path):
    x = [0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    bag = write_bag(tmp_path / "state_only", {"/tailsitter/state": ("nav_msgs/msg/Odometry", qos())},
                    [Recorded("/tailsitter/state", k, odometry(k, x)) for k in range(3)])
    figures = all_figures(read_run(bag, progress=False), tmp_path / "fig", {})
    assert [f.path.name for f in figures] == ["trajectory_3d.png"]


def test_airspeed_and_altitude_keep_the_sim_time(synthetic_run):
    from tailsitter_bringup.analysis.figures import _airspeed_altitude

    run = read_run(synthetic_run.path, progress=False)
    derived = _airspeed_altitude(run.state)
    assert np.array_equal(derived.t, run.state.t)
    np.testing.assert_allclose(derived.column("h"), -synthetic_run.y12[:, 2])
    np.testing.assert_allclose(derived.column("Va"), np.linalg.norm(synthetic_run.y12[:, 3:6], axis=1))


def test_a_route_gets_its_top_view_and_modes_are_spans(tmp_path):
    from tailsitter_bringup.analysis.bagread import Event
    from tailsitter_bringup.analysis.figures import mode_spans

    x = [0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    bag = write_bag(tmp_path / "route", {"/tailsitter/state": ("nav_msgs/msg/Odometry", qos())},
                    [Recorded("/tailsitter/state", k, odometry(k, x)) for k in range(3)])
    figures = all_figures(read_run(bag, progress=False), tmp_path / "fig", {}, waypoints=[(0.0, 0.0), (50.0, 0.0)])
    assert [f.path.name for f in figures] == ["trajectory_3d.png", "route_top_view.png"]
    events = [Event(0.0, "mode:takeoff", ""), Event(1.5, "liftoff", ""), Event(4.0, "mode:hover", "")]
    assert mode_spans(events, 9.0) == [("takeoff", 0.0, 4.0), ("hover", 4.0, 9.0)]


def test_the_3d_view_has_equal_scales():
    import matplotlib.pyplot as plt
    from tailsitter_bringup.analysis.figures import _equal_box

    ax = plt.figure().add_subplot(projection="3d")
    _equal_box(ax, np.array([[0.0, 0.0, 10.0], [200.0, 50.0, 10.01]]))  # 200 m north, 1 cm up
    aspect = ax.get_box_aspect()  # the box's sides in proportion to the extents: 1 m is 1 m on each axis
    np.testing.assert_allclose([aspect[0] / aspect[1], aspect[0] / aspect[2]], [4.0, 1000.0])  # z: 1e-3 of the largest
    plt.close("all")
