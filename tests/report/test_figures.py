"""figures: every paper-style figure is written, as a PNG, for a run that has its topics."""
from __future__ import annotations

from bagfactory import Recorded, odometry, qos, write_bag

from tailsitter_bringup.bagread import read_run
from tailsitter_bringup.figures import all_figures

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
EXPECTED = {
    *(f"identification_{g}.png" for g in ("position", "velocity", "rates", "attitude")),
    *(f"tracking_{g}.png" for g in ("position", "velocity", "rates", "attitude")),
    "tracking_airspeed_altitude.png", "gains.png", "actuators.png", "trajectory_3d.png",
}


def test_every_figure_is_a_png(synthetic_run, tmp_path):
    figures = all_figures(read_run(synthetic_run.path, progress=False), tmp_path / "fig",
                          {"delta_t": (0.0, 1.0)})
    assert {f.path.name for f in figures} == EXPECTED
    for f in figures:
        assert f.path.read_bytes()[:8] == PNG_MAGIC and f.caption


def test_state_only_run_gets_the_trajectory_only(tmp_path):
    x = [0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    bag = write_bag(tmp_path / "state_only", {"/tailsitter/state": ("nav_msgs/msg/Odometry", qos())},
                    [Recorded("/tailsitter/state", k, odometry(k, x)) for k in range(3)])
    figures = all_figures(read_run(bag, progress=False), tmp_path / "fig", {})
    assert [f.path.name for f in figures] == ["trajectory_3d.png"]
