"""Campaign files and run sets, without Ray: validation, resolution, run ids, freeze_adaptation, gain_scale."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from tailsitter_bringup.campaign.__main__ import EXIT_USAGE, main
from tailsitter_bringup.campaign.runset import resolve
from tailsitter_bringup.campaign.schema import (Campaign, CampaignFileError, PerturbationSet, load_campaign,
                                                 shipped_campaigns)
from tailsitter_bringup.campaign_bench import free_port

BASE = {"name": "t", "phases": ["cruise"], "seeds": [0, 1], "overrides": {"duration_s": 1.0}}


def write(tmp_path: Path, **keys) -> Path:
    path = tmp_path / "campaign.yaml"
    path.write_text(yaml.safe_dump({**BASE, **keys}))
    return path


@pytest.mark.parametrize("keys, named", [
    ({"turbulance": ["light"]}, "turbulance: Extra inputs are not permitted"),
    ({"turbulence": ["gusty"]}, "turbulence.0: Input should be"),
    ({"seeds": [0, 0]}, "seeds repeated: 0"),
    ({"seeds": {"start": 0}}, "seeds.SeedRange.count: Field required"),
    ({"variants": {"v": {"presets": "paper"}}}, "variants.v.presets: Extra inputs are not permitted"),
    ({"variants": {"v": {"overrides": {"controller": {"channels": {"delta_a": {"gainz": 1}}}}}}},
     "variants.v (phase cruise): phases/cruise.yaml (preset default): controller.channels.delta_a.gainz: Extra"),
    ({"variants": {"v": {"preset": "nope"}}}, "variants.v (phase cruise): phases/cruise.yaml: preset 'nope' not defined"),
    ({"perturbations": {"p": {"actuator_lag": {"delta_q": 0.1}}}},
     "perturbations.p (phase cruise): phases/cruise.yaml (preset default): sim.actuator_lag.delta_q: Extra"),
    ({"perturbations": {"p": {"wind_ned": [1.0, 2.0]}}}, "perturbations.p (phase cruise)"),
    ({"overrides": {"sim": {"turbulence": "light"}}}, "overrides: sets sim.turbulence, which the campaign's axes set"),
    ({"variants": {"v": {"overrides": {"sim": {"sensor_noise": {"enabled": True}}}}}},
     "variants.v.overrides: sets sim.sensor_noise.enabled"),
    ({"phases": ["aerobatics"]}, "overrides (phase aerobatics): phase 'aerobatics': neither one of"),  # no such phase
    ({"variants": {"bad name": {}}}, "variants: name 'bad name' must match"),
    ({"phases": ["identification"], "variants": {"f": {"freeze_adaptation": True}}},
     "variants.f (phase identification): freeze_adaptation: the identification phase has no controller"),
    ({"variants": {"d": {"gain_scale": {"kp": 0.1}}}},
     "variants.d (phase cruise): gain_scale: channels.delta_a: Value error, gains.kp = 0.11000000000000001 lies outside"),
    ({"variants": {"d": {"gain_scale": {"kp": 0.0}}}}, "variants.d.gain_scale.kp: Input should be greater than 0"),
    ({"variants": {"a": {}}, "recovery": {"tuned": "a", "detuned": "a", "adapted": "b"}},
     "recovery.adapted: 'b' is not a variant (a)"),
])
def test_bad_campaign_file_exits_2_naming_the_key_before_any_run(tmp_path, capsys, keys, named):
    out = tmp_path / "out"
    assert main([str(write(tmp_path, **keys)), "--out", str(out)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert named in err, err
    assert not out.exists()  # nothing written, nothing flown (Ray is never started on this path)


def test_out_folder_is_never_overwritten_and_resume_needs_its_table(tmp_path, capsys):
    path = write(tmp_path)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "other").write_text("x")
    assert main([str(path), "--out", str(tmp_path / "out")]) == EXIT_USAGE
    assert "exists and is not an empty folder" in capsys.readouterr().err
    assert main([str(path), "--out", str(tmp_path / "new"), "--resume"]) == EXIT_USAGE
    assert "runs.csv does not exist" in capsys.readouterr().err


def test_workers_and_address_exclude_each_other(tmp_path):
    with pytest.raises(SystemExit) as exc:
        main([str(write(tmp_path)), "--workers", "2", "--address", "auto"])
    assert exc.value.code == EXIT_USAGE


def test_shipped_campaigns_validate_and_resolve():
    assert {"smoke", "robustness", "adaptation", "adaptation_detuned"} <= set(shipped_campaigns())
    from tailsitter_bringup.campaign.schema import campaign_path

    robustness = resolve(load_campaign(campaign_path("robustness")))
    assert len(robustness.runs) == 4 * 100 * 3  # phases x seeds x turbulence
    assert {r.phase for r in robustness.runs} == {"takeoff", "cruise", "landing", "mission"}
    assert all(cfg.sim.sensor_noise.enabled for cfg in robustness.configs.values())
    adaptation = resolve(load_campaign(campaign_path("adaptation")))  # the mission in every variant (issue 12)
    assert {(r.phase, r.variant) for r in adaptation.runs if r.phase == "mission"} == {
        ("mission", v) for v in ("adaptive", "frozen", "certainty_equivalence", "paper_scheme")}
    smoke = resolve(load_campaign(campaign_path("smoke")))
    assert len(smoke.runs) == 2 * 2 * 2 * 2 * 2  # phases x seeds x turbulence x perturbations x variants


def test_run_set_is_the_product_and_ids_depend_on_the_specification_only(tmp_path):
    keys = {"phases": ["takeoff", "cruise"], "seeds": {"start": 3, "count": 2}, "turbulence": ["none", "light"],
            "sensor_noise": [False, True], "perturbations": {"nominal": {}, "lag": {"actuator_lag": {"delta_e": 0.05}}},
            "variants": {"a": {}, "paper": {"preset": "paper"}}}
    first = resolve(load_campaign(write(tmp_path, **keys)))
    again = resolve(load_campaign(write(tmp_path, **keys)))
    assert len(first.runs) == 2 * 2 * 2 * 2 * 2 * 2
    ids = [r.run_id for r in first.runs]
    assert len(set(ids)) == len(ids)
    assert ids == [r.run_id for r in again.runs]
    assert {r.seed for r in first.runs} == {3, 4}
    edited = resolve(load_campaign(write(tmp_path, **{**keys, "perturbations": {
        "nominal": {}, "lag": {"actuator_lag": {"delta_e": 0.06}}}})))
    changed = {r.run_id for r in edited.runs} ^ set(ids)
    assert len(changed) == 2 * 32  # every "lag" run is another run now; the nominal ones are the same


def test_axes_reach_the_resolved_configuration(tmp_path):
    keys = {"turbulence": ["moderate"], "sensor_noise": [True],
            "perturbations": {"lag": {"actuator_lag": {"delta_e": 0.05}}, "wind": {"wind_ned": [1.0, 0.0, 0.0]}}}
    rs = resolve(load_campaign(write(tmp_path, **keys)))
    by_perturbation = {r.perturbation: rs.configs[r.config] for r in rs.runs}
    assert by_perturbation["lag"].sim.actuator_lag.delta_e == 0.05
    assert by_perturbation["wind"].sim.wind_ned == (1.0, 0.0, 0.0)
    for cfg in by_perturbation.values():
        assert cfg.sim.turbulence == "moderate" and cfg.sim.sensor_noise.enabled
        assert cfg.duration_s == 1.0  # the campaign's own overrides


def test_freeze_adaptation_freezes_every_controller_gain_and_keeps_the_identifiers(tmp_path):
    rs = resolve(load_campaign(write(tmp_path, phases=["takeoff", "cruise", "landing"],
                                     variants={"adaptive": {}, "frozen": {"freeze_adaptation": True}})))
    for phase in ("takeoff", "cruise", "landing"):
        cfgs = {r.variant: rs.configs[r.config] for r in rs.runs if r.phase == phase}
        adaptive, frozen = cfgs["adaptive"], cfgs["frozen"]
        for name in ("delta_a", "delta_e", "delta_t", "delta_r"):
            assert getattr(frozen.controller.channels, name).adaptation.law == "none"
        assert any(c.adaptation.law != "none" for c in adaptive.controller.channels.ordered())  # some keep theirs (docs/control.md)
        assert frozen.identifiers == adaptive.identifiers  # the identifiers still learn
        assert frozen.model_dump(exclude={"controller"}) == adaptive.model_dump(exclude={"controller"})


def test_gain_scale_scales_every_starting_gain_and_keeps_bounds_and_laws(tmp_path):
    rs = resolve(load_campaign(write(tmp_path, phases=["takeoff", "cruise", "landing"], variants={
        "tuned": {}, "detuned": {"gain_scale": {"kp": 0.5, "ki": 0.5}},
        "detuned_frozen": {"gain_scale": {"kp": 0.5, "ki": 0.5}, "freeze_adaptation": True}})))
    for phase in ("takeoff", "cruise", "landing"):
        cfgs = {r.variant: rs.configs[r.config] for r in rs.runs if r.phase == phase}
        for tuned, detuned, frozen in zip(*(cfgs[v].controller.channels.ordered()
                                            for v in ("tuned", "detuned", "detuned_frozen"))):
            assert detuned.gains.kp == 0.5 * tuned.gains.kp and detuned.gains.ki == 0.5 * tuned.gains.ki
            assert detuned.gains.kd == tuned.gains.kd
            assert (detuned.gain_min, detuned.gain_max, detuned.adaptation) == (tuned.gain_min, tuned.gain_max,
                                                                                 tuned.adaptation)
            assert frozen.gains == detuned.gains and frozen.adaptation.law == "none"


def test_perturbation_set_becomes_sim_perturbation_faults_and_the_sims_own_keys():
    fault = {"t": 10.0, "kind": "thrust_scale", "value": 0.7}
    assert PerturbationSet().phase_overrides() == {}
    assert PerturbationSet(mass_scale=1.25, faults=[fault], actuator_lag={"delta_e": 0.05}).phase_overrides() == {
        "sim": {"perturbation": {"mass_scale": 1.25}, "faults": [fault], "actuator_lag": {"delta_e": 0.05}}}
    assert PerturbationSet(wind_ned=[0, 1, 0]).phase_overrides() == {"sim": {"wind_ned": [0, 1, 0]}}


def test_campaign_model_rejects_what_a_file_could_get_wrong(tmp_path):
    with pytest.raises(ValueError, match="seeds must be >= 0"):
        Campaign.model_validate({**BASE, "seeds": [-1]})
    path = tmp_path / "broken.yaml"
    path.write_text("name: [unclosed")
    with pytest.raises(CampaignFileError, match="broken.yaml: not valid YAML"):
        load_campaign(path)


def test_an_address_nothing_listens_at_exits_2_at_once(tmp_path, capsys):
    port = free_port()  # closed again: nothing listens there
    out = tmp_path / "out"
    assert main([str(write(tmp_path)), "--address", f"127.0.0.1:{port}", "--out", str(out)]) == EXIT_USAGE
    assert f"cannot join Ray at 127.0.0.1:{port}" in capsys.readouterr().err
    assert not out.exists()
    assert main([str(write(tmp_path)), "--address", "nonsense", "--out", str(out)]) == EXIT_USAGE
    assert "expected HOST:PORT" in capsys.readouterr().err
