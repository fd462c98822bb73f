"""Strategies side by side on one scenario: every strategy on the same seeds (the same
demand and drivers), one table with intervals and paired tests against a baseline.

Built on the sweep machinery: an in-memory sweep over strategies x seeds, run with
:func:`~gameplan_sumo.study.sweep.run_sweep` (so ``resume`` works), estimated with
:mod:`gameplan_sumo.study.tables`. Writes ``compare.md``, ``compare.csv``, ``compare.png`` and
the per-junction differences ``compare_junctions.csv`` (:mod:`~gameplan_sumo.study.junction_diff`).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..config.bundled import resolve_scenario
from ..config.loading import load_scenario
from ..config.sweep_file import RunSpec, Sweep
from ..config.yaml_strict import load_yaml_value
from ..model.errors import ScenarioError
from ..run.files import write_atomic, write_text
from .compare_figure import plot_compare
from .junction_diff import junction_differences, junction_markdown, junction_runs
from .paired import comparisons, families_text
from .pool import ExecutorFactory
from .report import fixed_text
from .sweep import content_key, run_sweep
from .sweep_checks import check_runs
from .tables import INTERVALS, METRIC_BY_KEY, MIN_SEEDS, summary_long

#: The per-junction table beside ``compare.csv``.
JUNCTION_TABLE = "compare_junctions.csv"
#: The figures of the table, in this order (those a scenario has no value for are left out).
COMPARE_METRICS = (
    "collisions_per_1000_veh",
    "episode_collision_rate",
    "ttc_conflicts_per_1000_veh",
    "pet_conflicts_per_1000_veh",
    "deadlocks",
    "mean_time_loss_s",
    "total_delay_veh_h",
    "arrived_share",
    "vehicles_arrived",
    "served_veh_h",
    "mean_stops",
    "mean_fuel_g",
    "mean_co2_g",
    "defections",
    "time_welfare",
)


@dataclass
class Comparison:
    """What ``compare`` found: the numeric table (one row per strategy and metric), the
    Markdown text, the runs, the files written and the warnings a reader must see."""

    table: pd.DataFrame
    markdown: str
    runs: pd.DataFrame
    files: list[Path] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    def _repr_markdown_(self) -> str:
        """In a notebook: the table as ``compare`` prints it, and the warnings."""
        notes = "".join(f"\n> warning: {w}\n" for w in self.warnings)
        return (self.markdown or "(no finished run)\n") + notes

    def _repr_html_(self) -> str:
        if self.table.empty:
            return "<p>(no finished run)</p>"
        cells = self.table.assign(cell=[_cell(r) for _, r in self.table.iterrows()])
        wide = cells.pivot_table(
            index="metric", columns="strategy", values="cell", aggfunc="first", sort=False
        )
        return wide.to_html()


def arm_label(params: dict[str, Any], signals_vary: bool = True) -> str:
    """A compared arm's name: its strategy, and its ``signals`` when compare varies them
    (``--signals``; one value for every arm, as with ``--set signals=...``, is no arm)."""
    if "signals" not in params or not signals_vary:
        return str(params["strategy"])
    return f"{params['strategy']}, signals {params['signals']}"


def as_arms(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with one ``param.strategy`` per compared arm (strategy and signals), so that
    the tables compare arms as they compare strategies."""
    if "param.signals" not in runs or runs["param.signals"].astype(str).nunique() < 2:
        return runs
    labels = [
        arm_label({"strategy": st, "signals": sg})
        for st, sg in zip(runs["param.strategy"], runs["param.signals"], strict=True)
    ]
    return runs.drop(columns=["param.signals"]).assign(**{"param.strategy": labels})


def compare_sweep(
    scenario: str | Path,
    strategies: Sequence[str],
    seeds: int,
    overrides: Sequence[str] = (),
    signals: Sequence[str] = (),
) -> Sweep:
    """The sweep behind a comparison: strategies x ``signals`` (if given: each pair is an
    arm) x seeds 1..``seeds``, with ``overrides`` (``key=value``) for every run; each run
    loaded and checked up front."""
    if len(set(strategies)) != len(strategies):
        raise ScenarioError(f"--strategies: a strategy is given twice ({', '.join(strategies)})")
    if len(set(signals)) != len(signals):
        raise ScenarioError(f"--signals: a value is given twice ({', '.join(signals)})")
    if seeds < 1:
        raise ScenarioError(f"--seeds: need at least 1, got {seeds}")
    base = str(resolve_scenario(scenario).resolve())
    fixed: dict[str, Any] = {}
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ScenarioError(f"--set {item!r}: expected key=value")
        fixed[key.strip()] = load_yaml_value(text)
    if "strategy" in fixed or "seed" in fixed:
        raise ScenarioError("--set: strategy and seed are what compare varies (use --strategies)")
    if signals and "signals" in fixed:
        raise ScenarioError("--set signals: --signals varies them (give one or the other)")
    arms = [
        {"strategy": st, **({"signals": sg} if signals else {})}
        for st in strategies
        for sg in signals or [None]
    ]
    runs = []
    for arm in arms:
        for seed in range(1, seeds + 1):
            spec = RunSpec("", base, {**fixed, **arm}, seed)
            scn = load_scenario(base, spec.overrides())
            runs.append(RunSpec(content_key(scn), base, spec.params, seed))
    axes = ["strategy", "signals"] if signals else ["strategy"]
    sweep = Sweep(f"compare-{Path(base).stem}", base, runs, axes)
    check_runs(sweep)
    return sweep


def default_compare_folder(sweep: Sweep, scenario_name: str) -> Path:
    """``results/compare/<scenario>-<hash>``, the hash over every run's key (strategies,
    seeds and the resolved scenario), so another comparison never lands in the folder."""
    digest = hashlib.sha256(" ".join(sorted(r.key for r in sweep.runs)).encode()).hexdigest()
    return Path("results") / "compare" / f"{scenario_name}-{digest[:8]}"


def run_compare(
    sweep: Sweep,
    out_dir: Path,
    executor_factory: ExecutorFactory,
    baseline: str | None = None,
    resume: bool = False,
    progress: Callable[[int, int, int], None] | None = None,
    force: bool = False,
) -> Comparison:
    """Run (or, with ``resume``, finish) a comparison's sweep into ``out_dir`` and write its
    table and figure there. ``baseline``: an arm, or a strategy (its arm with the first
    signals value) [default: the first arm]. ``force``: write into a folder that holds
    another comparison (see ``run_sweep``)."""
    vary = len({str(r.params.get("signals")) for r in sweep.runs}) > 1
    strategies = list(dict.fromkeys(arm_label(r.params, vary) for r in sweep.runs))
    # a strategy's first arm (reversed: the first one written wins)
    first = {r.params["strategy"]: arm_label(r.params, vary) for r in reversed(sweep.runs)}
    baseline = first.get(baseline, baseline) if baseline else strategies[0]
    if baseline not in strategies:
        raise ScenarioError(f"--baseline: {baseline!r} is not among {', '.join(strategies)}")
    runs = run_sweep(
        sweep, out_dir, executor_factory, resume=resume, progress=progress, force=force
    )
    return write_comparison(runs, out_dir, baseline, strategies)


def comparison_table(runs: pd.DataFrame, baseline: str, strategies: Sequence[str]) -> pd.DataFrame:
    """One row per strategy and metric: mean, ci_low, ci_high, n, interval, and against the
    baseline on common seeds: mean_difference, p_value, p_adjusted (Holm across every
    test of the table of the metric's endpoint class: ``paired.comparisons``)."""
    done = runs[runs["status"] == "done"] if "status" in runs else runs
    if done.empty:
        return pd.DataFrame()
    long = summary_long(done)
    long = long[long["metric"].isin(COMPARE_METRICS)]
    tests = comparisons(done, baseline, COMPARE_METRICS)
    long = long.rename(columns={"param.strategy": "strategy"}).drop(columns=["block"])
    if not tests.empty:
        keep = ["metric", "strategy", "mean_difference", "p_value", "p_adjusted"]
        keep += ["holm_family", "family_tests"]
        long = long.merge(tests[keep], on=["metric", "strategy"], how="left")
    order = {m: k for k, m in enumerate(COMPARE_METRICS)}
    rank = {s: k for k, s in enumerate(strategies)}
    long = long.assign(baseline=baseline).sort_values(
        ["metric", "strategy"], key=lambda c: c.map(order if c.name == "metric" else rank)
    )
    return long.reset_index(drop=True)


def write_comparison(
    runs: pd.DataFrame, out_dir: Path, baseline: str, strategies: Sequence[str]
) -> Comparison:
    """The table, Markdown and figure of ``runs``, whose arms are ``strategies``, and the
    per-junction table of the run folders in ``out_dir/runs/``."""
    result = Comparison(pd.DataFrame(), "", runs)
    runs = as_arms(runs)
    table = result.table = comparison_table(runs, baseline, strategies)
    done = runs[runs["status"] == "done"] if "status" in runs else runs
    failed = len(runs) - len(done)
    if failed:
        result.warnings.append(f"{failed} run(s) failed (see runs.parquet); left out")
    seeds = done.groupby("param.strategy")["seed"].nunique() if len(done) else pd.Series([0])
    if seeds.min() < MIN_SEEDS:
        result.warnings.append(
            f"fewer than {MIN_SEEDS} seeds per arm ({int(seeds.min())}): intervals say little"
        )
    if table.empty:
        return result
    result.markdown = comparison_markdown(table, done, baseline, strategies)
    out_dir.mkdir(parents=True, exist_ok=True)
    junctions = junction_differences(junction_runs(done, out_dir / "runs"), baseline, strategies)
    if not junctions.empty:
        section = junction_markdown(junctions, baseline, strategies)
        result.markdown += "\n" + section if section else ""
    result.files.append(write_text(out_dir / "compare.md", result.markdown))
    result.files.append(
        write_atomic(out_dir / "compare.csv", lambda p: table.to_csv(p, index=False))
    )
    result.files += plot_compare(table, strategies, out_dir / "compare.png", fixed_text(done))
    if not junctions.empty:
        result.files.append(
            write_atomic(out_dir / JUNCTION_TABLE, lambda p: junctions.to_csv(p, index=False))
        )
    return result


def _cell(row: pd.Series, digits: int = 2) -> str:
    if np.isnan(row["mean"]):
        return "n/a"
    if np.isnan(row["ci_low"]):
        return f"{row['mean']:.{digits}f}"
    return f"{row['mean']:.{digits}f} [{row['ci_low']:.{digits}f}, {row['ci_high']:.{digits}f}]"


def _difference(row: pd.Series | None) -> str:
    if row is None or "mean_difference" not in row or pd.isna(row["mean_difference"]):
        return ""
    p, adjusted = row["p_value"], row["p_adjusted"]
    if pd.isna(p):
        return f"{row['mean_difference']:+.2f} (p n/a)"
    return f"{row['mean_difference']:+.2f} (p {p:.3f}; Holm {adjusted:.3f})"


def comparison_markdown(
    table: pd.DataFrame, runs: pd.DataFrame, baseline: str, strategies: Sequence[str]
) -> str:
    """Metrics as rows, strategies as columns (mean [95 % interval]), then each other
    strategy's difference to the baseline with its p value and Holm-adjusted p value; a
    caption naming the Holm families."""
    others = [s for s in strategies if s != baseline]
    head = ["metric", *strategies, *(f"{s} - {baseline}" for s in others)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    methods = set()
    for metric, g in table.groupby("metric", sort=False):
        m = METRIC_BY_KEY[metric]
        by = {r["strategy"]: r for _, r in g.iterrows()}
        methods |= set(g["interval"])
        cells = [_cell(by[s]) if s in by else "n/a" for s in strategies]
        cells += [_difference(by.get(s)) for s in others]
        lines.append(f"| {m.label} [{m.unit}] | " + " | ".join(cells) + " |")
    seeds = sorted(runs["seed"].unique()) if len(runs) else []
    fixed = [fixed_text(runs, code=True), f"seeds {_seed_range(seeds)} for every strategy"]
    for key in ("duration_s", "demand_mode", "aggressive_share", "step_length_s"):
        if key in runs and runs[key].astype(str).nunique() == 1 and f"param.{key}" not in runs:
            fixed.append(f"`{key}={runs[key].iloc[0]}`")
    tested = "holm_family" in table
    caption = (
        f"Mean [95 % interval] over n = {len(seeds)} seeds: "
        + "; ".join(INTERVALS[k] for k in sorted(methods))
        + f". Differences: strategy minus {baseline} on the same seeds, mean difference "
        "(Wilcoxon signed-rank p value; Holm-adjusted p value). "
        + (families_text(table[table["holm_family"].notna()]) + " " if tested else "")
        + "Conflicts are vehicle pairs from SUMO's SSM device; welfare v/t only under an auction. "
        "Throughput on the demand period: vehicles arrived per hour of duration_s (the demand "
        "itself when every vehicle arrives)."
    )
    return "Fixed: " + ", ".join(fixed) + "\n\n" + "\n".join(lines) + "\n\n" + caption + "\n"


def _seed_range(seeds: list[int]) -> str:
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
    return ", ".join(map(str, seeds))
