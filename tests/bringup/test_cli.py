"""bringup CLI in process: exit codes 0 / 1 / 2 / 130, the run folder, the summary table."""
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from tailsitter_bringup.cli import main
from tailsitter_bringup.flight.config import phase_file


def test_success_writes_metrics_and_config(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["--phase", "cruise", "--inprocess", "--duration", "2", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["verdict"] == "success" and metrics["backend"] == "inprocess" and metrics["steps"] == 200
    assert yaml.safe_load((out / "config.yaml").read_text())["duration_s"] == 2.0
    text = capsys.readouterr().out
    assert "SUCCESS" in text and "rms_altitude_error" in text and "paper T7" in text


def test_failed_flight_exits_1(tmp_path, capsys):
    # 3 s is not enough to climb to 10 m: the altitude-hold criterion fails
    assert main(["--phase", "takeoff", "--inprocess", "--duration", "3", "--out", str(tmp_path)]) == 1
    assert "FAIL" in capsys.readouterr().out
    criteria = {c["name"]: c for c in json.loads((tmp_path / "metrics.json").read_text())["criteria"]}
    assert not criteria["altitude_hold_error"]["passed"]


@pytest.mark.parametrize("argv, named", [
    (["--phase", "hover", "--inprocess"], "--phase"),
    (["--phase", "cruise", "--seed", "x", "--inprocess"], "--seed"),
    (["--phase", "cruise", "--duration", "0", "--inprocess"], "--duration"),
    (["--phase", "cruise", "--duration", "inf", "--inprocess"], "--duration"),
    (["--phase", "cruise", "--duration", "nan", "--inprocess"], "--duration"),
    (["--phase", "cruise", "--turbulence", "gale", "--inprocess"], "--turbulence"),
    (["--inprocess"], "--phase"),
])
def test_usage_errors_exit_2_naming_the_flag(argv, named, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert named in capsys.readouterr().err


def test_configuration_errors_exit_2_naming_the_input(tmp_path, capsys):
    malformed = tmp_path / "malformed.yaml"
    malformed.write_text("phase: [cruise\n")
    assert main(["--config", str(malformed), "--inprocess"]) == 2
    assert "malformed.yaml" in capsys.readouterr().err
    data = yaml.safe_load(phase_file("cruise")[0])
    del data["controller"]["channels"]["delta_r"]["limits"]
    missing = tmp_path / "missing.yaml"
    missing.write_text(yaml.safe_dump(data))
    assert main(["--config", str(missing), "--inprocess"]) == 2
    assert "controller.channels.delta_r.limits" in capsys.readouterr().err
    assert main(["--phase", "cruise", "--preset", "fastest", "--inprocess"]) == 2
    assert "fastest" in capsys.readouterr().err
    assert main(["--phase", "landing", "--config", str(missing), "--inprocess"]) == 2


def test_a_duration_shorter_than_one_step_exits_2(tmp_path, capsys):
    assert main(["--phase", "cruise", "--duration", "1e-9", "--inprocess", "--out", str(tmp_path / "r")]) == 2
    assert "shorter than one step" in capsys.readouterr().err


def test_out_never_overwrites_another_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["--phase", "cruise", "--inprocess", "--duration", "0.5", "--out", str(out)]) == 0
    before = (out / "metrics.json").read_text()
    capsys.readouterr()
    assert main(["--phase", "cruise", "--inprocess", "--duration", "1", "--out", str(out)]) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert (out / "metrics.json").read_text() == before
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "bag_0.mcap").write_bytes(b"")  # a ROS run's recording, no metrics yet
    assert main(["--phase", "cruise", "--inprocess", "--duration", "0.5", "--out", str(tmp_path / "bag")]) == 2
    assert not (tmp_path / "bag" / "metrics.json").exists()
    (tmp_path / "file").write_text("x")
    assert main(["--phase", "cruise", "--inprocess", "--out", str(tmp_path / "file")]) == 2
    assert "is a file" in capsys.readouterr().err


def test_ctrl_c_in_process_exits_130_with_the_metrics_of_the_steps_flown(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve().parents[2] / "bringup.py"),
                             "--phase", "cruise", "--inprocess", "--duration", "600", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not (out / "config.yaml").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(3.0)  # flying by now (60000 steps take about 10 s), or still compiling
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert "Traceback" not in err  # also when the signal came during numba's compilation
    if (out / "metrics.json").exists():  # else it came before the first step (a cold cache)
        assert 0 < json.loads((out / "metrics.json").read_text())["steps"] < 60000
    else:
        assert "interrupted before the first step" in err


class _StopAfter:
    """A stop flag that is set from the (k+1)-th look on: an interruption at a known step."""

    def __init__(self, k: int) -> None:
        self.k, self.looks = k, 0

    def is_set(self) -> bool:
        self.looks += 1
        return self.looks > self.k


def test_an_interrupted_run_has_the_metrics_of_the_steps_flown():
    from tailsitter_bringup.flight.config import load_phase
    from tailsitter_bringup.flight.runner import run_inprocess
    cfg = load_phase("cruise", overrides={"duration_s": 3.0})
    cut = run_inprocess(cfg, 0, _StopAfter(150))
    assert cut.interrupted and cut.metrics["steps"] == 150
    whole = run_inprocess(load_phase("cruise", overrides={"duration_s": 1.5}), 0)
    assert not whole.interrupted
    np.testing.assert_array_equal(cut.record.x_true, whole.record.x_true)  # the same 150 steps
    with pytest.raises(KeyboardInterrupt):
        run_inprocess(cfg, 0, _StopAfter(0))


@pytest.mark.parametrize("node, named", [
    ("recorder=tailsitter_bringup.graph.recorder", "--node recorder=tailsitter_bringup.graph.recorder: the role"),
    ("planner=my_pkg.node", "--node planner=my_pkg.node: the role"),
    ("awpid=no_such_package.node", "cannot import no_such_package.node"),
    ("awpid=tailsitter_awpid", "tailsitter_awpid is a package without __main__"),
])
def test_node_replacement_errors_exit_2_naming_the_role_or_module(node, named, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["--phase", "cruise", "--duration", "1", "--out", str(out), "--node", node]) == 2
    assert named in capsys.readouterr().err
    assert not out.exists()  # nothing started, nothing written


def test_node_replacement_module_that_raises_on_import_exits_2(tmp_path, capsys, monkeypatch):
    (tmp_path / "broken_node.py").write_text("raise RuntimeError('no gains file')\n")
    monkeypatch.chdir(tmp_path)  # python -m finds modules of the current directory first
    assert main(["--phase", "cruise", "--duration", "1", "--out", str(tmp_path / "run"),
                 "--node", "awpid=broken_node"]) == 2
    assert "--node awpid=broken_node: cannot import broken_node: RuntimeError: no gains file" in \
        capsys.readouterr().err


@pytest.mark.parametrize("argv, named", [
    (["--node", "awpid"], "ROLE=MODULE"),
    (["--node", "awpid=my.node", "--inprocess"], "--inprocess runs none"),
    (["--node", "awpid=tailsitter_awpid.node", "--node", "awpid=tailsitter_awpid.node"],
     "names a role twice"),
])
def test_node_replacement_usage_errors_exit_2(argv, named, capsys):
    try:
        code = main(["--phase", "cruise", "--duration", "1", *argv])
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    assert named in capsys.readouterr().err
