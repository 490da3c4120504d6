"""Guidance composed by data: every kind of the schema's discriminated union has its class."""
import typing

import pytest

from tailsitter_awpid.config import Guidance, ModeGuidance
from tailsitter_awpid.guidance import GUIDANCE, LandingHover, TakeoffHover, TECSCruise, make_guidance
from tailsitter_bringup.flight.config import load_phase


def _kinds(annotated) -> set[str]:
    union = typing.get_args(typing.get_args(annotated)[0])  # Annotated[Union[...], discriminator]
    return {typing.get_args(model.model_fields["kind"].annotation)[0] for model in union}


def test_every_guidance_kind_of_the_schema_has_a_class_and_no_other():
    assert _kinds(ModeGuidance) == set(GUIDANCE)
    assert _kinds(Guidance) == set(GUIDANCE) | {"mission"}  # the mission: modes, each a ModeGuidance


@pytest.mark.parametrize("phase, cls", [("takeoff", TakeoffHover), ("landing", LandingHover),
                                        ("cruise", TECSCruise)])
def test_a_phase_gets_the_class_of_its_kind(phase, cls):
    cfg = load_phase(phase).controller
    assert type(make_guidance(cfg.guidance, cfg.gravity_mps2, cfg.dt_s)) is cls
