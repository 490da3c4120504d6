"""The run set: the product of a campaign's axes, every run's PhaseConfig resolved in the
driver before any flight, every run identified by its specification alone.

A run's phase overrides are merged in this order: the campaign's ``overrides``, the variant's
``overrides`` (over the variant's ``preset``), the axes (sim.turbulence,
sim.sensor_noise.enabled, the perturbation set), then ``gain_scale``, then ``freeze_adaptation``. The run id is a
hash of the run's axis values and of its resolved configuration (so an edited phase file,
perturbation or variant is a different run), never of where, when or in which order it ran.
"""
from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import asdict, dataclass

from pydantic import ValidationError
from tailsitter_sim.validation import error_lines

from tailsitter_awpid.config import GainTriple, scaled_gains
from tailsitter_awpid.config import frozen_adaptation as frozen_controller

from ..flight.config import PhaseConfigError, deep_merge, load_phase
from .schema import Campaign, CampaignFileError, GainScale, PerturbationSet, Variant


@dataclass(frozen=True)
class RunSpec:
    """One flight of a campaign: its axis values and the digest of its resolved config."""

    phase: str
    seed: int
    turbulence: str
    sensor_noise: bool
    perturbation: str
    variant: str
    config: str  # configs/<config>.yaml in the output folder

    @property
    def run_id(self) -> str:
        return digest(asdict(self), 16)


@dataclass(frozen=True)
class RunSet:
    """The runs (seed-major: an interrupted campaign has covered every group about equally)
    and each distinct resolved configuration by digest."""

    runs: list[RunSpec]
    configs: dict  # digest -> PhaseConfig


def digest(data: object, length: int) -> str:
    """First ``length`` hex digits of the SHA-256 of ``data`` as canonical JSON."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:length]


def config_digest(cfg) -> str:
    return digest(cfg.model_dump(mode="json"), 12)


def frozen_adaptation(cfg):
    """``cfg`` with every channel's gains frozen where they start: each channel's adaptation
    replaced by law ``none`` (tailsitter_awpid.config.frozen_adaptation), validated by the
    phase schema again."""
    return _with_controller(cfg, frozen_controller(cfg.controller))


def axis_overrides(turbulence: str, sensor_noise: bool, perturbation: PerturbationSet) -> dict:
    return deep_merge({"sim": {"turbulence": turbulence, "sensor_noise": {"enabled": sensor_noise}}},
                      perturbation.phase_overrides())


def _with_controller(cfg, controller):
    """``cfg`` with ``controller`` (a ControllerConfig), validated by the phase schema again."""
    return type(cfg).model_validate({**cfg.model_dump(mode="python"), "controller": controller.model_dump(mode="python")})


def _load(phase: str, preset: str, overrides: dict, gain_scale: GainScale, freeze: bool):
    cfg = load_phase(phase, preset, overrides)
    if gain_scale != GainScale():
        if cfg.controller is None:
            raise PhaseConfigError(f"gain_scale: the {cfg.phase} phase has no controller")
        try:
            cfg = _with_controller(cfg, scaled_gains(cfg.controller, GainTriple(**gain_scale.model_dump())))
        except ValidationError as err:
            raise PhaseConfigError(f"gain_scale: {'; '.join(error_lines(err))}") from None
    if freeze:
        if cfg.controller is None:
            raise PhaseConfigError(f"freeze_adaptation: the {cfg.phase} phase has no controller")
        cfg = frozen_adaptation(cfg)
    return cfg


def _resolve_all(jobs: list[tuple[str, tuple]]) -> list:
    """Load every (label, _load arguments) job: their configs, or CampaignFileError listing
    every job's error, each named by its label."""
    configs, errors = [], []
    for label, args in jobs:
        try:
            configs.append(_load(*args))
        except PhaseConfigError as err:
            errors.append(f"{label}: {err}")
    if errors:
        raise CampaignFileError("; ".join(errors))
    return configs


def _job(campaign: Campaign, label: str, phase: str, variant: Variant, turbulence: str, sensor_noise: bool,
         perturbation: PerturbationSet) -> tuple[str, tuple]:
    """(label, _load arguments) of one combination of the campaign's axes."""
    overrides = deep_merge(deep_merge(campaign.overrides, variant.overrides),
                           axis_overrides(turbulence, sensor_noise, perturbation))
    return label, (phase, variant.preset, overrides, variant.gain_scale, variant.freeze_adaptation)


def check_keys(campaign: Campaign) -> None:
    """Resolve each key of the campaign on its own, for every phase: the campaign's overrides,
    each variant, each perturbation set (with the first turbulence level and sensor-noise
    value). Raises CampaignFileError listing every bad key, named. Far fewer configurations than
    the product :func:`resolve` builds, so the command line runs it before Ray starts: a bad
    file exits before Ray is started."""
    default, nominal = Variant(), PerturbationSet()
    t0, n0 = campaign.turbulence[0], campaign.sensor_noise[0]
    phases, variants, perturbations = campaign.phases, campaign.variants, campaign.perturbations
    for jobs in (  # each key alone, so that an error names the key that brought it
            [_job(campaign, f"overrides (phase {ph})", ph, default, t0, n0, nominal) for ph in phases],
            [_job(campaign, f"variants.{name} (phase {ph})", ph, v, t0, n0, nominal)
             for ph in phases for name, v in variants.items()],
            [_job(campaign, f"perturbations.{name} (phase {ph})", ph, default, t0, n0, p)
             for ph in phases for name, p in perturbations.items()]):
        _resolve_all(jobs)


def resolve(campaign: Campaign, checked: bool = False) -> RunSet:
    """Every run of the campaign with its resolved config. Raises CampaignFileError listing
    every bad key, attributed to the campaign key that brought it (the campaign's overrides, a
    variant, a perturbation set, or a combination of them). ``checked``: :func:`check_keys` has
    passed on this campaign already, only the combinations are left to resolve."""
    if not checked:
        check_keys(campaign)
    variants, perturbations = campaign.variants, campaign.perturbations
    combos = list(itertools.product(campaign.phases, variants, perturbations, campaign.turbulence,
                                    campaign.sensor_noise))
    configs = _resolve_all([_job(campaign, f"phase {ph}, variant {v}, perturbation {p}, turbulence {t}, "
                                  f"sensor_noise {n}", ph, variants[v], t, n, perturbations[p])
                             for ph, v, p, t, n in combos])
    by_digest, keyed = {}, []
    for (ph, v, p, t, n), cfg in zip(combos, configs):
        key = config_digest(cfg)
        by_digest.setdefault(key, cfg)
        keyed.append((ph, t, n, p, v, key))
    runs = [RunSpec(ph, seed, t, n, p, v, key) for seed in campaign.seed_list() for ph, t, n, p, v, key in keyed]
    return RunSet(runs, by_digest)
