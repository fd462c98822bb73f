"""The figure of a comparison: one panel per metric, one bar per strategy with its 95 %
interval as an error bar, units on every axis."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from .figures import save_figure
from .tables import INTERVALS, METRIC_BY_KEY


def plot_compare(
    table: pd.DataFrame, strategies: Sequence[str], path: Path, fixed: str = ""
) -> list[Path]:
    """Write ``path`` (PNG) and its SVG from a comparison table, the caption naming the
    intervals and ``fixed`` (every parameter held fixed); [] when there is nothing to plot."""
    metrics = [
        m
        for m in dict.fromkeys(table["metric"])
        if table.loc[table["metric"] == m, "mean"].notna().any()
    ]
    if not metrics:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = min(3, len(metrics))
    rows = math.ceil(len(metrics) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.6 * columns, 2.9 * rows), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, metric in zip(axes.flat, metrics, strict=False):
        m = METRIC_BY_KEY[metric]
        g = table[table["metric"] == metric].set_index("strategy")
        means, low, high = [], [], []
        for s in strategies:
            row = g.loc[s] if s in g.index else None
            mean = float(row["mean"]) if row is not None else np.nan
            means.append(mean)
            low.append(0.0 if row is None or np.isnan(row["ci_low"]) else mean - row["ci_low"])
            high.append(0.0 if row is None or np.isnan(row["ci_high"]) else row["ci_high"] - mean)
        x = np.arange(len(strategies))
        ax.bar(x, np.nan_to_num(means), color=[colours[k % len(colours)] for k in x], alpha=0.8)
        ax.errorbar(x, means, yerr=[low, high], fmt="none", ecolor="black", capsize=4)
        long_labels = max(map(len, strategies)) > 10  # arms: "gameplan, signals keep"
        ax.set_xticks(
            x, list(strategies), fontsize=7 if long_labels else 8, rotation=35 if long_labels else 0
        )
        if long_labels:
            plt.setp(ax.get_xticklabels(), ha="right")
        ax.set_title(m.label, fontsize=9)
        ax.set_ylabel(m.unit, fontsize=8)
        ax.grid(axis="y", alpha=0.3)
        for k, mean in enumerate(means):
            if np.isnan(mean):
                ax.text(k, 0, "n/a", ha="center", va="bottom", fontsize=7)
    for ax in list(axes.flat)[len(metrics) :]:
        ax.set_visible(False)
    methods = sorted({INTERVALS[k] for k in table["interval"].dropna().unique()})
    n = int(table["n"].max()) if len(table) else 0
    caption = (
        f"One panel per figure, one bar per arm (mean) with its 95 % interval: "
        f"{'; '.join(methods)}; n = {n} seeds per arm, the same seeds for every arm."
        + (f" Fixed: {fixed}." if fixed else "")
    )
    written = save_figure(fig, path, caption)
    plt.close(fig)
    return written
