"""The command-source protocol: factories by name, the AWPID's, the example controller's."""
import numpy as np
import pytest
from pydantic import ValidationError

from examples.fixed_pid_controller import controller as example
from tailsitter_awpid import Controller
from tailsitter_bringup.command_source import (CommandOutput, CommandSource, awpid,
                                               load_command_source)
from tailsitter_bringup.flight.config import load_phase

U0 = np.array([0.0, -0.05, 0.4, 0.0])
LEVEL = np.array([0.0, 0.0, -10.0, 7.2, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
LEVEL_FORCE = np.array([0.0, 0.0, -9.81])  # the IMU in level, unaccelerated flight


def test_a_factory_is_loaded_by_name():
    assert load_command_source("examples.fixed_pid_controller.controller:from_phase") is \
        example.from_phase
    assert load_command_source("tailsitter_bringup.command_source:awpid") is awpid


@pytest.mark.parametrize("spec, named", [
    ("examples.fixed_pid_controller.controller", "expected 'package.module:factory'"),
    ("no_such_package.mod:make", "cannot import no_such_package.mod"),
    ("examples.fixed_pid_controller.controller:GAINS_FILE", "no callable 'GAINS_FILE'"),
])
def test_a_bad_factory_name_is_named(spec, named):
    with pytest.raises(ValueError, match=named) as err:
        load_command_source(spec)
    assert repr(spec) in str(err.value)


def test_the_awpid_factory_is_the_phase_controller():
    source = awpid(load_phase("cruise"), U0)
    assert isinstance(source, Controller) and isinstance(source, CommandSource)
    assert isinstance(source.step(0.0, LEVEL, np.zeros((12, 4)), np.array([7.2, 0.0, 0.0]), LEVEL_FORCE),
                      CommandOutput)
    with pytest.raises(ValueError, match="identification: no controller"):
        awpid(load_phase("identification"), U0)


def test_the_example_is_a_command_source_for_cruise_phases_only():
    source = example.from_phase(load_phase("cruise"), U0)
    assert isinstance(source, CommandSource)
    out = source.step(0.0, LEVEL, np.zeros((12, 4)), np.array([7.2, 0.0, 0.0]), LEVEL_FORCE)
    assert isinstance(out, CommandOutput)
    assert out.command.shape == (4,) and out.reference.shape == (13,) and out.gains.shape == (4, 3)
    assert np.all(np.isfinite(out.command)) and out.events == ()
    with pytest.raises(ValueError, match="cruise phases; 'takeoff' is not one"):
        example.from_phase(load_phase("takeoff"), U0)


def test_the_examples_gains_file_is_validated(tmp_path):
    text = example.GAINS_FILE.read_text().replace("kp_psi:", "kp_psy:")
    bad = tmp_path / "gains.yaml"
    bad.write_text(text)
    with pytest.raises(ValidationError, match="kp_psy"):
        example.load_config(bad)


EXAMPLE = "examples.fixed_pid_controller.controller:from_phase"


def test_a_phase_flies_a_command_source_of_ones_own_in_process():
    """command_source in the phase (a campaign variant's override) replaces the AWPID in the
    Flight: the commands differ from the AWPID's and the short cruise still meets its criteria."""
    from tailsitter_bringup.flight.runner import run_inprocess
    own = run_inprocess(load_phase("cruise", overrides={"duration_s": 2.0, "command_source": EXAMPLE}), 0)
    awpid_run = run_inprocess(load_phase("cruise", overrides={"duration_s": 2.0}), 0)
    assert not np.array_equal(own.record.commands, awpid_run.record.commands)
    assert own.metrics["verdict"] == "success", own.metrics["criteria"]


def test_a_bad_command_source_is_a_configuration_error_naming_the_key():
    from tailsitter_bringup.flight.config import PhaseConfigError
    with pytest.raises(PhaseConfigError, match="command_source.*no_such_package"):
        load_phase("cruise", overrides={"command_source": "no_such_package.mod:make"})


def test_the_graph_refuses_an_in_process_command_source_and_points_to_node(tmp_path, capsys):
    from tailsitter_bringup.cli import main
    config = tmp_path / "own.yaml"
    import yaml
    from tailsitter_bringup.flight.config import phase_file
    data = yaml.safe_load(phase_file("cruise")[0])
    data["command_source"] = EXAMPLE
    config.write_text(yaml.safe_dump(data))
    assert main(["--config", str(config), "--out", str(tmp_path / "run")]) == 2
    assert "--node awpid=MODULE" in capsys.readouterr().err
