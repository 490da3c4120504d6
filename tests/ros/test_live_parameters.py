"""Parameters set on the running graph through the parameter services, as ``ros2 param set``
does: a live one acts from the next step and is announced and recorded, a bad value is refused
with its reason and the flight goes on, every other parameter is read-only."""
import json

import pytest
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
from rclpy.parameter import Parameter

from tailsitter_bringup.analysis.bagread import read_run
from tailsitter_bringup.flight.config import load_phase
from tailsitter_sim.ros import topics

from ros_harness import call_service

pytestmark = [pytest.mark.ros, pytest.mark.slow]

KP = "controller.channels.delta_e.gains.kp"
MU_W = "identifiers.run.wnn.mu_w"


def _set(observer, node: str, name: str, value):
    """The SetParametersResult of one parameter, as ``ros2 param set /node name value``."""
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    result, = call_service(observer, SetParameters, f"/{node}/set_parameters", request).results
    return result


def test_live_parameters_act_are_announced_and_the_rest_is_read_only(tmp_path, bringup, observer):
    cfg = load_phase("cruise")
    assert cfg.controller.channels.delta_e.gains.kp != -4.0
    run = bringup(tmp_path / "run", "--phase", "cruise", "--realtime", "--duration", "8")
    run.wait_for_log("sim", "progress")

    assert _set(observer, "awpid", KP, -4.0).successful
    refused = _set(observer, "awpid", KP, -100.0)  # outside [gain_min.kp, gain_max.kp]
    assert not refused.successful
    assert KP in refused.reason and "lies outside" in refused.reason
    assert _set(observer, "wnn_id", MU_W, 0.3).successful
    refused = _set(observer, "wnn_id", MU_W, -1.0)
    assert not refused.successful and refused.reason.startswith(f"{MU_W}: ")
    for node, name, value in (("awpid", "controller.dt_s", 0.02), ("sim", "sim.rate_hz", 50.0),
                              ("wnn_id", "identifiers.run.wnn.n_wavelets", 4),
                              ("recorder", "output_dir", "elsewhere")):
        result = _set(observer, node, name, value)
        assert (result.successful, result.reason) == (False, f"Trying to set a read-only parameter: {name}.")

    described = call_service(observer, DescribeParameters, "/awpid/describe_parameters",
                             DescribeParameters.Request(names=["controller.dt_s", KP]))
    assert [d.read_only for d in described.descriptors] == [True, False]
    answer = call_service(observer, GetParameters, "/awpid/get_parameters", GetParameters.Request(names=[KP]))
    assert answer.values[0].double_value == -4.0  # the refused value left it

    assert run.communicate(timeout_s=120) == 0, run.stderr[-3000:]  # the flight went on
    recorded = read_run(run.out_dir, progress=False)
    assert len(recorded.state.values) == 800
    changes = [e.body for e in recorded.events if e.kind == topics.PARAMETER_EVENT]
    assert [(e["node"], e["origin"], e["name"], e["value"]) for e in changes] == [
        ("awpid", "controller", KP, -4.0), ("wnn_id", "identifier", MU_W, 0.3)]
    k = changes[0]["step"]
    assert 0 < k < 800 and changes[1]["step"] >= k
    kp = recorded.gains.labels.index("delta_e.kp")
    assert recorded.gains.values[k, kp] == pytest.approx(-4.0, rel=1e-6)  # then adapted once
    assert recorded.gains.values[k - 1, kp] != pytest.approx(-4.0, rel=1e-2)
    metrics = json.loads((run.out_dir / "metrics.json").read_text())
    assert {"t": k / cfg.sim.rate_hz, "name": f"parameter:awpid/{KP}=-4.0"} in metrics["events"]
    assert {"t": changes[1]["step"] / cfg.sim.rate_hz, "name": f"parameter:wnn_id/{MU_W}=0.3"} in metrics["events"]
