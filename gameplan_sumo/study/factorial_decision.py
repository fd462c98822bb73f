"""The factorial study's decision rule (docs/results/factorial/README.md, "Decision rule
(fixed)") applied to the contrasts table of :mod:`gameplan_sumo.study.factorial`, and the
tables the report writes from them.

A conclusion is one contrast (arm against reference) on one endpoint, in one demand mode,
read over the cells of the main grid (3 hazard shapes x 2 complier risks x 2 deployment
shares; contrast (c) exists in the primary cells only, so it is read over the hazard shapes)
and separately over the robustness block (junction risk independent of v):

- **holds across the assumptions**: the same sign and a Holm-adjusted p < 0.05 in every cell;
- **depends on an assumption**: significant in some cells and not in others, or of both
  signs; the factor levels it needs are named (the levels every significant cell shares,
  when they describe exactly those cells, else the cells are listed);
- **not shown at this power**: significant nowhere; its widest interval is given.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..run.files import SWEEP_SPEC, write_atomic, write_text
from .factorial import ALPHA, ARM_NAMES, COLLISIONS, MAIN_FACTORS, contrasts

HOLDS, DEPENDS, NOT_SHOWN = (
    "holds across the assumptions",
    "depends on an assumption",
    "not shown at this power",
)
CONCLUSION = ["scope", "mode", "holm_family", "contrast", "arm", "reference", "endpoint"]


def _sign(row: pd.Series) -> int:
    """+1 (arm higher), -1 (arm lower) or 0, of a difference or a rate ratio."""
    x = float(row["estimate"])
    if math.isnan(x):
        return 0
    if row["estimate_kind"] == "rate ratio":
        return 0 if x == 1 else (1 if x > 1 else -1)
    return 0 if x == 0 else (1 if x > 0 else -1)


def _level(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _cell_name(row: pd.Series, factors: list[str]) -> str:
    return ", ".join(f"{f}={_level(row[f])}" for f in factors) or "the one cell"


def _conjunction(cells: pd.DataFrame, group: pd.DataFrame, factors: list[str]) -> dict | None:
    """The factor levels every row of ``cells`` shares, if they pick exactly those rows of
    ``group`` (else None)."""
    if cells.empty:
        return None
    common = {f: cells[f].iloc[0] for f in factors if cells[f].nunique() == 1}
    picked = np.ones(len(group), dtype=bool)
    for f, level in common.items():
        picked &= (group[f] == level).to_numpy()
    return common if common and picked.sum() == len(cells) else None


def _levels(levels: dict) -> str:
    return ", ".join(f"{f}={_level(v)}" for f, v in levels.items())


def needs(subset: pd.DataFrame, group: pd.DataFrame) -> str:
    """The factor levels the cells of ``subset`` (rows of ``group``) need: ``only with
    hazard_shape=proportional`` when the levels every cell of ``subset`` shares pick exactly
    those cells; ``except with hazard_shape=class`` when the levels the other cells share
    pick exactly those; else ``in k of n cells: ...`` listing them."""
    factors = [f for f in MAIN_FACTORS if group[f].nunique() > 1]
    only = _conjunction(subset, group, factors)
    if only:
        return "only with " + _levels(only)
    rest = group.drop(index=subset.index)
    others = _conjunction(rest, group, factors)
    if others:
        return f"except with {_levels(others)} ({len(subset)} of {len(group)} cells)"
    cells = "; ".join(_cell_name(r, factors) for _, r in subset.iterrows())
    return f"in {len(subset)} of {len(group)} cells: {cells}"


def _direction(sign: int) -> str:
    return "lower" if sign < 0 else "higher"


def _interval(row: pd.Series) -> str:
    if math.isnan(float(row["estimate"])):
        return "n/a (no events)" if row["estimate_kind"] == "rate ratio" else "n/a"
    name = "rate ratio" if row["estimate_kind"] == "rate ratio" else "difference"
    return f"{name} {row['estimate']:.3g} [{row['ci_low']:.3g}, {row['ci_high']:.3g}]"


def _width(row: pd.Series) -> float:
    low, high = float(row["ci_low"]), float(row["ci_high"])
    if math.isnan(low) or math.isnan(high):
        return math.inf
    if row["estimate_kind"] == "rate ratio":  # on the log scale; (0, inf) is the widest
        return math.inf if low <= 0 or math.isinf(high) else math.log(high / low)
    return high - low


def decide(group: pd.DataFrame) -> dict:
    """One conclusion's reading over its cells (the rows of ``group``)."""
    signs = group.apply(_sign, axis=1)
    sig = group["p_adjusted"] < ALPHA
    up, down = group[sig & (signs > 0)], group[sig & (signs < 0)]
    factors = [f for f in MAIN_FACTORS if group[f].nunique() > 1]
    out = {
        "cells": len(group),
        "significant_cells": int(sig.sum()),
        "fewest_seeds": int(group["n"].min()),
        "estimate_min": float(group["estimate"].min()),
        "estimate_max": float(group["estimate"].max()),
    }
    if sig.all() and (len(up) == len(group) or len(down) == len(group)):
        sign = 1 if len(up) else -1
        return out | {
            "decision": HOLDS,
            "reading": f"{_direction(sign)} in every cell",
        }
    if sig.any():
        parts = [
            f"{_direction(s)} {needs(part, group)}"
            for s, part in ((-1, down), (1, up))
            if len(part)
        ]
        lead = "changes sign: " if len(up) and len(down) else ""
        return out | {"decision": DEPENDS, "reading": lead + "; ".join(parts)}
    widest = group.loc[group.apply(_width, axis=1).idxmax()]
    where = f" ({_cell_name(widest, factors)})" if factors else ""
    return out | {"decision": NOT_SHOWN, "reading": f"widest interval: {_interval(widest)}{where}"}


def decisions(table: pd.DataFrame) -> pd.DataFrame:
    """One row per conclusion of a contrasts table, with its decision and reading."""
    if table.empty:
        return pd.DataFrame()
    rows = []
    for key, g in table.groupby(CONCLUSION, sort=False):
        rows.append(dict(zip(CONCLUSION, key, strict=True)) | decide(g))
    return pd.DataFrame(rows)


def conclusion_text(row: pd.Series) -> str:
    """``GamePlan against FIFO: defections``."""
    return f"{ARM_NAMES[row['arm']]} against {ARM_NAMES[row['reference']]}: {row['endpoint']}"


def _markdown(table: pd.DataFrame) -> str:
    cols = list(table.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in table.itertuples(index=False):
        lines.append("| " + " | ".join(_show(v) for v in row) + " |")
    return "\n".join(lines) + "\n"


def _show(value: object) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.4g}"
    return str(value)


def families_text(table: pd.DataFrame) -> str:
    """One sentence per Holm family: tests planned and tests with a p value."""
    parts = []
    for name, g in table.groupby("holm_family", sort=False):
        by = ", ".join(f"({c}) {len(gc)}" for c, gc in g.groupby("contrast", sort=True))
        parts.append(
            f"{name}: {int(g['family_planned'].iloc[0])} tests planned ({by}), "
            f"{int(g['family_tests'].iloc[0])} with a p value"
        )
    return "Holm across each family at once, every cell and contrast: " + "; ".join(parts) + "."


def decisions_markdown(table: pd.DataFrame, decided: pd.DataFrame, command: str = "") -> str:
    """factorial_decisions.md: the families, then one table per scope, mode and family."""
    head = [
        "# Factorial study: pre-registered contrasts and decisions",
        "",
        "Generated by `gameplan-sumo report` from runs.parquet with the design, contrasts, "
        "tests and decision rule fixed in docs/results/factorial/README.md. "
        + families_text(table)
        + f" alpha = {ALPHA} on the Holm-adjusted p.",
        "",
    ]
    if command:
        head += [f"Runs made by: `{command}`", ""]
    body = []
    for (scope, mode, family), g in decided.groupby(["scope", "mode", "holm_family"], sort=False):
        shown = g.assign(conclusion=g.apply(conclusion_text, axis=1))[
            [
                "contrast",
                "conclusion",
                "decision",
                "reading",
                "significant_cells",
                "cells",
                "fewest_seeds",
            ]
        ]
        body += [f"## {mode}, {scope} ({family} endpoints)", "", _markdown(shown)]
    caption = (
        "significant_cells: cells with a Holm-adjusted p < 0.05; fewest_seeds: the fewest "
        "seeds on which both arms finished in any of the conclusion's cells (every count is "
        "in factorial_contrasts.csv, column n, of planned_seeds). Rate ratios and "
        "differences are arm over / minus reference."
    )
    return "\n".join(head + body + [caption, ""])


def contrasts_markdown(table: pd.DataFrame) -> str:
    """factorial_contrasts.md: every contrast of every cell, formatted."""
    shown = table.assign(
        conclusion=table.apply(conclusion_text, axis=1),
        estimate=table.apply(_interval, axis=1),
        seeds=[f"{n} of {p}" for n, p in zip(table["n"], table["planned_seeds"], strict=True)],
    )
    cols = [
        "mode",
        "junction_risk",
        "hazard_shape",
        "complier_risk",
        "commandable_share",
        "contrast",
        "conclusion",
        "estimate",
        "p_value",
        "p_adjusted",
        "holm_family",
        "seeds",
    ]
    note = (
        "\nseeds: seeds on which both arms finished, of the seeds either was planned on. "
        f"Collisions ({COLLISIONS}): exact conditional rate ratio on the pooled counts, "
        "exposure departed vehicles; everything else: per-seed differences, Wilcoxon "
        "signed-rank, t interval. Episode collision rates with Clopper-Pearson intervals "
        "are in factorial_contrasts.csv.\n"
    )
    return (
        "# Factorial study: every contrast\n\n"
        + families_text(table)
        + "\n\n"
        + (_markdown(shown[cols]) + note)
    )


def is_factorial(out_dir: Path) -> bool:
    """Whether a sweep folder holds the factorial study: its sweep.json names a sweep
    ``factorial`` (or ``factorial-...``, a reduced grid of it)."""
    try:
        name = json.loads((out_dir / SWEEP_SPEC).read_text(encoding="utf-8")).get("name", "")
    except (OSError, ValueError, AttributeError):
        return False
    return isinstance(name, str) and (name == "factorial" or name.startswith("factorial-"))


def write_factorial(folder: Path, runs: pd.DataFrame, command: str = "") -> list[Path]:
    """Write factorial_contrasts.csv|md and factorial_decisions.csv|md into ``folder``."""
    table = contrasts(runs)
    if table.empty:
        return []
    decided = decisions(table)
    return [
        write_atomic(folder / "factorial_contrasts.csv", lambda p: table.to_csv(p, index=False)),
        write_text(folder / "factorial_contrasts.md", contrasts_markdown(table)),
        write_atomic(folder / "factorial_decisions.csv", lambda p: decided.to_csv(p, index=False)),
        write_text(folder / "factorial_decisions.md", decisions_markdown(table, decided, command)),
    ]
