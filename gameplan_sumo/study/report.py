"""Reports of a sweep: numeric tables, paired comparisons, the paper's table shapes, plots.

``gameplan-sumo report DIR`` reads ``DIR/runs.parquet`` and writes into ``DIR/report/``:

- ``summary.csv``: one row per cell (block and parameters) and metric, numeric ``mean``,
  ``ci_low``, ``ci_high``, ``n`` and the interval used (the wide table); ``summary.md``:
  one narrow table per metric family (one row per cell), each with a caption;
- ``comparisons.csv|md``: every strategy against the baseline (``--baseline``; default
  ``sumo``, the do-nothing case, when the sweep has it) on common seeds (mean difference,
  Wilcoxon signed-rank p value, Holm-adjusted p value, n), Holm across the report's whole
  family of each endpoint class (``paired``), the families listed above the table;
- ``factorial_contrasts.csv|md`` and ``factorial_decisions.csv|md`` for the factorial
  study (a sweep named ``factorial...``): its pre-registered contrasts and decision rule
  (``factorial``, ``factorial_decision``);
- ``auctions_table.md``: the paper's ``comp_auctions`` shape: strategies x (block: value), the
  share of episodes with a collision [%] (per 1000 vehicles for flow runs);
- ``accuracy_table.md``: the paper's ``accuracy`` shape: strategies x vehicles per episode,
  collision / deadlock / success rates [%];
- ``collisions_vs_aggressive_share.png|svg`` and ``time_loss_vs_density.png|svg`` where the
  sweep varies those parameters (PNG at 200 dpi; the caption, with every fixed parameter,
  under the plot).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..model.errors import ScenarioError
from ..run.files import SUMMARY, SWEEP_RUNS, write_atomic, write_text
from .factorial_decision import is_factorial, write_factorial
from .figures import save_figure
from .paired import comparisons, families, families_text, out_of_reach
from .runs_table import VALUE_PREFIX, read_runs, read_summary
from .tables import (
    FAMILIES,
    INTERVALS,
    METRIC_BY_KEY,
    METRICS,
    MIN_SEEDS,
    Metric,
    cell_keys,
    constant_params,
    summary_long,
    thin_cells,
    with_derived,
)


@dataclass
class Report:
    """What ``write_report`` wrote, and the warnings a reader must see."""

    files: list[Path] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def load_runs(out_dir: Path) -> pd.DataFrame:
    """The finished runs of a sweep folder, or the one run of a run folder (summary.json)."""
    if not (out_dir / SWEEP_RUNS).is_file() and (out_dir / SUMMARY).is_file():
        return one_run_table(out_dir)
    runs = read_runs(out_dir / SWEEP_RUNS)
    if "status" not in runs:  # interrupted before any run finished
        return runs.assign(status=[]).iloc[:0]
    return runs[runs["status"] == "done"].copy()


def one_run_table(run_dir: Path) -> pd.DataFrame:
    """A run folder as a one-row runs table (its strategy as the only parameter)."""
    summary = read_summary(run_dir / SUMMARY)
    flat = {k: v for k, v in summary.items() if not isinstance(v, (dict, list))}
    row = {"key": run_dir.name, "block": "", "status": "done", "param.strategy": flat["strategy"]}
    return pd.DataFrame([{**row, **flat}])


def _fmt(value: object) -> str:
    """2.0 -> '2' (parameters become floats where other blocks leave them empty)."""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return "" if value is None or (isinstance(value, float) and np.isnan(value)) else str(value)


def _varying(df: pd.DataFrame, exclude: tuple[str, ...] = ("param.strategy",)) -> list[str]:
    return [
        c
        for c in cell_keys(df)
        if c.startswith("param.") and c not in exclude and df[c].astype(str).nunique() > 1
    ]


def _caption(metrics: list[Metric], n: str, extra: str = "") -> str:
    methods = sorted({INTERVALS[_method(m)] for m in metrics})
    units = "; ".join(f"{m.label} [{m.unit}]" for m in metrics)
    return f"{units}. Mean [95 % interval]: {', '.join(methods)}; n = {n}.{extra}"


def _method(m: Metric) -> str:
    return {"proportion": "wilson", "rate": "poisson", "count": "poisson", "mean": "t"}[m.kind]


def summary_markdown(runs: pd.DataFrame, long: pd.DataFrame) -> str:
    """One narrow table per metric family (safety, deadlocks, traffic, drivers and
    auctions): one row per cell, one column per metric (mean [low, high]), each with its
    caption; the parameters fixed in every run above them. summary.csv has every figure."""
    constants = constant_params(runs)
    keys = [k for k in cell_keys(runs) if k not in {f"param.{c}" for c in constants}]
    if "block" in runs and not runs["block"].astype(str).str.len().any():
        keys.remove("block")  # a sweep without blocks
    present = set(long["metric"])
    sections = []
    for family in FAMILIES:
        metrics = [m for m in METRICS if m.family == family and m.key in present]
        if not metrics:
            continue
        rows = []
        for cell, g in long.groupby(cell_keys(runs), dropna=False, sort=False):
            values = dict(
                zip(cell_keys(runs), cell if isinstance(cell, tuple) else (cell,), strict=True)
            )
            row = {k.removeprefix("param."): _fmt(values[k]) for k in keys}
            row["seeds"] = str(int(g["n"].max()))
            for m in metrics:
                hit = g[g["metric"] == m.key]
                if len(hit):
                    r = hit.iloc[0]
                    row[f"{m.label} [{m.unit}]"] = _cell(r["mean"], r["ci_low"], r["ci_high"])
            rows.append(row)
        table = pd.DataFrame(rows).replace({np.nan: ""})
        sub = long[long["metric"].isin([m.key for m in metrics])]
        n = f"{sub['n'].min()}-{sub['n'].max()} seeds per cell" if len(sub) else "0"
        sections.append(f"## {family.capitalize()}\n\n" + _markdown(table, _caption(metrics, n)))
    head = _markdown(pd.DataFrame(), "", constants).strip()
    return (head + "\n\n" if head else "") + "\n".join(sections)


def fixed_text(runs: pd.DataFrame, code: bool = False) -> str:
    """Every parameter held fixed across the runs (the sweep's ``set`` and one-valued
    axes, compare's ``--set``), for captions: ``scenario merge, signals=remove``
    (``code``: each in backticks, for Markdown)."""
    q = "`" if code else ""
    fixed = {k: v for k, v in constant_params(runs).items() if k != "strategy"}
    scenario = runs["scenario"].iloc[0] if "scenario" in runs and len(runs) else ""
    shown = ([f"scenario {q}{scenario}{q}"] if scenario else []) + [
        f"{q}{k}={_fmt(v)}{q}" for k, v in fixed.items()
    ]
    return ", ".join(shown) or "nothing beyond the base scenario"


def _cell(mean: float, low: float, high: float, digits: int = 2) -> str:
    if np.isnan(mean):
        return "n/a"
    if np.isnan(low):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def _paper_metric(g: pd.DataFrame) -> Metric:
    """The paper's collision figure: % of episodes with a collision (or /1000 veh in flow)."""
    episodes = "episode_collision_rate" in g and g["episode_collision_rate"].notna().any()
    return METRIC_BY_KEY["episode_collision_rate" if episodes else "collisions_per_1000_veh"]


def auctions_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Strategies x (block: value) of the one parameter each block varies besides the strategy."""
    columns: dict[str, dict[str, str]] = {}
    for block, b in runs.groupby("block", sort=False):
        varying = _varying(b)
        axis = varying[0] if varying else None
        for value, g in b.groupby(axis, sort=False) if axis else [("", b)]:
            name = block or (axis.removeprefix("param.") if axis else "")
            label = f"{name}: {_fmt(value)}" if axis else str(name)
            for strategy, gs in g.groupby("param.strategy", sort=False):
                e = _paper_metric(gs).estimate(gs)
                columns.setdefault(label, {})[strategy] = e.format(2)
    return pd.DataFrame(columns).rename_axis("strategy").reset_index()


def accuracy_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Strategies x vehicles per episode: collision, deadlock and success rates [%] (C / D / S)."""
    if "param.demand.episode_vehicles" not in runs:
        return pd.DataFrame()
    out: dict[str, dict[str, str]] = {}
    keys = ("episode_collision_rate", "episode_deadlock_rate", "episode_success_rate")
    for n, g in runs.groupby("param.demand.episode_vehicles", sort=True):
        for strategy, gs in g.groupby("param.strategy", sort=False):
            cells = [METRIC_BY_KEY[k].estimate(gs).format(1) for k in keys]
            out.setdefault(f"{_fmt(n)} vehicles (C / D / S)", {})[strategy] = " / ".join(cells)
    return pd.DataFrame(out).rename_axis("strategy").reset_index()


#: Axis labels of the parameters plots run along.
AXIS_LABELS = {
    "param.drivers.aggressive_share": "share of aggressive drivers",
    "param.drivers.aggressive_count": "aggressive drivers [per episode]",
    "param.demand.veh_per_hour": "demand per approach [veh/h]",
    "param.demand.episode_vehicles": "vehicles per episode",
    "param.duration_s": "demand period [s]",
    "param.step_length_s": "SUMO step [s]",
    "param.incentive.base_rate_per_s": "defection base rate [1/s]",
}


def _plot(runs: pd.DataFrame, x: str, metric: Metric, path: Path) -> list[Path]:
    runs = with_derived(runs)
    fixed = fixed_text(runs)
    if x not in runs or metric.key not in runs:
        return []
    twin = VALUE_PREFIX + x.removeprefix("param.")
    if twin in runs:  # an axis of mixed forms: its numbers (SI units) where it has one
        runs = runs[runs[twin].notna()].assign(**{x: runs[twin]})
    elif not pd.api.types.is_numeric_dtype(runs[x]):
        return []
    # only the blocks that sweep x: elsewhere x is held fixed while other things vary
    runs = pd.concat(
        [b for _, b in runs.groupby("block", sort=False) if x in _varying(b)] or [runs[:0]]
    )
    if runs[x].nunique() < 2:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    strategies = list(dict.fromkeys(runs["param.strategy"]))
    xs_all = np.sort(runs[x].astype(float).unique())
    step = float(np.min(np.diff(xs_all))) if len(xs_all) > 1 else 1.0
    methods: set[str] = set()
    for k, strategy in enumerate(strategies):
        g = runs[runs["param.strategy"] == strategy]
        xs, ms, lo, hi = [], [], [], []
        for value, gv in g.groupby(x, sort=True):
            e = metric.estimate(gv)
            methods.add(INTERVALS[e.method])
            xs.append(float(value) + (k - (len(strategies) - 1) / 2) * 0.06 * step)
            ms.append(e.mean)
            lo.append(0.0 if np.isnan(e.ci_low) else e.mean - e.ci_low)
            hi.append(0.0 if np.isnan(e.ci_high) else e.ci_high - e.mean)
        ax.errorbar(xs, ms, yerr=[lo, hi], marker="o", capsize=3, label=str(strategy))
    ax.set_xlabel(AXIS_LABELS.get(x, x.removeprefix("param.")))
    ax.set_ylabel(f"{metric.label} [{metric.unit}]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    caption = (
        f"{metric.label} [{metric.unit}] against "
        f"{AXIS_LABELS.get(x, x.removeprefix('param.'))}, one series per strategy (offset "
        f"sideways to stay apart). Error bars: {'; '.join(sorted(methods))}; "
        f"{int(runs['seed'].nunique())} seeds per point. Fixed: {fixed}."
    )
    written = save_figure(fig, path, caption)
    plt.close(fig)
    return written


def default_baseline(runs: pd.DataFrame) -> str | None:
    """The strategy others are compared against: ``sumo`` (SUMO's own rules, the do-nothing
    case) when the runs have it, else the first strategy."""
    if "param.strategy" not in runs or runs.empty:
        return None
    strategies = list(dict.fromkeys(runs["param.strategy"].astype(str)))
    return "sumo" if "sumo" in strategies else strategies[0]


def write_report(out_dir: Path, baseline: str | None = None) -> Report:
    """Write every table and plot the sweep supports; returns the files and warnings.
    ``baseline``: the strategy every other is compared against [``default_baseline``]."""
    runs = load_runs(out_dir)
    strategies = set(runs["param.strategy"].astype(str)) if "param.strategy" in runs else set()
    if baseline is not None and baseline not in strategies:
        raise ScenarioError(
            f"--baseline: {baseline!r} is not a strategy of these runs "
            f"({', '.join(sorted(strategies)) or 'none'})"
        )
    baseline = baseline or default_baseline(runs)
    folder = out_dir / "report"
    folder.mkdir(parents=True, exist_ok=True)
    report = Report()
    thin = thin_cells(runs)
    if thin:
        report.warnings.append(
            f"{len(thin)} cell(s) with fewer than {MIN_SEEDS} seeds, their intervals say little: "
            + "; ".join(thin[:5])
            + (" ..." if len(thin) > 5 else "")
        )
    long = summary_long(runs)
    if not long.empty:
        report.files.append(
            write_atomic(folder / "summary.csv", lambda p: long.to_csv(p, index=False))
        )
        report.files.append(write_text(folder / "summary.md", summary_markdown(runs, long)))
    comp = comparisons(runs, baseline) if baseline else pd.DataFrame()
    if not comp.empty:
        unreachable = out_of_reach(comp)
        report.warnings += unreachable
        report.files.append(
            write_atomic(folder / "comparisons.csv", lambda p: comp.to_csv(p, index=False))
        )
        caption = (
            f"Each strategy minus {baseline} on the same seeds (same demand and drivers): mean "
            "difference, Wilcoxon signed-rank p value (p_value, unadjusted) and p_adjusted; "
            f"n = common seeds. {families_text(comp)}"
        )
        head = "## Holm families\n\n" + _markdown(families(comp))
        head += "".join(f"\n{w}.\n" for w in unreachable)
        text = head + "\n## Comparisons\n\n" + _markdown(comp, caption)
        report.files.append(write_text(folder / "comparisons.md", text))
    if is_factorial(out_dir):  # its pre-registered contrasts, beside the generic ones
        report.files += write_factorial(folder, read_runs(out_dir / SWEEP_RUNS))
    for name, table, metrics in (
        ("auctions_table", auctions_table(runs), [_paper_metric(runs)]),
        ("accuracy_table", accuracy_table(runs), [METRIC_BY_KEY["episode_collision_rate"]]),
    ):
        if not table.empty:
            text = _markdown(table, _caption(metrics, "seeds per cell as in summary.md"))
            report.files.append(write_text(folder / f"{name}.md", text))
    plots = (
        ("param.drivers.aggressive_share", _paper_metric(runs), "collisions_vs_aggressive_share"),
        ("param.demand.veh_per_hour", METRIC_BY_KEY["mean_time_loss_s"], "time_loss_vs_density"),
    )
    for x, metric, name in plots:
        report.files += _plot(runs, x, metric, folder / f"{name}.png")
    return report


def _markdown(table: pd.DataFrame, caption: str = "", constants: dict | None = None) -> str:
    lines = []
    if constants:
        lines += [
            "Fixed in every run: " + ", ".join(f"`{k}={_fmt(v)}`" for k, v in constants.items()),
            "",
        ]
    cols = [str(c).removeprefix("param.") for c in table.columns]
    if cols:
        lines += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in table.iterrows():
        lines.append("| " + " | ".join(_show(v) for v in row) + " |")
    if caption:
        lines += ["", caption]
    return "\n".join(lines) + "\n"


def _show(value: object) -> str:
    if isinstance(value, float):
        return "" if np.isnan(value) else f"{value:.4g}"
    return "" if value is None else str(value)
