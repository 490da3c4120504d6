"""The campaign's PNG figures (matplotlib, Agg backend), from the rows of runs.csv.

- ``success_rate.png``: per group (phase, turbulence, sensor noise, perturbation, variant) the
  success rate with its Wilson 95 % interval;
- ``criteria_<phase>.png``: per criterion of the phase, the distribution of its value over
  the flown runs of each variant and turbulence level (box: quartiles, whiskers: 5th-95th
  percentile), non-finite values left out and counted in the label, and its threshold (a
  dashed line, where every configuration of the phase has the same one).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first)
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .summary import criterion_names, success_table  # noqa: E402
from tailsitter_bringup.flight.metrics import NO_CRASH  # noqa: E402

FIGURES_DIR = "figures"
DPI = 120


def _group_label(row) -> str:
    noise = "noise" if row.sensor_noise else "no noise"
    return f"{row.phase} / {row.turbulence} / {noise} / {row.perturbation} / {row.variant}"


def success_rate_figure(df: pd.DataFrame, path: Path) -> Path:
    table = success_table(df)
    fig, ax = plt.subplots(figsize=(8, 1.0 + 0.32 * len(table)))
    y = np.arange(len(table))[::-1]
    rate = table["rate"].to_numpy(float)
    err = np.vstack([rate - table["ci_low"].to_numpy(float), table["ci_high"].to_numpy(float) - rate])
    ax.errorbar(rate, y, xerr=err, fmt="o", capsize=3)
    ax.set_yticks(y, [f"{_group_label(r)} (n={r.flown})" for r in table.itertuples()], fontsize=8)
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("success rate (Wilson 95 % interval)")
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def thresholds(configs) -> dict[tuple[str, str], float]:
    """(phase, criterion) -> threshold (a lower bound for a minimum criterion), where all the
    resolved configs of the phase agree."""
    seen: dict[tuple[str, str], set[float]] = {}
    for cfg in configs:
        for name, spec in cfg.criteria.items():
            seen.setdefault((cfg.phase, name), set()).add(spec.limit)
    return {key: values.pop() for key, values in seen.items() if len(values) == 1}


def criteria_figure(df: pd.DataFrame, phase: str, path: Path, limits: dict[tuple[str, str], float]) -> Path | None:
    flown = df[(df["phase"] == phase) & (df["verdict"] != "error")]
    names = [n for n in criterion_names(flown) if n != NO_CRASH and flown[f"criterion.{n}.value"].notna().any()]
    if not names:
        return None
    groups = list(flown.groupby(["variant", "turbulence"], sort=False))
    fig, axes = plt.subplots(len(names), 1, figsize=(max(5.0, 1.2 * len(groups) + 2), 2.2 * len(names)),
                             squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        data, labels = [], []
        for (variant, turbulence), g in groups:
            values = g[f"criterion.{name}.value"].to_numpy(float)
            finite = values[np.isfinite(values)]
            data.append(finite if len(finite) else [np.nan])
            dropped = len(values) - len(finite)
            labels.append(f"{variant}\n{turbulence}" + (f"\n({dropped} non-finite)" if dropped else ""))
        ax.boxplot(data, whis=(5, 95), showfliers=True)
        if (phase, name) in limits:
            ax.axhline(limits[phase, name], color="tab:red", linestyle="--", linewidth=1, label="threshold")
            ax.legend(fontsize=7, loc="upper left")
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=7)
        ax.set_title(name, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"{phase}: criterion values per variant and turbulence", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def write_figures(out_dir: Path, df: pd.DataFrame, configs) -> list[Path]:
    """Every figure into ``out_dir/figures`` (``configs``: the campaign's resolved
    PhaseConfigs, for the thresholds); their paths."""
    folder = Path(out_dir) / FIGURES_DIR
    folder.mkdir(exist_ok=True)
    paths = [success_rate_figure(df, folder / "success_rate.png")]
    for phase in df["phase"].unique():
        path = criteria_figure(df, phase, folder / f"criteria_{Path(phase).stem}.png", thresholds(configs))
        if path is not None:
            paths.append(path)
    return paths
