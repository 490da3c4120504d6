"""The paper-style report of one run, from its run folder alone (no re-run).

    python -m tailsitter_bringup.analysis.report RUN_DIR [--out DIR] [--no-progress]

Reads the bag (``bagread``), recomputes verdict, criteria and RMS tables from it with
``metrics.compute_metrics`` (the pure function the runs use to write ``metrics.json``) and the
criteria of the run's resolved configuration, writes the figures (``figures``) and a
``report.md`` with the verdict, the criteria table, the RMS tables beside the paper's Table 7,
the events and the figures. When the folder has a ``metrics.json`` the report compares every
RMS value with it and says which differ.

Exit codes: 0 report written, 2 bad input (missing or corrupt bag, missing or invalid
resolved configuration or metrics.json), with a message naming it.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from pydantic import ValidationError

from tailsitter_bringup.analysis.bagread import NS_PER_S, BagError, RunData, answered_stamps, flight_record, read_run
from tailsitter_bringup.flight.config import CriteriaConfig
from tailsitter_bringup.analysis.figures import UNITS, Figure, Limits, all_figures
from tailsitter_bringup.flight.metrics import METRICS_FILE, PAPER_TABLE7, compute_metrics
from tailsitter_sim import Plant, VehicleConfigError
from tailsitter_sim.frames import INPUT_NAMES, STATE_NAMES

REPORT_FILE = "report.md"
#: Two RMS values agree when they differ by less than this, relative (float round-off only).
RMS_RTOL = 1e-9


# The paper's Table 7 ("RMS Error for Figures 8, 9, 15, and 16", values in metrics.PAPER_TABLE7):
# Figure 8 is the online identification of the attitude (compared with identification_rms),
# 9 the take-off position, 15 the cruise attitude, 16 the landing position (tracking_rms).
PAPER_FIGURE = {"identification": 8, "takeoff": 9, "cruise": 15, "landing": 16}
PAPER_VARIABLE = {"phi": "Roll", "theta": "Pitch", "psi": "Yaw", "pn": "X", "pe": "Y", "pd": "Z"}


def paper_rms(phase: str, table: str, key: str) -> str:
    """The Table 7 entry a run value compares with, as "0.050 (Fig. 15 Roll)", or "-"."""
    value = PAPER_TABLE7.get(phase, {}).get(key)
    if value is None or (table == "identification_rms") != (phase == "identification"):
        return "-"
    return f"{value:.3f} (Fig. {PAPER_FIGURE[phase]} {PAPER_VARIABLE[key]})"


class ReportError(Exception):
    """The run folder lacks something the report needs; the message names it."""


@dataclass(frozen=True)
class Report:
    """A written report: its markdown file, the figures, the metrics recomputed from the bag,
    the run's own metrics.json (None if absent) and the RMS entries that differ from it."""

    path: Path
    figures: list[Figure]
    metrics: dict
    recorded: dict | None
    mismatches: list[str]


def resolved_config_path(run_dir: Path) -> Path:
    """The run's resolved configuration: the one YAML file in the folder beside metadata.yaml."""
    candidates = sorted(p for p in run_dir.glob("*.yaml") if p.name != "metadata.yaml")
    if len(candidates) != 1:
        found = ", ".join(p.name for p in candidates) or "none"
        raise ReportError(f"{run_dir}: expected one resolved configuration *.yaml beside "
                          f"metadata.yaml, found {found}")
    return candidates[0]


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_rms_table(table, path: Path, key: str) -> None:
    """An RMS table of metrics.json maps names to numbers or null (NaN); ReportError otherwise."""
    if not isinstance(table, dict):
        raise ReportError(f"{path}: {key} must be an object of RMS values, got {table!r}")
    for name, value in table.items():
        if value is not None and not _is_number(value):
            raise ReportError(f"{path}: {key}.{name} must be a number or null, got {value!r}")


def load_recorded_metrics(run_dir: Path) -> dict | None:
    """The run's metrics.json (None if absent); ReportError naming the file and the key when it
    is not JSON or its RMS tables are not objects of numbers."""
    path = run_dir / METRICS_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except ValueError as exc:
        raise ReportError(f"{path}: not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ReportError(f"{path}: the top level must be an object")
    if data.get("tracking_rms") is not None:
        _check_rms_table(data["tracking_rms"], path, "tracking_rms")
    identification = data.get("identification_rms")
    if identification is not None:
        if not isinstance(identification, dict):
            raise ReportError(f"{path}: identification_rms must be an object of RMS tables, "
                              f"got {identification!r}")
        for name, table in identification.items():
            _check_rms_table(table, path, f"identification_rms.{name}")
    return data


@dataclass(frozen=True)
class RunConfig:
    """What the report needs of a run's resolved configuration: the phase, its criteria, the
    identifier that drove the controller (the one on ``wnn/estimate``), the vehicle, the
    controller's actuator bounds per input (None without a controller) and a route's
    waypoints (NED north, east in m; None without a route)."""

    phase: str
    criteria: CriteriaConfig
    drive: str
    vehicle: str
    controller_limits: dict[str, tuple[float, float]] | None
    waypoints: list[tuple[float, float]] | None = None


def _route_waypoints(data: dict, path: Path) -> list[tuple[float, float]] | None:
    """The route of a mission (controller.guidance.fixed_wing.guidance) or of a route phase."""
    guidance = (data.get("controller") or {}).get("guidance") or {}
    if guidance.get("kind") == "mission":
        guidance = _key(data, "controller.guidance.fixed_wing.guidance", path)
    if guidance.get("kind") != "route":
        return None
    points = guidance.get("waypoints")
    if not (isinstance(points, list) and all(isinstance(w, dict) and _is_number(w.get("pn")) and _is_number(w.get("pe"))
                                             for w in points)):
        raise ReportError(f"{path}: the route's waypoints must be a list of {{pn, pe}} (m), got {points!r}")
    return [(float(w["pn"]), float(w["pe"])) for w in points]


def _key(data: dict, dotted: str, source: Path):
    value = data
    for part in dotted.split("."):
        if not isinstance(value, dict) or part not in value:
            raise ReportError(f"{source}: missing key {dotted}")
        value = value[part]
    return value


def load_run_config(path: Path) -> RunConfig:
    """Read only those keys of the resolved configuration (criteria validated with the phase
    schema's CriteriaConfig), so that a recording stays readable when other sections of the
    schema change after it was made. ReportError names a bad or missing key."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ReportError(f"{path}: cannot read the resolved configuration: {exc}") from None
    if not isinstance(data, dict):
        raise ReportError(f"{path}: the top level must be a mapping")
    try:
        criteria = CriteriaConfig.model_validate(_key(data, "criteria", path))
    except ValidationError as exc:
        raise ReportError(f"{path}: criteria: {exc}") from None
    limits = None
    if data.get("controller") is not None:
        limits = {}
        for name in INPUT_NAMES:
            bounds = _key(data, f"controller.channels.{name}.limits", path)
            if not (isinstance(bounds, list) and len(bounds) == 2 and all(map(_is_number, bounds))):
                raise ReportError(f"{path}: controller.channels.{name}.limits must be two numbers "
                                  f"[lower, upper], got {bounds!r}")
            limits[name] = (float(bounds[0]), float(bounds[1]))
    return RunConfig(phase=str(_key(data, "phase", path)), criteria=criteria,
                     drive=str(_key(data, "identifiers.drive", path)),
                     vehicle=str(_key(data, "vehicle", path)), controller_limits=limits,
                     waypoints=_route_waypoints(data, path))


def actuator_limits(config: RunConfig) -> Limits:
    """The vehicle's actuator bounds (surfaces +-max in rad, throttle 0..1) and, with a
    controller, its channel bounds; ReportError naming a vehicle that cannot be loaded."""
    try:
        plant = Plant(config.vehicle)
    except (VehicleConfigError, OSError) as exc:
        raise ReportError(f"vehicle {config.vehicle!r} of the resolved configuration: {exc}") from None
    limits: Limits = {"vehicle": {name: (float(lo), float(hi)) for name, lo, hi
                                  in zip(INPUT_NAMES, plant.delta_min, plant.delta_max)}}
    if config.controller_limits is not None:
        limits["controller"] = config.controller_limits
    return limits


def _same_rms(a: float | None, b: float | None) -> bool:
    """Equal up to round-off; NaN and null (metrics.json's NaN) count as equal to each other."""
    a_missing, b_missing = (v is None or not math.isfinite(v) for v in (a, b))
    if a_missing or b_missing:
        return a_missing == b_missing
    return math.isclose(a, b, rel_tol=RMS_RTOL, abs_tol=1e-15)


def rms_mismatches(computed: dict, recorded: dict) -> list[str]:
    """``table.key`` of every RMS in ``recorded`` whose recomputed value differs or is missing
    (identifiers the bag does not carry are skipped: only the recorded one can be recomputed)."""
    pairs = [("tracking_rms", computed.get("tracking_rms") or {}, recorded.get("tracking_rms") or {})]
    for name, values in (computed.get("identification_rms") or {}).items():
        pairs.append((f"identification_rms.{name}", values,
                      (recorded.get("identification_rms") or {}).get(name) or {}))
    return [f"{table}.{key}" for table, ours, theirs in pairs for key, value in theirs.items()
            if key not in ours or not _same_rms(ours[key], value)]


def _fmt(value, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "**no**"
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


def _table(header: Sequence[str], rows: Sequence[Sequence]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(c) for c in row) + " |" for row in rows]
    return lines + [""]


def _events_table(run: RunData) -> list[str]:
    """One row per event kind, in order of first occurrence: count, first and last time and
    the first message (a kind can occur at every step, e.g. an identifier guard)."""
    kinds: dict[str, list] = {}
    for e in run.events:
        kinds.setdefault(e.kind, []).append(e)
    return _table(["kind", "count", "first t [s]", "last t [s]", "first message"],
                  [(kind, len(es), es[0].t, es[-1].t, f"`{es[0].text}`") for kind, es in kinds.items()])


def render_markdown(run: RunData, metrics: dict, recorded: dict | None, mismatches: list[str],
                    figures: list[Figure], out_dir: Path, lost: np.ndarray) -> str:
    """report.md; ``lost``: times (s) of recorded states before the last without the command
    (or reference, estimate) answering them, i.e. steps the recording lost."""
    phase = metrics["phase"]
    source = recorded or metrics
    lines = [f"# Run report: {phase}", "",
             f"Recording `{run.source}` ({sum(run.message_counts.values())} messages on "
             f"{len(run.message_counts)} topics); backend `{source.get('backend', '-')}`, seed "
             f"{source.get('seed', '-')}, {metrics['steps']} steps, {_fmt(metrics['sim_time_s'])} s "
             f"sim time, {_fmt(source.get('wall_time_s'))} s wall time.", "",
             f"**Verdict: {metrics['verdict']}** (recomputed from the recording)."]
    if recorded is not None and recorded.get("verdict") != metrics["verdict"]:
        lines.append(f"The run's {METRICS_FILE} says **{recorded.get('verdict')}**.")
    if len(lost):
        lines += ["", f"**Incomplete recording:** {len(lost)} recorded states have no recorded "
                  f"answer (first at t = {lost[0]:g} s, last at t = {lost[-1]:g} s); the report "
                  f"leaves those steps out and uses the other {metrics['steps']}."]
    if recorded is not None and recorded.get("steps") != metrics["steps"]:
        lines += ["", f"The run's {METRICS_FILE} covers {recorded.get('steps')} steps, the "
                  f"recording {metrics['steps']}: its values differ."]
    lines += ["", "## Criteria", ""]
    lines += _table(["criterion", "value", "threshold", "unit", "passed"],
                    [(c["name"], c["value"], c["threshold"], c["unit"], c["passed"])
                     for c in metrics["criteria"]])
    lines += ["## RMS errors beside the paper's Table 7", ""]
    if recorded is None:
        lines += [f"No {METRICS_FILE} in the run folder: nothing to compare with.", ""]
    elif mismatches:
        lines += [f"**Differs from {METRICS_FILE}:** {', '.join(mismatches)}.", ""]
    else:
        lines += [f"Every RMS value recomputed from the bag equals the run's {METRICS_FILE} "
                  f"(relative tolerance {RMS_RTOL:g}).", ""]
    tracking = metrics.get("tracking_rms") or {}
    if tracking:
        lines += ["Tracking, reference minus output (attitude: body-axis quaternion error):", ""]
        rows = []
        for key, value in tracking.items():
            rows.append((key, UNITS.get(key, "-"), value, paper_rms(phase, "tracking_rms", key)))
        lines += _table(["variable", "unit", "this run", "paper Table 7"], rows)
    identification = metrics.get("identification_rms") or {}
    others = {k: v for k, v in ((recorded or {}).get("identification_rms") or {}).items()
              if k not in identification}
    if identification or others:
        names = [*identification, *others]
        lines += ["Identification, y - y_hat per output after the warm-up"
                  + (f" ({', '.join(others)}: from {METRICS_FILE}, not recorded in the bag)" if others else "")
                  + ":", ""]
        rows = []
        for key in STATE_NAMES:
            rows.append((key, UNITS[key], *[{**identification, **others}[n].get(key) for n in names],
                         paper_rms(phase, "identification_rms", key)))
        lines += _table(["output", "unit", *names, "paper Table 7"], rows)
    lines += ["Paper Table 7 values were digitised by the paper's authors from their plots (no "
              "units given; read as m and rad). Only the rows with an entry compare like with "
              "like for this phase.", "", "## Events", ""]
    lines += _events_table(run) if run.events else ["No events recorded.", ""]
    lines += ["## Figures", ""]
    for fig in figures:
        lines += [f"![{fig.caption}]({fig.path.relative_to(out_dir).as_posix()})", "", f"*{fig.caption}.*", ""]
    return "\n".join(lines)


def make_report(run_dir: str | Path, out_dir: str | Path | None = None,
                progress: bool | None = None) -> Report:
    """Write ``report.md`` and the figures for ``run_dir`` into ``out_dir`` (default: the run
    folder's ``report/``). Raises BagError / ReportError naming the bad input."""
    run_dir = Path(run_dir)
    out = Path(out_dir) if out_dir is not None else run_dir / "report"
    run = read_run(run_dir, progress=progress)
    config = load_run_config(resolved_config_path(run_dir))
    recorded = load_recorded_metrics(run_dir)
    rec = flight_record(run, identifier=config.drive)
    lost = np.setdiff1d(run.state.t_ns[:-1], answered_stamps(run)) / NS_PER_S
    metrics = compute_metrics(rec, config.criteria, config.phase,
                              backend=(recorded or {}).get("backend", "unknown"),
                              seed=(recorded or {}).get("seed"),
                              wall_time_s=(recorded or {}).get("wall_time_s", float("nan")))
    mismatches = rms_mismatches(metrics, recorded) if recorded is not None else []
    figures = all_figures(run, out, actuator_limits(config), config.waypoints)
    path = out / REPORT_FILE
    path.write_text(render_markdown(run, metrics, recorded, mismatches, figures, out, lost) + "\n")
    return Report(path, figures, metrics, recorded, mismatches)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tailsitter_bringup.analysis.report",
                                     description="Figures and report.md of a recorded run.")
    parser.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="run folder (bag + config)")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="output folder (default RUN_DIR/report)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    try:
        report = make_report(args.run_dir, args.out, progress=False if args.no_progress else None)
    except (BagError, ReportError) as exc:
        print(f"report: {exc}", file=sys.stderr)
        return 2
    print(f"report: wrote {report.path} ({len(report.figures)} figures); verdict "
          f"{report.metrics['verdict']}" + (f"; differs from {METRICS_FILE}: {', '.join(report.mismatches)}"
                                            if report.mismatches else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
