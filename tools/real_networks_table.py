"""Issue 17's acceptance table of a real-networks sweep: per network and signals setting, each
strategy's arrivals, total delay, mean time loss, collisions at controlled junctions,
unresolved deadlocks and refused commands (means over seeds with 95 % t-intervals), and the
paired per-seed ratios of GamePlan (and FIFO) to SUMO's own rules, checked against the
acceptance bounds (arrivals >= 0.97, mean time loss <= 1.10, no controlled collision, no
unresolved deadlock).

    python tools/real_networks_table.py docs/results/real-networks > table.md

Reads OUT/runs.parquet (a finished or resumed sweep of scenarios/sweeps/real-networks.yaml).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

KEYS = ["block", "param.signals"]
FIGURES = {
    "vehicles_arrived": "arrived",
    "total_delay_veh_h": "total delay [veh h]",
    "mean_time_loss_s": "mean time loss [s]",
    "collisions_controlled": "collisions at controlled junctions",
    "deadlocks_unresolved": "unresolved deadlocks",
    "refused_commands": "refused commands",
}


def interval(values: pd.Series) -> str:
    """``mean [low, high]`` (95 % t-interval across seeds; the mean alone for one seed)."""
    v = values.dropna().to_numpy(float)
    if not len(v):
        return "n/a"
    mean = v.mean()
    if len(v) < 2 or np.allclose(v, mean):
        return f"{mean:.3g}"
    half = stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / np.sqrt(len(v))
    return f"{mean:.3g} [{mean - half:.3g}, {mean + half:.3g}]"


def paired_ratio(runs: pd.DataFrame, metric: str, strategy: str) -> pd.Series:
    """Per seed: ``strategy``'s ``metric`` over SUMO's rules' on the same seed."""
    wide = runs.pivot_table(index="seed", columns="param.strategy", values=metric)
    if strategy not in wide or "sumo" not in wide:
        return pd.Series(dtype=float)
    return (wide[strategy] / wide["sumo"]).replace([np.inf, -np.inf], np.nan)


def table(runs: pd.DataFrame) -> str:
    done = runs[runs["status"] == "done"] if "status" in runs else runs
    lines = []
    for (net, signals), cell in done.groupby(KEYS, sort=False):
        lines += [f"### {net}, signals {signals}", ""]
        strategies = list(dict.fromkeys(cell["param.strategy"]))
        lines.append("| figure | " + " | ".join(strategies) + " |")
        lines.append("|---|" + "---|" * len(strategies))
        for key, label in FIGURES.items():
            if key not in cell:
                continue
            row = [interval(cell[cell["param.strategy"] == s][key]) for s in strategies]
            lines.append(f"| {label} | " + " | ".join(row) + " |")
        for s in strategies:
            if s == "sumo":
                continue
            arrived = paired_ratio(cell, "vehicles_arrived", s)
            loss = paired_ratio(cell, "mean_time_loss_s", s)
            delay = paired_ratio(cell, "total_delay_veh_h", s)
            ok_arrived = arrived.mean() >= 0.97
            ok_loss = loss.mean() <= 1.10
            mine = cell[cell["param.strategy"] == s]
            known = "collisions_controlled" in mine
            ok_safe = mine["collisions_controlled"].sum() == 0 if known else None
            ok_locks = mine["deadlocks_unresolved"].sum() == 0
            verdict = ", ".join(
                f"{name} {'n/a' if ok is None else 'yes' if ok else 'NO'}"
                for name, ok in (
                    ("arrivals >= 97 %", ok_arrived),
                    ("time loss <= 1.10x", ok_loss),
                    ("no controlled collision", ok_safe),
                    ("no unresolved deadlock", ok_locks),
                )
            )
            lines.append("")
            lines.append(
                f"{s} / sumo, paired by seed (n = {arrived.notna().sum()}): arrivals "
                f"{interval(arrived)}, mean time loss {interval(loss)}, total delay "
                f"{interval(delay)}. Acceptance: {verdict}."
            )
        lines.append("")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="the sweep's folder (holds runs.parquet)")
    args = parser.parse_args()
    print(table(pd.read_parquet(args.out / "runs.parquet")))


if __name__ == "__main__":
    main()
