"""A campaign from file to summary: check (the file, each key alone, the output folder; before
Ray starts), plan (resolve every run; once Ray is up, while its workers import the flight
code), write the inputs, fly the missing runs on the running Ray, summarise.

The output folder::

    campaign.yaml            the campaign file as given
    configs/<digest>.yaml    each distinct resolved phase configuration (runs.csv's ``config``)
    runs.csv                 one row per run, appended as runs finish (table.py)
    summary.md               statistics (summary.py)
    figures/*.png            figures (figures.py)
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from tqdm import tqdm

from . import engine
from .figures import write_figures
from .runset import RunSet, RunSpec, check_keys, resolve
from .schema import Campaign, CampaignFileError, load_campaign
from .summary import load_runs, ordered, success_markdown, write_summary
from .table import RUNS_FILE, RunsTable, TableMismatch, columns, read_rows

CAMPAIGN_COPY = "campaign.yaml"
CONFIGS_DIR = "configs"


@dataclass
class Plan:
    """A validated campaign, its run set and columns, and what its output folder holds."""

    campaign: Campaign
    campaign_text: str
    runset: RunSet
    columns: list[str]
    out_dir: Path
    done: dict[str, str] = field(default_factory=dict)  # run_id -> verdict of rows already in runs.csv

    @property
    def todo(self) -> list[RunSpec]:
        return [spec for spec in self.runset.runs if spec.run_id not in self.done]


def check(campaign_file: Path, out_dir: Path, resume: bool) -> Campaign:
    """What can be checked before Ray starts: the campaign file, each of its keys on its own
    (runset.check_keys) and, without ``resume``, that ``out_dir`` is new or empty. Raises
    CampaignFileError naming the bad key or folder; nothing is written."""
    campaign_file = Path(campaign_file)
    campaign = load_campaign(campaign_file)
    try:
        check_keys(campaign)
    except CampaignFileError as err:
        raise CampaignFileError(f"{campaign_file}: {err}") from None
    out_dir = Path(out_dir)
    if not resume and out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise CampaignFileError(f"--out {out_dir} exists and is not an empty folder "
                                "(--resume continues a campaign there)")
    return campaign


def plan(campaign_file: Path, out_dir: Path, resume: bool, checked: Campaign | None = None) -> Plan:
    """Validate the campaign and resolve every run's configuration; check ``out_dir`` (new or
    empty, or with ``resume`` a runs.csv of this campaign). ``checked``: what :func:`check`
    returned for these arguments, whose checks are then not repeated. Raises CampaignFileError
    naming the bad key or folder; nothing is written."""
    campaign_file = Path(campaign_file)
    campaign = checked or check(campaign_file, out_dir, resume)
    try:
        runset = resolve(campaign, checked=True)
    except CampaignFileError as err:
        raise CampaignFileError(f"{campaign_file}: {err}") from None
    table_columns = columns(runset.configs.values())
    result = Plan(campaign, campaign_file.read_text(), runset, table_columns, Path(out_dir))
    if resume:
        runs_csv = result.out_dir / RUNS_FILE
        if not runs_csv.is_file():
            raise CampaignFileError(f"--resume: {runs_csv} does not exist")
        try:
            rows = read_rows(runs_csv, table_columns)
        except TableMismatch as err:
            raise CampaignFileError(f"--resume: {err}; use a new --out") from None
        known = {spec.run_id for spec in runset.runs}
        stray = [row["run_id"] for row in rows if row["run_id"] not in known]
        if stray:
            raise CampaignFileError(
                f"--resume: {len(stray)} rows of {runs_csv} are not runs of this campaign (e.g. {stray[0]}: other "
                "axes, or a changed phase file, perturbation, variant or code); use a new --out")
        result.done = {row["run_id"]: row["verdict"] for row in rows}
    return result


def write_inputs(p: Plan) -> None:
    """The campaign file and every resolved configuration into the output folder."""
    configs = p.out_dir / CONFIGS_DIR
    configs.mkdir(parents=True, exist_ok=True)
    (p.out_dir / CAMPAIGN_COPY).write_text(p.campaign_text)
    for key, cfg in p.runset.configs.items():
        (configs / f"{key}.yaml").write_text(cfg.resolved_yaml())


def fly(p: Plan, cpus: int, progress: bool = True,
        observe: Callable[[dict[str, str]], None] | None = None) -> None:
    """Fly the runs not yet in runs.csv on the running Ray, appending each row as it
    finishes; a progress bar (done/total, failures so far, ETA) on stderr. ``observe`` is
    called with each row once it is written (campaign_bench times the rows with it). Ctrl-C
    (KeyboardInterrupt) propagates after the rows finished so far are written."""
    failures = sum(verdict != "success" for verdict in p.done.values())
    with RunsTable(p.out_dir / RUNS_FILE, p.columns) as table, \
            tqdm(total=len(p.runset.runs), initial=len(p.done), unit="run", desc=p.campaign.name,
                 disable=not progress, file=sys.stderr, dynamic_ncols=True) as bar:
        bar.set_postfix_str(f"failures {failures}")

        def on_row(row: dict[str, str]) -> None:
            nonlocal failures
            table.append(row)
            p.done[row["run_id"]] = row["verdict"]
            failures += row["verdict"] != "success"
            bar.set_postfix_str(f"failures {failures}", refresh=False)
            bar.update(1)
            if observe is not None:
                observe(row)

        engine.run_all(p.todo, p.runset.configs, p.columns, cpus, on_row)


def summarise(p: Plan) -> str:
    """summary.md and the figures from runs.csv; the success-rate table (markdown)."""
    df = ordered(load_runs(p.out_dir / RUNS_FILE), p.campaign)  # groups in the campaign file's order
    write_summary(p.out_dir, df, p.campaign, len(p.runset.runs))
    if len(df):
        write_figures(p.out_dir, df, p.runset.configs.values())
    return success_markdown(df)


def run_campaign(campaign_file: Path, out_dir: Path, resume: bool = False, cpus: int = 1,
                 progress: bool = False) -> Plan:
    """plan, write_inputs, fly and summarise on the running Ray (tests and the benchmark)."""
    p = plan(campaign_file, out_dir, resume)
    write_inputs(p)
    fly(p, cpus, progress)
    summarise(p)
    return p
