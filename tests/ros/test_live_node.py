"""The awpid node's live parameters in this process (no graph): read-only declarations, a set
checked on a copy and applied, the schedule applied at its step and shown as the parameter."""
import os

import numpy as np
import pytest

from tailsitter_bringup.flight.config import load_phase
from tailsitter_bringup.graph.orchestrator import node_parameters
from tailsitter_sim.ros import topics
from tailsitter_sim.ros.params import params_file_text

ros_io = pytest.importorskip("tailsitter_sim.ros.io")
import rclpy  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from tailsitter_awpid.node import AwpidNode, PhaseCommandCore  # noqa: E402

pytestmark = pytest.mark.ros

KP = "controller.channels.delta_e.gains.kp"


def _awpid(tmp_path, schedule, edit=lambda params: None):
    """An awpid node of a 1 s cruise with ``schedule`` (rclpy's default context; shut down
    here when the node cannot be built), its events collected."""
    cfg = load_phase("cruise", overrides={"duration_s": 1.0, "parameter_schedule": schedule})
    params = node_parameters(cfg, seed=0, realtime=False, out_dir=tmp_path, u0=np.zeros(4),
                             lockstep_timeout_s=1.0)[topics.AWPID]
    edit(params)
    path = tmp_path / "awpid.yaml"
    path.write_text(params_file_text({topics.AWPID: params}))
    rclpy.init(args=["--ros-args", "--params-file", str(path)], domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        node = AwpidNode(PhaseCommandCore)
    except BaseException:
        rclpy.shutdown()
        raise
    events = []
    node.event = lambda kind, t=None, **detail: events.append((kind, t, detail))
    return node, events


def test_awpid_declares_structure_read_only_checks_sets_and_applies_its_schedule(tmp_path):
    node, events = _awpid(tmp_path, [{"t": 0.5, "node": "awpid", "name": KP, "value": -6.0},
                                     {"t": 0.2, "node": "wnn_id", "name": "identifiers.run.wnn.mu_w", "value": 0.5}])
    try:
        read_only = {name: node.describe_parameter(name).read_only
                     for name in ("controller.dt_s", "rate_hz", "parameter_schedule.0.value", KP, "use_sim_time")}
        assert read_only == {"controller.dt_s": True, "rate_hz": True, "parameter_schedule.0.value": True,
                             KP: False, "use_sim_time": False}
        assert not node.has_parameter("parameter_schedule.1.t")  # wnn_id's change is wnn_id's
        controller = node.core.source

        refused, = node.set_parameters([Parameter(KP, value=-100.0)])
        assert not refused.successful and refused.reason == (
            f"{KP} = -100.0 refused: controller: channels.delta_e: Value error, "
            "gains.kp = -100.0 lies outside [gain_min.kp, gain_max.kp] = [-7.5, -2.5]")  # docs/ros.md
        assert controller.config.channels.delta_e.gains.kp == -5.0 and node.get_parameter(KP).value == -5.0
        wrong_type, = node.set_parameters([Parameter(KP, value=-4)])  # ros2 param set ... -4
        assert not wrong_type.successful and wrong_type.reason.startswith("Wrong parameter type")
        assert node.set_parameters([Parameter(KP, value=-4.0)])[0].successful
        assert controller.config.channels.delta_e.gains.kp == -4.0  # acts from the next step
        assert events == []  # announced with the step it acts in

        node.live.before_step(ros_io.stamp_of_step(49, 100.0))
        assert events == [(topics.PARAMETER_EVENT, 0.49, {"origin": "controller", "step": 49, "name": KP, "value": -4.0})]
        node.live.before_step(ros_io.stamp_of_step(50, 100.0))
        assert events[1:] == [(topics.PARAMETER_EVENT, 0.5, {"origin": "controller", "step": 50, "name": KP, "value": -6.0})]
        assert controller.config.channels.delta_e.gains.kp == -6.0 and node.get_parameter(KP).value == -6.0
        node.live.before_step(ros_io.stamp_of_step(51, 100.0))
        assert len(events) == 2
    finally:
        node.destroy_node()
        rclpy.shutdown()


def test_a_bad_scheduled_change_in_the_params_file_names_it(tmp_path):
    def out_of_bounds(params):
        params["parameter_schedule.0.value"] = -100.0

    with pytest.raises(ValueError, match=rf"parameter_schedule\.0: {KP} = -100\.0 refused: .*lies outside"):
        _awpid(tmp_path, [{"t": 0.5, "node": "awpid", "name": KP, "value": -6.0}], out_of_bounds)
