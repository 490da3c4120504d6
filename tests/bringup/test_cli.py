"""bringup CLI in process: exit codes 0 / 1 / 2, the run folder, the summary table."""
import json

import pytest
import yaml

from tailsitter_bringup.cli import main
from tailsitter_bringup.config import phase_file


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
