"""The in-process runner: one :class:`~tailsitter_bringup.flight.flight.Flight` flown to the
end with a :class:`~tailsitter_bringup.flight.flight.Recorder`, no ROS; its metrics are the
run's metrics.json (backend "inprocess"). Everything is seeded from one ``seed``.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass

from .config import PhaseConfig
from .flight import Flight, Hook, Recorder
from .parameters import ParameterSchedule
from .metrics import FlightRecord, compute_metrics


@dataclass
class RunResult:
    """A finished run: the per-step record, its metrics (metrics.json content) and config;
    ``interrupted`` when Ctrl-C ended it early (the record and metrics cover the steps flown)."""

    config: PhaseConfig
    record: FlightRecord
    metrics: dict
    interrupted: bool = False


class Interrupted(Exception):
    """:func:`fly` was stopped; ``record`` holds the steps flown until then (None: none)."""

    def __init__(self, record: FlightRecord | None) -> None:
        super().__init__("interrupted")
        self.record = record


def fly(cfg: PhaseConfig, seed: int, stop: threading.Event | None = None,
        hooks: tuple[Hook, ...] = ()) -> FlightRecord:
    """Run the phase for duration_s (stops early after a crash); return the per-step record.
    ``hooks`` act at the step boundaries (after the runner's own recorder). ``stop`` set (the
    CLI sets it on Ctrl-C) ends the flight before the next step and raises
    :class:`Interrupted` with the record of the steps flown. A flag, not KeyboardInterrupt:
    raised inside a compiled numba call, that one comes out as a SystemError."""
    recorder = Recorder()
    flight = Flight(cfg, seed, (ParameterSchedule(cfg.parameter_schedule, cfg.sim.rate_hz), recorder, *hooks))
    while not flight.done:
        if stop is not None and stop.is_set():
            raise Interrupted(recorder.record(flight) if flight.k else None)
        flight.step()
    return recorder.record(flight)


def run_inprocess(cfg: PhaseConfig, seed: int = 0,
                  stop: threading.Event | None = None) -> RunResult:
    """Fly the phase in process and compute its metrics (backend "inprocess"); once ``stop``
    is set, those of the steps flown (``interrupted``), or KeyboardInterrupt if none was."""
    start = time.perf_counter()
    try:
        record, interrupted = fly(cfg, seed, stop), False
    except Interrupted as exc:
        if exc.record is None:
            raise KeyboardInterrupt from None
        record, interrupted = exc.record, True
    wall = time.perf_counter() - start
    metrics = compute_metrics(record, cfg.criteria, cfg.phase, "inprocess", seed, wall)
    return RunResult(cfg, record, metrics, interrupted)
