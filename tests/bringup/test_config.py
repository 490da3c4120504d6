"""The phase schema: every shipped phase and preset loads; bad input is rejected by name."""
import pytest
import yaml

from tailsitter_bringup.flight.config import PHASES, PhaseConfigError, deep_merge, load_phase, phase_file, phase_presets


@pytest.mark.parametrize("phase", PHASES)
def test_every_shipped_phase_and_preset_validates(phase):
    for preset in phase_presets(phase):
        cfg = load_phase(phase, preset)
        assert cfg.phase == phase and cfg.preset == preset
        assert cfg.deviations, "every phase file lists its deviations from the paper"
        assert (cfg.controller is None) == (phase == "identification")


def test_paper_preset_carries_the_tables_gains():
    takeoff = load_phase("takeoff", "paper").controller.channels
    assert takeoff.delta_a.gains.as_tuple() == (65.0, -9.0, -9.0)  # Table 2, u1
    landing = load_phase("landing", "paper").controller.channels
    assert landing.delta_t.gains.as_tuple() == (1.0, 0.09, 1.0)  # Table 6, u3
    cruise = load_phase("cruise", "paper").controller.channels
    assert cruise.delta_e.gains.as_tuple() == (0.0001, 0.0000001, 0.00001)  # Table 4, u2


def write_variant(tmp_path, edit):
    data = yaml.safe_load(phase_file("cruise")[0])
    edit(data)
    path = tmp_path / "variant.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_unknown_key_is_named(tmp_path):
    path = write_variant(tmp_path, lambda d: d["controller"]["channels"]["delta_e"].update(kpp=1.0))
    with pytest.raises(PhaseConfigError, match=r"controller\.channels\.delta_e\.kpp"):
        load_phase(path)


def test_missing_key_is_named(tmp_path):
    path = write_variant(tmp_path, lambda d: d["initial_state"].pop("theta"))
    with pytest.raises(PhaseConfigError, match=r"initial_state\.theta"):
        load_phase(path)


def test_gain_outside_its_bounds_is_named(tmp_path):
    path = write_variant(tmp_path, lambda d: d["controller"]["channels"]["delta_t"]["gains"].update(kp=5.0))
    with pytest.raises(PhaseConfigError, match=r"delta_t.*gains\.kp"):
        load_phase(path)


def test_unknown_identifier_and_drive_are_named(tmp_path):
    path = write_variant(tmp_path, lambda d: d["identifiers"]["run"].update(ekf={}))
    with pytest.raises(PhaseConfigError, match=r"identifiers\.run.*ekf"):
        load_phase(path)
    path = write_variant(tmp_path, lambda d: d["identifiers"].update(drive="wnn_sp"))  # not run
    with pytest.raises(PhaseConfigError, match=r"drive"):
        load_phase(path)


def test_controller_step_must_match_the_sim_rate(tmp_path):
    path = write_variant(tmp_path, lambda d: d["controller"].update(dt_s=0.02))
    with pytest.raises(PhaseConfigError, match=r"dt_s"):
        load_phase(path)


def test_identifier_step_must_match_the_sim_rate():
    # the controller follows the new rate, the network's wavelet time would run at half speed
    with pytest.raises(PhaseConfigError, match=r"identifiers\.run\.wnn\.dt_s 0\.01 s is not 1 / sim\.rate_hz"):
        load_phase("cruise", overrides={"sim": {"rate_hz": 200.0}, "controller": {"dt_s": 0.005}})
    cfg = load_phase("cruise", overrides={"sim": {"rate_hz": 200.0}, "controller": {"dt_s": 0.005},
                                          "identifiers": {"run": {"wnn": {"dt_s": 0.005}}}})
    assert cfg.identifiers.run["wnn"].dt_s == 0.005


@pytest.mark.parametrize("edit, key", [
    (lambda d: d["identifiers"]["run"]["wnn"].update(mu_w=float("inf")), r"identifiers\.run.*run\.wnn\.mu_w"),
    (lambda d: d["identifiers"]["run"]["wnn"].update(persistent_signal=float("nan")), r"persistent_signal"),
    (lambda d: d["controller"]["channels"]["delta_t"]["gains"].update(ki=float("nan")), r"delta_t.*gains\.ki"),
    (lambda d: d.update(duration_s=float("nan")), r"duration_s"),
])
def test_nan_and_infinity_are_named(tmp_path, edit, key):
    with pytest.raises(PhaseConfigError, match=key + r".*finite number"):
        load_phase(write_variant(tmp_path, edit))


def test_malformed_yaml_unknown_phase_and_preset(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("phase: cruise\n  oops: [\n")
    with pytest.raises(PhaseConfigError, match="not valid YAML"):
        load_phase(bad)
    with pytest.raises(PhaseConfigError, match="'hover'"):
        load_phase("hover")
    with pytest.raises(PhaseConfigError, match="preset 'fast'"):
        load_phase("cruise", "fast")


def test_overrides_merge_and_resolved_yaml_round_trips(tmp_path):
    cfg = load_phase("cruise", overrides={"duration_s": 2.0, "sim": {"turbulence": "light"}})
    assert cfg.duration_s == 2.0 and cfg.sim.turbulence == "light"
    path = tmp_path / "resolved.yaml"
    path.write_text(cfg.resolved_yaml())
    assert load_phase(path) == cfg


def test_an_override_naming_another_law_or_kind_replaces_the_mapping_instead_of_merging():
    law = {"law": "mit", "learning_rates": {"kp": 1.0, "ki": 0.0, "kd": 0.0}}
    assert deep_merge({"adaptation": law}, {"adaptation": {"law": "none"}}) == {"adaptation": {"law": "none"}}
    same = deep_merge({"adaptation": law}, {"adaptation": {"law": "mit", "learning_rates": {"kp": 2.0}}})
    assert same["adaptation"]["learning_rates"] == {"kp": 2.0, "ki": 0.0, "kd": 0.0}  # same law: merged
    cfg = load_phase("cruise", overrides={"controller": {"channels": {"delta_e": {"adaptation": {"law": "none"}}}}})
    assert cfg.controller.channels.delta_e.adaptation.law == "none"


@pytest.mark.parametrize("preset", ["default", "paper_scheme", "certainty_equivalence"])
def test_the_mission_flies_the_single_phases_channels_under_the_same_preset(preset):
    mission = load_phase("mission", preset).controller
    assert mission.channels == load_phase("takeoff", preset).controller.channels
    assert mission.channel_sets["landing"] == load_phase("landing", preset).controller.channels
    assert mission.channel_sets["fixed_wing"] == load_phase("cruise", preset).controller.channels


def write_mission(tmp_path, edit):
    data = yaml.safe_load(phase_file("mission")[0])
    edit(data["controller"]["channel_sets"])
    path = tmp_path / "mission-variant.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_channels_written_beside_from_phase_merge_over_the_phases():
    path_edit = {"controller": {"channel_sets": {"fixed_wing": {"delta_e": {"gains": {"kp": -4.0}}}}}}
    fixed_wing = load_phase("mission", overrides=path_edit).controller.channel_sets["fixed_wing"]
    cruise = load_phase("cruise").controller.channels
    assert fixed_wing.delta_e.gains.kp == -4.0 and fixed_wing.delta_e.gains.ki == cruise.delta_e.gains.ki
    assert fixed_wing.delta_e.adaptation == cruise.delta_e.adaptation and fixed_wing.delta_t == cruise.delta_t


def test_a_bad_channel_reference_is_named(tmp_path):
    path = write_mission(tmp_path, lambda sets: sets["fixed_wing"].update(from_phase="cruse"))
    with pytest.raises(PhaseConfigError, match=r"controller\.channel_sets\.fixed_wing\.from_phase: phase '.*cruse': neither"):
        load_phase(path)
    path = write_mission(tmp_path, lambda sets: sets["fixed_wing"].update(from_phase="identification"))
    with pytest.raises(PhaseConfigError, match=r"fixed_wing\.from_phase: .*identification\.yaml has no controller\.channels"):
        load_phase(path)
    path = write_mission(tmp_path, lambda sets: sets["fixed_wing"].update(from_phase=3))
    with pytest.raises(PhaseConfigError, match=r"fixed_wing\.from_phase: 3 is not a phase name or file"):
        load_phase(path)


def test_a_channel_reference_to_a_phase_that_itself_refers_is_refused(tmp_path):
    other = tmp_path / "refers.yaml"
    data = yaml.safe_load(phase_file("takeoff")[0])
    data["controller"]["channels"] = {"from_phase": "takeoff"}
    other.write_text(yaml.safe_dump(data))
    assert load_phase(other).controller.channels == load_phase("takeoff").controller.channels
    path = write_mission(tmp_path, lambda sets: sets["landing"].update(from_phase=str(other)))
    with pytest.raises(PhaseConfigError, match=r"landing\.from_phase: .*refers\.yaml has no controller\.channels of its own"):
        load_phase(path)


def test_a_channel_reference_is_relative_to_its_file_and_falls_back_to_the_default_preset(tmp_path, monkeypatch):
    data = yaml.safe_load(phase_file("cruise")[0])
    data["controller"]["channels"]["delta_e"]["gains"]["kp"] = -4.0
    (tmp_path / "stiff-cruise.yaml").write_text(yaml.safe_dump(data))
    mission = yaml.safe_load(phase_file("mission")[0])
    mission["controller"]["channel_sets"]["fixed_wing"] = {"from_phase": "stiff-cruise.yaml"}
    mission["presets"]["mine"] = {"duration_s": 10.0}  # a preset neither phase defines
    (tmp_path / "mission.yaml").write_text(yaml.safe_dump(mission))
    monkeypatch.chdir(tmp_path.parent)  # the reference is found beside the file, not in the working folder
    for preset in ("default", "mine"):
        fixed_wing = load_phase(tmp_path / "mission.yaml", preset).controller.channel_sets["fixed_wing"]
        assert fixed_wing.delta_e.gains.kp == -4.0 and fixed_wing.delta_t == load_phase("cruise").controller.channels.delta_t
    assert load_phase(tmp_path / "mission.yaml", "mine").controller.channels == load_phase("takeoff").controller.channels


def test_a_channel_written_beside_from_phase_with_another_law_replaces_its_adaptation():
    beside = {"controller": {"channel_sets": {"fixed_wing": {"delta_e": {"adaptation": {"law": "none"}}}}}}
    fixed_wing = load_phase("mission", overrides=beside).controller.channel_sets["fixed_wing"]
    assert fixed_wing.delta_e.adaptation.law == "none"
    assert fixed_wing.delta_e.gains == load_phase("cruise").controller.channels.delta_e.gains


def test_a_referenced_phase_that_is_not_one_is_named(tmp_path):
    data = yaml.safe_load(phase_file("takeoff")[0])
    bad_controller = {**data, "controller": [1]}
    (tmp_path / "list-controller.yaml").write_text(yaml.safe_dump(bad_controller))
    path = write_mission(tmp_path, lambda sets: sets["landing"].update(from_phase=str(tmp_path / "list-controller.yaml")))
    with pytest.raises(PhaseConfigError, match=r"landing\.from_phase: .*list-controller\.yaml has no controller\.channels"):
        load_phase(path, "paper_scheme")
    bad_preset = {**data, "presets": {"paper_scheme": None}}
    (tmp_path / "null-preset.yaml").write_text(yaml.safe_dump(bad_preset))
    path = write_mission(tmp_path, lambda sets: sets["landing"].update(from_phase=str(tmp_path / "null-preset.yaml")))
    with pytest.raises(PhaseConfigError, match=r"landing\.from_phase: .*null-preset\.yaml: presets\.paper_scheme must be a mapping"):
        load_phase(path, "paper_scheme")
    with pytest.raises(PhaseConfigError, match=r"null-preset\.yaml: presets\.paper_scheme must be a mapping"):
        load_phase(tmp_path / "null-preset.yaml")
