"""Reports of a sweep: tables with mean ± 95 % CI across seeds, shaped like the paper's, and plots.

``gameplan-sumo report DIR`` reads ``DIR/runs.parquet`` and writes into ``DIR/report/``:

- ``summary.md|csv``: every cell of the sweep (block and parameters), key metrics;
- ``auctions_table.md|csv``: the paper's ``comp_auctions`` shape: strategies x (block, value),
  the share of episodes with a collision [%] (per 1000 vehicles for flow runs);
- ``accuracy_table.md|csv``: the paper's ``accuracy`` shape: strategies x vehicles per
  episode, collision / deadlock / success rates [%];
- ``collisions_vs_aggressive_share.png`` and ``time_loss_vs_density.png`` where the sweep
  varies those parameters.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..run.files import SWEEP_RUNS, write_atomic, write_text
from .stats import format_ci, mean_ci

METRICS = {
    "episode_collision_rate": "episodes with a collision",
    "episode_deadlock_rate": "episodes with a deadlock",
    "episode_success_rate": "successful episodes",
    "collisions": "collisions",
    "collisions_per_1000_veh": "collisions /1000 veh",
    "collisions_per_100_auctions": "collisions /100 auctions",
    "deadlocks": "deadlocks",
    "deadlocks_unresolved": "unresolved deadlocks",
    "forced_releases": "watchdog releases",
    "defections": "defections",
    "time_welfare": "welfare (v/t)",
    "welfare_efficiency": "welfare efficiency",
    "mean_welfare": "welfare per auction",
    "mean_time_loss_s": "mean time loss [s]",
    "p95_time_loss_s": "p95 time loss [s]",
    "vehicles_arrived": "vehicles arrived",
}


def _fmt(value: object) -> str:
    """2.0 -> '2' (parameters become floats where other blocks leave them empty)."""
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def _params(df: pd.DataFrame) -> list[str]:
    return [c for c in df.columns if c.startswith("param.")]


def _varying(df: pd.DataFrame, exclude: tuple[str, ...] = ("param.strategy",)) -> list[str]:
    return [c for c in _params(df) if c not in exclude and df[c].astype(str).nunique() > 1]


def load_runs(out_dir: Path) -> pd.DataFrame:
    runs = pd.read_parquet(out_dir / SWEEP_RUNS)
    return runs[runs["status"] == "done"].copy()


def summary_table(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per sweep cell (block and parameters), mean ± CI of each metric across seeds."""
    keys = ["block", *_params(runs)]
    rows = []
    for cell, g in runs.groupby(keys, dropna=False, sort=False):
        row = dict(zip(keys, cell if isinstance(cell, tuple) else (cell,), strict=True))
        row["seeds"] = g["seed"].nunique()
        for m, label in METRICS.items():
            if m in g and g[m].notna().any():
                row[label] = format_ci(g[m].astype(float), 3)
        rows.append(row)
    table = pd.DataFrame(rows)
    table.columns = [c.removeprefix("param.") for c in table.columns]
    return table.dropna(axis=1, how="all")


def _rate(g: pd.DataFrame) -> str:
    """The paper's collision figure: % of episodes with a collision (or /1000 veh in flow)."""
    if g["episode_collision_rate"].notna().any() if "episode_collision_rate" in g else False:
        return format_ci(100 * g["episode_collision_rate"].astype(float), 2)
    return format_ci(g["collisions_per_1000_veh"].astype(float), 2)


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
                columns.setdefault(label, {})[strategy] = _rate(gs)
    return pd.DataFrame(columns).rename_axis("strategy").reset_index()


def accuracy_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Strategies x vehicles per episode: collision, deadlock and success rates [%] (C / D / S)."""
    if "param.demand.episode_vehicles" not in runs:
        return pd.DataFrame()
    out: dict[str, dict[str, str]] = {}
    for n, g in runs.groupby("param.demand.episode_vehicles", sort=True):
        for strategy, gs in g.groupby("param.strategy", sort=False):
            cells = [
                format_ci(100 * gs[m].astype(float), 1)
                for m in ("episode_collision_rate", "episode_deadlock_rate", "episode_success_rate")
            ]
            out.setdefault(f"{_fmt(n)} vehicles (C / D / S)", {})[strategy] = " / ".join(cells)
    return pd.DataFrame(out).rename_axis("strategy").reset_index()


def _plot(runs: pd.DataFrame, x: str, y: str, ylabel: str, path: Path, scale: float = 1.0) -> bool:
    if x not in runs or y not in runs:
        return False
    # only the blocks that sweep x: elsewhere x is held fixed while other things vary
    runs = pd.concat(
        [b for _, b in runs.groupby("block", sort=False) if x in _varying(b)] or [runs[:0]]
    )
    if runs[x].nunique() < 2:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for strategy, g in runs.groupby("param.strategy", sort=False):
        xs, ms, hs = [], [], []
        for value, gv in g.groupby(x, sort=True):
            m, h = mean_ci(scale * gv[y].astype(float))
            xs.append(float(value))
            ms.append(m)
            hs.append(0.0 if np.isnan(h) else h)
        ax.errorbar(xs, ms, yerr=hs, marker="o", capsize=3, label=str(strategy))
    ax.set_xlabel(x.removeprefix("param."))
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    write_atomic(path, lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)
    return True


def write_report(out_dir: Path, fmt: str = "md") -> list[Path]:
    """Write every table and plot the sweep supports; returns the files written."""
    runs = load_runs(out_dir)
    folder = out_dir / "report"
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, table in (
        ("summary", summary_table(runs)),
        ("auctions_table", auctions_table(runs)),
        ("accuracy_table", accuracy_table(runs)),
    ):
        if table.empty:
            continue
        path = folder / f"{name}.{fmt}"
        if fmt == "csv":
            write_atomic(path, lambda p, t=table: t.to_csv(p, index=False))
        else:
            write_text(path, _markdown(table))
        written.append(path)
    episode = "episode_collision_rate" in runs and runs["episode_collision_rate"].notna().any()
    y, label, scale = (
        ("episode_collision_rate", "episodes with a collision [%]", 100.0)
        if episode
        else ("collisions_per_1000_veh", "collisions per 1000 vehicles", 1.0)
    )
    plots = (
        ("param.drivers.aggressive_share", y, label, "collisions_vs_aggressive_share.png", scale),
        (
            "param.demand.veh_per_hour",
            "mean_time_loss_s",
            "mean time loss [s]",
            "time_loss_vs_density.png",
            1.0,
        ),
    )
    for x, metric, ylabel, name, sc in plots:
        if _plot(runs, x, metric, ylabel, folder / name, sc):
            written.append(folder / name)
    return written


def _markdown(table: pd.DataFrame) -> str:
    cols = [str(c) for c in table.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in table.iterrows():
        lines.append("| " + " | ".join("" if pd.isna(v) else str(v) for v in row) + " |")
    return "\n".join(lines) + "\n"
