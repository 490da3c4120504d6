"""runs.csv: one row per run, appended as runs finish.

The columns are fixed before the first run from the resolved configurations (the criteria,
tracked variables and identifiers they name), so rows written before and after a resume line
up. Each row is written by one ``write`` of a whole line to an unbuffered file: a killed
campaign leaves whole rows only (a torn last line, should the file system leave one, is dropped
on ``--resume``). Cells: floats as Python's shortest round-trip repr (``nan``, ``inf``),
booleans ``true`` / ``false``, empty where a run has no such value.
"""
from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Iterable

from tailsitter_bringup.flight.metrics import NO_CRASH, TRACKED
from tailsitter_sim.frames import STATE_NAMES

from .runset import RunSpec

RUNS_FILE = "runs.csv"
SPEC_COLUMNS = ("run_id", "phase", "seed", "turbulence", "sensor_noise", "perturbation", "variant", "config")
RESULT_COLUMNS = ("verdict", "error", "steps", "sim_time_s", "wall_time_s", "host")
VERDICTS = ("success", "failed", "error")
MAX_ERROR_CHARS = 500
WHERE_AND_WHEN = ("wall_time_s", "host")
"""Columns that depend on where and when a run flew, not on its specification."""


class TableMismatch(ValueError):
    """An existing runs.csv does not belong to this campaign (other columns or runs)."""


def columns(configs: Iterable) -> list[str]:
    """Every column for runs of these resolved PhaseConfigs, in a fixed order."""
    criteria: dict[str, None] = {}
    identifiers: dict[str, None] = {}
    tracked = False
    for cfg in configs:
        criteria.update((name, None) for name, _ in cfg.criteria.items())
        identifiers.update((name, None) for name in cfg.identifiers.run)
        tracked = tracked or cfg.controller is not None
    criteria[NO_CRASH] = None  # the criterion metrics.json adds to every phase's own
    out = [*SPEC_COLUMNS, *RESULT_COLUMNS]
    for name in criteria:
        out += [f"criterion.{name}.value", f"criterion.{name}.passed"]
    if tracked:
        out += [f"tracking_rms.{v}" for v in TRACKED]
    out += [f"identification_rms.{who}.{v}" for who in identifiers for v in STATE_NAMES]
    return out


def cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def spec_cells(spec: RunSpec) -> dict[str, str]:
    return {"run_id": spec.run_id, "phase": spec.phase, "seed": cell(spec.seed), "turbulence": spec.turbulence,
            "sensor_noise": cell(spec.sensor_noise), "perturbation": spec.perturbation,
            "variant": spec.variant, "config": spec.config}


def result_row(spec: RunSpec, metrics: dict, host: str, known: Iterable[str]) -> dict[str, str]:
    """The row of a finished run from its metrics.json dict. Raises ValueError if the metrics
    hold a value no column of ``known`` takes (the column set would lose it)."""
    row = {**spec_cells(spec), "verdict": metrics["verdict"], "error": "", "host": host}
    for key in ("steps", "sim_time_s", "wall_time_s"):
        row[key] = cell(metrics[key])
    for c in metrics["criteria"]:
        row[f"criterion.{c['name']}.value"] = cell(float(c["value"]))
        row[f"criterion.{c['name']}.passed"] = cell(bool(c["passed"]))
    for name, value in metrics["tracking_rms"].items():
        row[f"tracking_rms.{name}"] = cell(float(value))
    for who, values in metrics["identification_rms"].items():
        for name, value in values.items():
            row[f"identification_rms.{who}.{name}"] = cell(float(value))
    lost = sorted(set(row) - set(known))
    if lost:
        raise ValueError(f"metrics hold values runs.csv has no column for: {', '.join(lost)}")
    return row


def error_row(spec: RunSpec, message: str, host: str = "") -> dict[str, str]:
    """The row of a run that raised or whose worker died: verdict ``error`` and the message
    (one line, at most MAX_ERROR_CHARS)."""
    text = " ".join(message.split())
    if len(text) > MAX_ERROR_CHARS:
        text = text[: MAX_ERROR_CHARS - 3] + "..."
    return {**spec_cells(spec), "verdict": "error", "error": text, "host": host}


def _line(values: Iterable[str]) -> bytes:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(values)
    return buffer.getvalue().encode()


def specification_rows(rows: Iterable[dict[str, str]]) -> list[dict[str, str]]:
    """Rows without the WHERE_AND_WHEN columns, sorted by run id: what the same campaign must
    reproduce whatever the worker count, order or resumption."""
    return sorted(({k: v for k, v in row.items() if k not in WHERE_AND_WHEN} for row in rows),
                  key=lambda row: row["run_id"])


def _write_all(fd: int, data: bytes) -> None:
    while data:  # a regular file takes it in one write unless the disk is full
        data = data[os.write(fd, data):]


def read_rows(path: Path, expected_columns: list[str]) -> list[dict[str, str]]:
    """The whole rows of an existing runs.csv (a torn last line is cut off the file).
    Raises TableMismatch when its header is not ``expected_columns``."""
    data = path.read_bytes()
    whole = data[: data.rfind(b"\n") + 1]
    if len(whole) != len(data):
        with open(path, "r+b") as f:
            f.truncate(len(whole))
    reader = csv.reader(io.StringIO(whole.decode()))
    header = next(reader, None)
    if header != expected_columns:
        extra = sorted(set(header or []) - set(expected_columns))
        missing = sorted(set(expected_columns) - set(header or []))
        raise TableMismatch(f"{path}: its columns differ from this campaign's "
                            f"(not in this campaign: {extra or 'none'}; missing: {missing or 'none'})")
    return [dict(zip(header, values)) for values in reader]


class RunsTable:
    """runs.csv opened for appending rows (creating it with its header if new)."""

    def __init__(self, path: Path, column_names: list[str]) -> None:
        self.path = Path(path)
        self.columns = list(column_names)
        new = not self.path.exists()
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        if new:
            _write_all(self._fd, _line(self.columns))

    def append(self, row: dict[str, str]) -> None:
        """Write one row as one whole line (unknown keys are an error)."""
        unknown = set(row) - set(self.columns)
        if unknown:
            raise ValueError(f"row has no column for {sorted(unknown)}")
        _write_all(self._fd, _line(row.get(name, "") for name in self.columns))

    def close(self) -> None:
        os.close(self._fd)

    def __enter__(self) -> "RunsTable":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
