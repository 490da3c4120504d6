"""summary.md from runs.csv: success rates with intervals, criteria, misses, paired variants.

Groups are phase x turbulence x sensor noise x perturbation x variant. In each group:

- success rate = successes / flown runs (``error`` rows are counted apart: they flew no
  verdict), with its Wilson score 95 % interval (scipy.stats.binomtest(...).proportion_ci);
- per criterion the median and the 95th percentile (nearest rank, so that it is one of the
  values, also when some are inf) over the flown runs that have a value;
- misses by failed criterion: a crashed run counts as ``crash`` only, any other failed run
  once under each criterion it failed.

Paired comparisons: each variant against the campaign file's first variant, on the same
(phase, seed, turbulence, sensor noise, perturbation): the difference in success rate (mean
of the paired differences of success, 1 or 0) and, per tracked variable, the median paired
difference of the tracking RMS, each with a 95 % percentile-bootstrap interval over the pairs
(scipy.stats.bootstrap, BOOTSTRAP_RESAMPLES resamples, seeded: the same rows give the same
numbers). And per phase that has one (MAIN_TRACKING), the phase's main tracking RMS: over the
pairs where both runs succeeded, the median of the paired ratio variant / reference with its
bootstrap interval (a ratio of 0.75 is a 25 % cut).

Recovery (a campaign with a ``recovery`` key): per phase group, over the seeds where the
three variants all flew, the share of a detuned start's RMS gap that the adaptation wins back,
``(median D - median A) / (median D - median T)`` of the main tracking RMS (and of each of its
variables), D the detuned start frozen, A the detuned start adapting, T the tuned gains
frozen; 1 is the tuned loop regained, 0 nothing won back. Its 95 % interval: percentile
bootstrap over the seeds, resampling the three runs of a seed together (paired).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from .schema import Campaign
from tailsitter_bringup.flight.metrics import NO_CRASH

SUMMARY_FILE = "summary.md"
GROUP = ["phase", "turbulence", "sensor_noise", "perturbation", "variant"]
PAIR = ["phase", "turbulence", "sensor_noise", "perturbation", "seed"]
CONFIDENCE = 0.95
BOOTSTRAP_RESAMPLES = 9999
BOOTSTRAP_SEED = 0


MAIN_TRACKING = {"takeoff": ("theta", "psi"), "landing": ("theta", "psi"), "cruise": ("phi", "theta", "psi")}
"""Per phase, the tracking_rms variables whose root sum of squares is the phase's main tracking
RMS (rad): in hover the tilt error (pitch and the body-z angle, the two axes that tilt the
thrust and so move the vehicle and decide the tilt criteria), in the cruise the whole attitude
error. Why these: docs/campaigns.md (Main tracking RMS)."""


def load_runs(path: Path) -> pd.DataFrame:
    """runs.csv as a DataFrame: labels as strings, seed an int, booleans parsed, numbers as
    floats (an empty cell, as in an error row, is NaN)."""
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    df["seed"] = df["seed"].astype(int)
    for name in df.columns:
        if name.endswith(".passed") or name == "sensor_noise":
            df[name] = df[name].map({"true": True, "false": False})
        elif name.endswith(".value") or name.startswith(("tracking_rms.", "identification_rms.")) \
                or name in ("steps", "sim_time_s", "wall_time_s"):
            df[name] = df[name].replace("", "nan").astype(float)
    return df


def wilson(successes: int, n: int) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (CONFIDENCE), (nan, nan) for n = 0."""
    if n == 0:
        return math.nan, math.nan
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
    return float(ci.low), float(ci.high)


def bootstrap_interval(values: np.ndarray, statistic) -> tuple[float, float]:
    """Percentile-bootstrap CONFIDENCE interval of ``statistic`` over ``values`` (nan, nan
    below two values)."""
    if len(values) < 2:
        return math.nan, math.nan
    ci = stats.bootstrap((values,), statistic, n_resamples=BOOTSTRAP_RESAMPLES, confidence_level=CONFIDENCE,
                         method="percentile", rng=np.random.default_rng(BOOTSTRAP_SEED)).confidence_interval
    return float(ci.low), float(ci.high)


def criterion_names(df: pd.DataFrame) -> list[str]:
    return [c[len("criterion."):-len(".value")] for c in df.columns
            if c.startswith("criterion.") and c.endswith(".value")]


def tracked_names(df: pd.DataFrame) -> list[str]:
    return [c[len("tracking_rms."):] for c in df.columns if c.startswith("tracking_rms.")]


def ordered(df: pd.DataFrame, campaign: Campaign) -> pd.DataFrame:
    """Rows sorted by the campaign file's order of phases, turbulence, ... and seed."""
    orders = {"phase": campaign.phases, "turbulence": campaign.turbulence, "sensor_noise": campaign.sensor_noise,
              "perturbation": list(campaign.perturbations), "variant": list(campaign.variants)}
    keys = {name: df[name].map({v: i for i, v in enumerate(order)}) for name, order in orders.items()}
    return df.assign(**{f"_{k}": v for k, v in keys.items()}).sort_values(
        [*(f"_{k}" for k in GROUP), "seed"]).drop(columns=[f"_{k}" for k in GROUP])


def success_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per group: flown runs, successes, rate, Wilson interval, error rows."""
    rows = []
    for key, g in df.groupby(GROUP, sort=False):
        flown = g[g["verdict"] != "error"]
        n, k = len(flown), int((flown["verdict"] == "success").sum())
        low, high = wilson(k, n)
        rows.append({**dict(zip(GROUP, key)), "flown": n, "success": k, "rate": k / n if n else math.nan,
                     "ci_low": low, "ci_high": high, "errors": len(g) - n})
    return pd.DataFrame(rows)


def miss_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per group with misses: crashes, and per other criterion the failed runs it failed."""
    names = [c for c in criterion_names(df) if c != NO_CRASH]
    rows = []
    for key, g in df.groupby(GROUP, sort=False):
        failed = g[g["verdict"] == "failed"]
        if failed.empty:
            continue
        crashed = failed[f"criterion.{NO_CRASH}.passed"] == False  # noqa: E712  (NaN is not a crash)
        row = {**dict(zip(GROUP, key)), "misses": len(failed), "crash": int(crashed.sum())}
        others = failed[~crashed]
        row.update({name: int((others[f"criterion.{name}.passed"] == False).sum()) for name in names})  # noqa: E712
        rows.append(row)
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    unused = [name for name in names if table[name].sum() == 0]
    return table.drop(columns=unused)


def criterion_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per group and criterion: runs with a value, median, p95 (nearest rank)."""
    rows = []
    flown = df[df["verdict"] != "error"]
    for key, g in flown.groupby(GROUP, sort=False):
        for name in criterion_names(df):
            if name == NO_CRASH:
                continue
            values = g[f"criterion.{name}.value"].dropna().to_numpy()
            if len(values) == 0:
                continue
            rows.append({**dict(zip(GROUP, key)), "criterion": name, "n": len(values),
                         "median": float(np.median(values)),
                         "p95": float(np.percentile(values, 95, method="inverted_cdf"))})
    return pd.DataFrame(rows)


def paired_tables(df: pd.DataFrame, variants: list[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(success-rate differences, tracking-RMS median differences) of each variant against
    ``variants[0]`` over the pairs where both runs flew."""
    flown = df[df["verdict"] != "error"]
    base = flown[flown["variant"] == variants[0]].set_index(PAIR)
    rates, rms = [], []
    for variant in variants[1:]:
        other = flown[flown["variant"] == variant].set_index(PAIR)
        both = base.merge(other, left_index=True, right_index=True, suffixes=(".a", ".b"))
        for key, g in both.groupby(level=PAIR[:-1], sort=False):
            label = {**dict(zip(PAIR[:-1], key)), "variant": variant, "against": variants[0]}
            d = ((g["verdict.b"] == "success").astype(float) - (g["verdict.a"] == "success").astype(float)).to_numpy()
            low, high = bootstrap_interval(d, np.mean)
            rates.append({**label, "pairs": len(d), "difference": float(d.mean()), "ci_low": low, "ci_high": high})
            for name in tracked_names(df):
                diff = (g[f"tracking_rms.{name}.b"] - g[f"tracking_rms.{name}.a"]).to_numpy()
                diff = diff[np.isfinite(diff)]
                if len(diff) == 0:
                    continue
                low, high = bootstrap_interval(diff, np.median)
                rms.append({**label, "variable": name, "pairs": len(diff), "median_difference": float(np.median(diff)),
                            "ci_low": low, "ci_high": high})
    return pd.DataFrame(rates), pd.DataFrame(rms)


def main_rms(df: pd.DataFrame) -> pd.Series:
    """Each row's main tracking RMS (MAIN_TRACKING; NaN for a phase without one):
    sqrt(sum of the variables' RMS squared), the RMS of the error vector's norm."""
    out = pd.Series(np.nan, index=df.index)
    for phase, names in MAIN_TRACKING.items():
        rows = df["phase"] == phase
        if rows.any() and all(f"tracking_rms.{n}" in df.columns for n in names):
            out[rows] = np.sqrt(sum(df.loc[rows, f"tracking_rms.{n}"] ** 2 for n in names))
    return out


def main_rms_table(df: pd.DataFrame, variants: list[str]) -> pd.DataFrame:
    """Per group and variant against ``variants[0]``: the median paired ratio of the main tracking
    RMS over the pairs where both runs succeeded, with its bootstrap interval."""
    done = df[df["verdict"] == "success"].assign(main=main_rms(df))
    done = done[np.isfinite(done["main"])]
    base = done[done["variant"] == variants[0]].set_index(PAIR)
    rows = []
    for variant in variants[1:]:
        other = done[done["variant"] == variant].set_index(PAIR)
        both = base.merge(other, left_index=True, right_index=True, suffixes=(".a", ".b"))
        for key, g in both.groupby(level=PAIR[:-1], sort=False):
            ratio = (g["main.b"] / g["main.a"]).to_numpy()
            low, high = bootstrap_interval(ratio, np.median)
            rows.append({**dict(zip(PAIR[:-1], key)), "variant": variant, "against": variants[0],
                         "variables": "+".join(MAIN_TRACKING[key[0]]), "pairs": len(ratio),
                         "reference_median": float(np.median(g["main.a"])), "variant_median": float(np.median(g["main.b"])),
                         "median_ratio": float(np.median(ratio)), "ci_low": low, "ci_high": high})
    return pd.DataFrame(rows)


def _recovery(detuned: np.ndarray, adapted: np.ndarray, tuned: np.ndarray) -> float:
    gap = np.median(detuned) - np.median(tuned)
    return float((np.median(detuned) - np.median(adapted)) / gap) if gap != 0 else math.nan


def recovery_table(df: pd.DataFrame, roles: dict[str, str]) -> pd.DataFrame:
    """Per phase group and main variable (and ``main``, their root sum of squares): the
    recovery of ``roles["adapted"]`` between ``roles["detuned"]`` and ``roles["tuned"]``
    (module docstring), with its paired bootstrap interval, over the seeds where all three flew."""
    flown = df[df["verdict"] != "error"].assign(main=main_rms(df))
    runs = {role: flown[flown["variant"] == name].set_index(PAIR) for role, name in roles.items()}
    rows = []
    for phase, names in MAIN_TRACKING.items():
        columns = ["main", *(f"tracking_rms.{n}" for n in names)]
        parts = {role: r[r.index.get_level_values("phase") == phase] for role, r in runs.items()}
        keys = parts["tuned"].index.intersection(parts["detuned"].index).intersection(parts["adapted"].index)
        for key, seeds in pd.Series(0, index=keys).groupby(level=PAIR[:-1], sort=False):
            index = seeds.index
            successes = {role: int((part.loc[index, "verdict"] == "success").sum()) for role, part in parts.items()}
            for column in columns:
                values = {role: part.loc[index, column].to_numpy(dtype=float) for role, part in parts.items()}
                finite = np.logical_and.reduce([np.isfinite(v) for v in values.values()])
                d, a, t = (values[role][finite] for role in ("detuned", "adapted", "tuned"))
                low, high = (bootstrap_interval_paired((d, a, t), _recovery) if len(d) >= 2
                             else (math.nan, math.nan))
                rows.append({**dict(zip(PAIR[:-1], key)), "variable": column.removeprefix("tracking_rms."),
                             "seeds": len(d), "tuned_median": float(np.median(t)), "detuned_median": float(np.median(d)),
                             "adapted_median": float(np.median(a)), "recovery": _recovery(d, a, t),
                             "ci_low": low, "ci_high": high,
                             "successes": f"{successes['tuned']} / {successes['detuned']} / {successes['adapted']}"})
    return pd.DataFrame(rows)


def bootstrap_interval_paired(samples: tuple[np.ndarray, ...], statistic) -> tuple[float, float]:
    """Percentile-bootstrap CONFIDENCE interval of ``statistic(*samples)``, resampling the
    samples' elements together (paired)."""
    ci = stats.bootstrap(samples, statistic, paired=True, vectorized=False, n_resamples=BOOTSTRAP_RESAMPLES,
                         confidence_level=CONFIDENCE, method="percentile",
                         rng=np.random.default_rng(BOOTSTRAP_SEED)).confidence_interval
    return float(ci.low), float(ci.high)


def _recovery_section(df: pd.DataFrame, campaign: Campaign) -> list[str]:
    if campaign.recovery is None:
        return []
    roles = campaign.recovery.model_dump()
    table = recovery_table(df, roles)
    if table.empty:
        return []
    shown = _labels(table, PAIR[:-1] + ["variable", "seeds"])
    for role in ("tuned", "detuned", "adapted"):
        shown[f"{roles[role]} median"] = table[f"{role}_median"].map(_num)
    shown["recovery [95 %]"] = [_interval(r.recovery, r.ci_low, r.ci_high) for r in table.itertuples()]
    shown["successes"] = table["successes"]
    return ["## Recovery from detuned gains", "",
            f"Share of the tracking-RMS gap between `{roles['detuned']}` and `{roles['tuned']}` that "
            f"`{roles['adapted']}` wins back: (median {roles['detuned']} - median {roles['adapted']}) / "
            f"(median {roles['detuned']} - median {roles['tuned']}) over the seeds where all three flew "
            f"(`main`: the phase's main tracking RMS, summary.MAIN_TRACKING); 95 %: percentile bootstrap "
            f"over the seeds, the three runs of a seed resampled together. Successes: "
            f"{roles['tuned']} / {roles['detuned']} / {roles['adapted']}.", "", _markdown(shown), ""]


def _num(x: float) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4g}"


def _interval(value: float, low: float, high: float) -> str:
    return f"{_num(value)} [{_num(low)}, {_num(high)}]"


def _labels(table: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """The key columns as text, booleans as runs.csv writes them."""
    return pd.DataFrame({k: table[k].map(lambda v: ("true" if v else "false") if isinstance(v, (bool, np.bool_))
                                         else str(v)) for k in keys})


def _markdown(table: pd.DataFrame) -> str:
    return table.to_markdown(index=False, disable_numparse=True)


def success_markdown(df: pd.DataFrame) -> str:
    """The success-rate table (markdown) of the rows ``df``."""
    success = success_table(df)
    shown = _labels(success, GROUP + ["flown", "success"])
    shown["rate [Wilson 95 %]"] = [_interval(r.rate, r.ci_low, r.ci_high) for r in success.itertuples()]
    shown["errors"] = success["errors"].astype(str)
    return _markdown(shown)


def _misses_section(df: pd.DataFrame) -> list[str]:
    misses = miss_table(df)
    lines = ["## Misses by failed criterion", "",
             "A crashed run counts as `crash` only; any other failed run once under each criterion it failed.", ""]
    return lines + [_markdown(_labels(misses, list(misses.columns))) if not misses.empty else "No misses.", ""]


def _criteria_section(df: pd.DataFrame) -> list[str]:
    crit = criterion_table(df)
    if crit.empty:
        return []
    lines = ["## Criteria", "", "Per criterion: median (95th percentile, nearest rank) over the flown runs.", ""]
    for phase, table in crit.groupby("phase", sort=False):
        cells = table.assign(cell=[f"{_num(r.median)} ({_num(r.p95)})" for r in table.itertuples()])
        wide = cells.pivot_table(index=GROUP, columns="criterion", values="cell", aggfunc="first", sort=False)
        wide = wide[list(dict.fromkeys(table["criterion"]))].reset_index()
        lines += [f"### {phase}", "", _markdown(pd.concat([_labels(wide, GROUP), wide.drop(columns=GROUP)], axis=1)), ""]
    return lines


def _paired_section(df: pd.DataFrame, variants: list[str]) -> list[str]:
    if len(variants) < 2:
        return []
    rates, rms = paired_tables(df, variants)
    keys = PAIR[:-1] + ["variant", "against"]
    lines = ["## Paired comparisons", "",
             f"Each variant against `{variants[0]}` on the same phase, seed, turbulence, sensor noise and "
             f"perturbation (the pairs where both flew). 95 % intervals: percentile bootstrap over the pairs "
             f"(scipy.stats.bootstrap, {BOOTSTRAP_RESAMPLES} resamples, seed {BOOTSTRAP_SEED}).", ""]
    if not rates.empty:
        shown = _labels(rates, keys + ["pairs"])
        shown["success-rate difference [95 %]"] = [_interval(r.difference, r.ci_low, r.ci_high)
                                                   for r in rates.itertuples()]
        lines += ["### Success rate (variant minus reference)", "", _markdown(shown), ""]
    if not rms.empty:
        shown = _labels(rms, keys + ["variable", "pairs"])
        shown["median RMS difference [95 %]"] = [_interval(r.median_difference, r.ci_low, r.ci_high)
                                                 for r in rms.itertuples()]
        lines += ["### Tracking RMS (variant minus reference: median of the paired differences)", "",
                  _markdown(shown), ""]
    main = main_rms_table(df, variants)
    if not main.empty:
        shown = _labels(main, keys + ["variables", "pairs"])
        shown["reference median"] = main["reference_median"].map(_num)
        shown["variant median"] = main["variant_median"].map(_num)
        shown["median ratio [95 %]"] = [_interval(r.median_ratio, r.ci_low, r.ci_high) for r in main.itertuples()]
        lines += ["### Main tracking RMS (variant / reference over the pairs where both succeeded)", "",
                  "Root sum of squares of the phase's main variables' RMS (rad; summary.MAIN_TRACKING); "
                  "median of the paired ratios, percentile-bootstrap 95 % interval.", "", _markdown(shown), ""]
    return lines


def summary_markdown(df: pd.DataFrame, campaign: Campaign, total_runs: int) -> str:
    """The whole summary.md text for the rows ``df`` of a campaign of ``total_runs`` runs."""
    df = ordered(df, campaign)
    counts = df["verdict"].value_counts()
    lines = [f"# Campaign {campaign.name}", ""]
    if campaign.description:
        lines += [campaign.description, ""]
    lines += [f"{len(df)} of {total_runs} runs in runs.csv: {counts.get('success', 0)} success, "
              f"{counts.get('failed', 0)} failed, {counts.get('error', 0)} error.", "",
              "## Success rate", "", success_markdown(df), ""]
    lines += _misses_section(df) + _criteria_section(df) + _paired_section(df, list(campaign.variants))
    lines += _recovery_section(df, campaign)
    return "\n".join(lines)


def write_summary(out_dir: Path, df: pd.DataFrame, campaign: Campaign, total_runs: int) -> Path:
    path = Path(out_dir) / SUMMARY_FILE
    path.write_text(summary_markdown(df, campaign, total_runs))
    return path
