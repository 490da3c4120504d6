"""Open-loop identification flight: ``python -m tailsitter_bringup.flight.identify [--seed N] [--duration S]``.

Flies the vehicle open loop from wings-level cruise trim with the seeded excitation on all
four inputs as a :class:`~tailsitter_bringup.flight.flight.Flight` of an identification
phase (its open-loop command source), every configured identifier running online in the step
order of docs/architecture.md:

    y(k) = state12(sim.measured_x13()) -> identifier.update(u(k-1), y(k)) for each identifier
    -> u(k) = excitation_command(t_k) -> sim.step(u(k))

Prints the per-state RMS of
y - y_hat after the warm-up, with the paper's Table 7 "Figure 8" row beside it.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError, field_validator, model_validator
from tailsitter_sim import Plant
from tailsitter_sim.frames import INPUT_NAMES, STATE_NAMES, state12_from_x13
from tailsitter_sim.simulator import SimConfig
from tailsitter_sim.trim import trim_level
from tailsitter_sim.validation import error_lines
from tailsitter_wnn_id.config import _Strict
from tailsitter_wnn_id.evaluation import IdentificationLog, format_table
from tailsitter_wnn_id.excitation import ExcitationConfig
from tailsitter_wnn_id.factory import check_update_periods, identifier_configs

from .config import PhaseConfig
from .flight import Flight, Hook, Step

DEFAULT_CONFIG = Path(__file__).with_name("identification.yaml")


class IdentificationRun(_Strict):
    """The identification flight (``identification.yaml``)."""

    vehicle: str = Field("vbat", description="shipped vehicle name or YAML path")
    airspeed_mps: float = Field(7.2, gt=0.0, description="m/s, cruise trim airspeed")
    altitude_m: float = Field(30.0, gt=0.0, description="m, h = -pd at the start")
    duration_s: float = Field(12.0, gt=0.0, description="s, flight time")
    warmup_s: float = Field(2.0, ge=0.0, description="s, samples before this are left out of the RMS")
    sim: SimConfig = Field(SimConfig(), description="tailsitter_sim's sim section: rate (the identifiers' rate too), noise, wind")
    excitation: ExcitationConfig = ExcitationConfig()
    identifiers: dict[str, Any] = Field(default_factory=lambda: {"wnn": {}, "wnn_sp": {}, "rls": {}},
                                        description="name -> its config (CONFIG_MODELS[name])")

    @field_validator("identifiers")
    @classmethod
    def _known_and_valid(cls, value: dict[str, Any]) -> dict[str, Any]:
        return identifier_configs(value)

    @model_validator(mode="after")
    def _consistent(self) -> "IdentificationRun":
        if self.duration_s <= self.warmup_s:
            raise ValueError(f"duration_s {self.duration_s} s must exceed warmup_s {self.warmup_s} s")
        check_update_periods(self.identifiers, self.sim.rate_hz)
        return self


def load_run(path: Path | str = DEFAULT_CONFIG) -> IdentificationRun:
    """Read and validate an identification YAML; ValueError naming the file and the bad key."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
        return IdentificationRun.model_validate(data)
    except (OSError, yaml.YAMLError, ValidationError, ValueError) as err:
        raise ValueError(f"{path}: {err}") from None


def identification_phase(run: IdentificationRun) -> PhaseConfig:
    """The run as an identification phase: from the level trim at ``airspeed_mps`` and
    ``altitude_m`` (its state and command), open loop, every identifier of the run."""
    trim = trim_level(Plant(run.vehicle), run.airspeed_mps, pd=-run.altitude_m)
    return PhaseConfig.model_validate({
        "phase": "identification", "description": "open-loop identification flight", "vehicle": run.vehicle,
        "sim": run.sim, "initial_state": dict(zip(STATE_NAMES, state12_from_x13(trim.x13).tolist())),
        "initial_command": dict(zip(INPUT_NAMES, trim.delta.tolist())),
        "identifiers": {"drive": next(iter(run.identifiers)), "run": run.identifiers},
        "excitation": run.excitation, "duration_s": run.duration_s,
        "criteria": {"identification_warmup_s": run.warmup_s}, "deviations": []})


class _Logger(Hook):
    """Appends y(k) and every identifier's output of each step to an IdentificationLog."""

    def __init__(self, log: IdentificationLog) -> None:
        self.log = log

    def after_step(self, flight: Flight, step: Step) -> None:
        self.log.append(step.t, state12_from_x13(step.x_meas), step.identifiers)


def fly_identification(run: IdentificationRun, seed: int = 0):
    """Fly the run; return (IdentificationLog, {name: identifier}) for evaluation."""
    log = IdentificationLog(run.identifiers)
    flight = Flight(identification_phase(run), seed, (_Logger(log),))
    while not flight.done:
        flight.step()
    return log, flight.identifiers.identifiers


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tailsitter_bringup.flight.identify", description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=0, help="seed of the excitation and the network initialisation")
    parser.add_argument("--duration", type=float, help="s, flight time (default: from the config)")
    parser.add_argument("--config", default=str(DEFAULT_CONFIG), help="identification YAML")
    parser.add_argument("--json", help="also write {identification_rms: ...} to this file")
    args = parser.parse_args(argv)
    try:
        run = load_run(args.config)
        if args.duration is not None:
            run = IdentificationRun.model_validate({**run.model_dump(), "duration_s": args.duration})
    except ValidationError as err:  # the --duration override: name each bad key, no URL
        print("error: " + "; ".join(error_lines(err)), file=sys.stderr)
        return 2
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    log, identifiers = fly_identification(run, args.seed)
    rms = log.rms(run.warmup_s)
    print(f"{run.vehicle} open loop from {run.airspeed_mps} m/s cruise trim, {run.excitation.kind} excitation, "
          f"seed {args.seed}, {run.duration_s} s at {run.sim.rate_hz} Hz; RMS of y - y_hat for t >= {run.warmup_s} s "
          f"(m, m/s, rad/s, rad)")
    print(format_table(rms, {"(y - y(0), context)": log.hold_rms(run.warmup_s)}))
    for name, ident in identifiers.items():
        print(f"{name}: {ident.counters}")
    if args.json:
        Path(args.json).write_text(json.dumps({"identification_rms": rms}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
