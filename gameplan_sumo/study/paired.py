"""A report's paired comparisons: every strategy against a baseline on common seeds, in every
cell, Holm-adjusted across the report's whole family of tests of each endpoint class.

The endpoint classes (``tables.ENDPOINT_CLASSES``, pre-registered for issue 19 in
docs/results/factorial/README.md) are primary (serious TTC conflicts, defections, collisions
per 1000 vehicles), secondary (mean time loss, throughput) and exploratory (every other
figure). Each class is one Holm family across every cell, metric and strategy the report
compares: a claim keeps its significance against every other test of its class, not only
against the other strategies of its own cell. The unadjusted p value stays beside it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from .stats import holm_family, paired_test
from .tables import ENDPOINT_CLASSES, METRICS, Metric, cell_keys, with_derived

#: What the ``test`` column and the captions name.
TEST = "Wilcoxon signed-rank"
#: Where the endpoint classes are fixed (named in every caption).
PRE_REGISTRATION = "docs/results/factorial/README.md"


def comparisons(
    runs: pd.DataFrame, baseline: str = "gameplan", metrics: Sequence[str] | None = None
) -> pd.DataFrame:
    """Every strategy against ``baseline`` on common seeds, per cell (block and parameters
    other than the strategy) and metric (``metrics`` keys, default every usable one): mean
    difference (strategy - baseline), Wilcoxon signed-rank ``p_value``, ``p_adjusted`` by
    Holm across every test of the metric's endpoint class in the whole table
    (``holm_family``, with ``family_tests`` tests that have a p value), n common seeds."""
    if "param.strategy" not in runs or baseline not in set(runs["param.strategy"]):
        return pd.DataFrame()
    runs = with_derived(runs)
    keys = [k for k in cell_keys(runs) if k != "param.strategy"]
    wanted = [m for m in METRICS if m.usable(runs) and (metrics is None or m.key in metrics)]
    rows = []
    for cell, g in runs.groupby(keys, dropna=False, sort=False):
        base = dict(zip(keys, cell if isinstance(cell, tuple) else (cell,), strict=True))
        by_strategy = {s: gs for s, gs in g.groupby("param.strategy", sort=False)}
        if baseline not in by_strategy:
            continue
        for m in wanted:
            ref = _per_seed(by_strategy[baseline], m)
            for strategy, gs in by_strategy.items():
                if strategy == baseline:
                    continue
                c = paired_test(_per_seed(gs, m), ref)
                if c.n == 0:
                    continue
                rows.append(
                    {
                        **base,
                        "metric": m.key,
                        "unit": m.unit,
                        "strategy": strategy,
                        "baseline": baseline,
                        "mean_difference": c.mean_difference,
                        "p_value": c.p_value,
                        "holm_family": m.endpoint,
                        "n": c.n,
                    }
                )
    if not rows:
        return pd.DataFrame()
    return _adjust(pd.DataFrame(rows))


def _adjust(comp: pd.DataFrame) -> pd.DataFrame:
    """``comp`` with ``p_adjusted``, ``family_tests`` and ``test``: Holm within each
    ``holm_family`` across the whole table."""
    adjusted = pd.Series(np.nan, index=comp.index)
    size = pd.Series(0, index=comp.index)
    for _, g in comp.groupby("holm_family", sort=False):
        adjusted.update(pd.Series(holm_family(g["p_value"].to_dict())))
        size[g.index] = int(g["p_value"].notna().sum())
    out = comp.assign(p_adjusted=adjusted, family_tests=size)
    out["test"] = [
        f"{TEST}; Holm across the {f} family ({k} tests)"
        for f, k in zip(out["holm_family"], out["family_tests"], strict=True)
    ]
    moved = ("p_adjusted", "holm_family", "family_tests", "n", "test")
    order = [c for c in out.columns if c not in moved]
    i = order.index("p_value") + 1
    order[i:i] = ["p_adjusted", "holm_family", "family_tests"]
    return out[[*order, "n", "test"]]


def _per_seed(cell: pd.DataFrame, m: Metric) -> dict[int, float]:
    values = cell[m.key].astype(float) * m.scale
    return {int(s): float(v) for s, v in zip(cell["seed"], values, strict=True) if not np.isnan(v)}


def families(comp: pd.DataFrame) -> pd.DataFrame:
    """One row per Holm family of a comparisons table: its endpoint class, tests (with a p
    value), metrics, strategies against which baseline, and cells."""
    if comp.empty:
        return pd.DataFrame()
    keys = [c for c in comp.columns if c == "block" or c.startswith("param.")]
    rows = []
    for name in ENDPOINT_CLASSES:
        g = comp[comp["holm_family"] == name]
        if g.empty:
            continue
        cells = len(g[keys].drop_duplicates()) if keys else 1
        rows.append(
            {
                "holm_family": name,
                "tests": int(g["p_value"].notna().sum()),
                "metrics": ", ".join(dict.fromkeys(g["metric"])),
                "strategies": ", ".join(dict.fromkeys(g["strategy"].astype(str)))
                + f" against {g['baseline'].iloc[0]}",
                "cells": cells,
            }
        )
    return pd.DataFrame(rows)


def families_text(comp: pd.DataFrame) -> str:
    """One sentence naming each Holm family of ``comp``: how many tests, of which metrics,
    strategies and cells (for a caption)."""
    table = families(comp)
    if table.empty:
        return ""
    parts = []
    for _, r in table.iterrows():
        name = r["holm_family"]
        name += " (every figure not pre-registered)" if name == "exploratory" else ""
        parts.append(
            f"{name}: {r['tests']} tests ({r['metrics']}; {r['strategies']}; {r['cells']} cell(s))"
        )
    return (
        f"Holm-adjusted p: one family per endpoint class as pre-registered in "
        f"{PRE_REGISTRATION} (primary, secondary, exploratory), each across every cell, metric "
        f"and strategy of this table, {sum(table['tests'])} tests in all: "
        + "; ".join(parts)
        + ". The unadjusted p value is beside it."
    )


#: The level a Holm-adjusted p value is read against.
ALPHA = 0.05


def out_of_reach(comp: pd.DataFrame) -> list[str]:
    """Families where no test can reach a Holm-adjusted p < ALPHA: with n common seeds the
    two-sided Wilcoxon signed-rank test cannot go below 2 / 2**n (every seed the same sign),
    and Holm multiplies the smallest p by the family's size; each with the seeds it needs."""
    out = []
    for _, f in families(comp).iterrows():
        g = comp[comp["holm_family"] == f["holm_family"]]
        n, tests = int(g["n"].max()), int(f["tests"])
        if tests and tests * 2.0 / 2**n >= ALPHA:
            need = next(k for k in range(n, 64) if tests * 2.0 / 2**k < ALPHA)
            out.append(
                f"Holm family {f['holm_family']}: {tests} tests on at most {n} seeds, and the "
                f"paired test cannot go below p = {2 / 2**n:.2g}: no test of this family can "
                f"reach an adjusted p < {ALPHA} (that needs {need} seeds or more)"
            )
    return out
