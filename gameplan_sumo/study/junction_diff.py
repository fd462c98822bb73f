"""Where control helps and where it hurts: a comparison's per-junction table
(``compare_junctions.csv``) and the junctions that gain and lose most (a section of
``compare.md``).

Columns of the table (one row per junction in any run's ``junctions.parquet``):

- ``junction``; ``node_type``: SUMO's node type in the baseline's network;
- ``<arm>: seeds``: runs of the arm with the junction; ``<arm>: control``: how the arm
  handled it (``controlled: <strategy>``, ``observed: SUMO's own rules`` or
  ``left to SUMO: <reason>``); ``<arm>: node_type`` only where an arm's network differs;
- ``<arm>: <measure>``, the mean over the arm's seeds of each of :data:`MEASURES`;
- ``<arm> - <baseline>: <measure>`` for :data:`DIFFERENCES`: the arm's mean minus the
  baseline's (on the same seeds when every run finished), NaN where either is missing.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..run.files import JUNCTIONS
from .approaches import APPROACH_MEASURES, NetCache, approach_table

#: Per-arm measures (means over seeds) and their units.
MEASURES = {
    **APPROACH_MEASURES,
    "crossings": "vehicles that crossed (entries into its outgoing edges)",
    "conflicts": "serious SSM conflicts placed at it (TTC < 1.5 s or PET < 1 s)",
    "collisions": "collisions on its internal lanes (SUMO's check)",
    "mean_wait_s": "controller's wait from active agent to go [s] (NaN under SUMO's rules)",
}
#: Measures whose arm - baseline difference is a column.
DIFFERENCES = (
    "approach_delay_s",
    "approach_time_s",
    "crossings",
    "conflicts",
    "collisions",
    "mean_wait_s",
)
#: The like-for-like measure the Markdown ranks junctions by [s].
RANK_BY = "approach_delay_s"
#: Junctions listed at each end of the ranking.
TOP = 10


def junction_runs(runs: pd.DataFrame, runs_dir: Path) -> pd.DataFrame:
    """One row per finished run (``runs``: one per arm in ``param.strategy``) and junction of
    its ``junctions.parquet``: ``arm``, ``seed``, the junction's row and its approach
    measures (:func:`~gameplan_sumo.study.approaches.approach_table`)."""
    cache: NetCache = {}
    frames = []
    for row in runs.to_dict("records"):
        folder = runs_dir / str(row["key"])
        if not (folder / JUNCTIONS).is_file():
            continue
        table = pd.read_parquet(folder / JUNCTIONS).drop(columns=["node_type"])
        approaches = approach_table(folder, cache)
        table = table.merge(approaches, on="junction", how="left")
        frames.append(table.assign(arm=row["param.strategy"], seed=row["seed"]))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def junction_differences(per_run: pd.DataFrame, baseline: str, arms: Sequence[str]) -> pd.DataFrame:
    """The wide table described in the module docstring, from :func:`junction_runs`."""
    if per_run.empty:
        return pd.DataFrame()
    grouped = per_run.groupby(["junction", "arm"])
    means = grouped[list(MEASURES)].mean()
    control = grouped["control"].agg(lambda c: c.mode().iloc[0])
    node_type = grouped["node_type"].agg(lambda c: c.mode().iloc[0] if c.notna().any() else "")
    seeds = grouped["seed"].nunique()
    out = pd.DataFrame(index=sorted(per_run["junction"].unique()))
    out.index.name = "junction"
    types = node_type.unstack("arm")
    out["node_type"] = types[baseline] if baseline in types else types.bfill(axis=1).iloc[:, 0]
    for arm in arms:
        if arm not in types:
            out[f"{arm}: seeds"] = 0
            continue
        out[f"{arm}: seeds"] = seeds.xs(arm, level="arm").reindex(out.index).fillna(0).astype(int)
        out[f"{arm}: control"] = control.xs(arm, level="arm")
        if arm != baseline and (types[arm].fillna("") != out["node_type"].fillna("")).any():
            out[f"{arm}: node_type"] = types[arm]
        for m in MEASURES:
            out[f"{arm}: {m}"] = means[m].xs(arm, level="arm")
    for arm in arms:
        if arm == baseline:
            continue
        for m in DIFFERENCES:
            a, b = out.get(f"{arm}: {m}"), out.get(f"{baseline}: {m}")
            out[f"{arm} - {baseline}: {m}"] = a - b if a is not None and b is not None else np.nan
    return out.reset_index()


def junction_markdown(table: pd.DataFrame, baseline: str, arms: Sequence[str]) -> str:
    """The :data:`TOP` junctions where the first arm after the baseline loses most
    approach delay against it, and the :data:`TOP` where it gains most ("" without one)."""
    others = [a for a in arms if a != baseline]
    diff = f"{others[0]} - {baseline}: {RANK_BY}" if others else ""
    if table.empty or diff not in table or table[diff].isna().all():
        return ""
    arm = others[0]
    ranked = table.dropna(subset=[diff]).sort_values(diff)
    head = [
        "junction",
        "node type",
        f"control ({arm})",
        f"{baseline} [s]",
        f"{arm} [s]",
        f"{arm} - {baseline} [s]",
        "crossings diff",
        "conflicts diff",
    ]

    def rows(part: pd.DataFrame) -> list[str]:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for _, r in part.iterrows():
            cells = [
                str(r["junction"]),
                str(r["node_type"]),
                str(r.get(f"{arm}: control", "")),
                f"{r[f'{baseline}: {RANK_BY}']:.2f}",
                f"{r[f'{arm}: {RANK_BY}']:.2f}",
                f"{r[diff]:+.2f}",
                f"{r[f'{arm} - {baseline}: crossings']:+.1f}",
                f"{r[f'{arm} - {baseline}: conflicts']:+.1f}",
            ]
            lines.append("| " + " | ".join(cells) + " |")
        return lines

    loses = ranked[ranked[diff] > 0].iloc[::-1].head(TOP)
    gains = ranked[ranked[diff] < 0].head(TOP)
    text = [
        f"## By junction: {arm} against {baseline}",
        "",
        f"Approach delay: mean time a vehicle spends on the junction's incoming edges beyond "
        f"driving them at the speed limit [s], from SUMO's edgeData (held time included, "
        f"the same measure with and without a controller); mean over seeds, {arm} minus "
        f"{baseline}. All junctions: `compare_junctions.csv`.",
        "",
        f"Where {arm} loses most ({len(loses)} of {len(ranked)}):",
        "",
        *(rows(loses) if len(loses) else ["(none)"]),
        "",
        f"Where {arm} gains most ({len(gains)} of {len(ranked)}):",
        "",
        *(rows(gains) if len(gains) else ["(none)"]),
    ]
    return "\n".join(text) + "\n"
