"""Study: the auction strategies against SUMO's own right of way (the auctions issue's figures).

Parts (each a grid of runs on a local process pool, one simulation per process):

- ``compliance``: full compliance, the three bundled flow scenarios, every strategy, 1 h;
- ``incentive``: the crossing, 33 % aggressive, envious drivers, episodes of 4 and of 8
  vehicles (30 episodes a run) and 1 h of flow;
- ``delay``: the crossing's flow, full compliance: ``sumo`` vs ``gameplan`` concurrent and strict.

Writes, per part, ``<part>.csv`` (one row per run) and ``<part>.md`` (mean ± 95 % t-interval
across seeds) into --out, so parts can be re-measured one at a time.

    python tools/study_auctions.py --seeds 10 --out docs/results/auctions
"""

from __future__ import annotations

import argparse
import multiprocessing
import shlex
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from gameplan_sumo.config import load_scenario
from gameplan_sumo.run import prepare_run, run
from gameplan_sumo.study.stats import format_ci
from gameplan_sumo.sumo.binaries import sumo_version

ROOT = Path(__file__).resolve().parent.parent
STRATEGIES = ("gameplan", "economic", "fifo", "random", "sumo")
EPISODES = ("demand.mode=episode", "demand.episode_count=30", "demand.episode_interval_s=60")
KEEP = (
    "vehicles_departed",
    "vehicles_arrived",
    "collisions",
    "collisions_per_1000_veh",
    "deadlocks",
    "deadlocks_unresolved",
    "teleports",
    "mean_time_loss_s",
    "p95_time_loss_s",
    "auctions",
    "defections",
    "forced_releases",
    "mean_welfare",
    "welfare_efficiency",
    "time_welfare",
    "episode_collision_rate",
    "episode_deadlock_rate",
    "collisions_per_100_auctions",
    "wall_s",
)


def cells(parts: list[str]) -> list[tuple[str, str, str, tuple[str, ...]]]:
    """(part, case, scenario, overrides) for every cell of the chosen parts."""
    out = []
    if "compliance" in parts:
        for scn in ("intersection", "roundabout", "merge"):
            for st in STRATEGIES:
                out.append(("compliance", scn, scn, (f"strategy={st}", "compliance=full")))
    if "incentive" in parts:
        for case, extra in (
            ("episode, 4 vehicles", (*EPISODES, "demand.episode_vehicles=4")),
            ("episode, 8 vehicles", (*EPISODES, "demand.episode_vehicles=8")),
            ("flow, 1 h", ()),
        ):
            for st in STRATEGIES:
                out.append(
                    (
                        "incentive",
                        case,
                        "intersection",
                        (f"strategy={st}", "compliance=incentive", *extra),
                    )
                )
    if "delay" in parts:
        for case, extra in (
            ("sumo", ("strategy=sumo",)),
            ("gameplan, concurrent", ("strategy=gameplan", "concurrent=true")),
            ("gameplan, strict", ("strategy=gameplan", "concurrent=false")),
        ):
            out.append(("delay", case, "intersection", (*extra, "compliance=full")))
    return out


def one_run(job: tuple[str, str, str, tuple[str, ...], int]) -> dict:
    part, case, scenario, overrides, seed = job
    scn = load_scenario(ROOT / "scenarios" / f"{scenario}.yaml", [*overrides, f"seed={seed}"])
    with tempfile.TemporaryDirectory() as tmp:
        s = run(prepare_run(scn), Path(tmp))
    return {
        "part": part,
        "case": case,
        "scenario": scenario,
        "strategy": s["strategy"],
        "compliance": scn.compliance,
        "concurrent": scn.concurrent,
        "seed": seed,
        "step_length_s": s["step_length_s"],
        **{k: s.get(k) for k in KEEP},
    }


def table(df: pd.DataFrame, index: str, columns: dict[str, str], digits: int = 2) -> list[str]:
    """Markdown table: one row per ``index`` value, mean ± CI of each metric column."""
    lines = [
        "| " + " | ".join([index, *columns.values()]) + " |",
        "|" + "---|" * (len(columns) + 1),
    ]
    for key, g in df.groupby(index, sort=False):
        cells_ = [format_ci(g[c].astype(float), digits) for c in columns]
        lines.append("| " + " | ".join([str(key), *cells_]) + " |")
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--parts", nargs="+", default=["compliance", "incentive", "delay"])
    ap.add_argument("--compliance-seeds", type=int, default=5)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results" / "auctions")
    args = ap.parse_args()
    jobs = [
        (p, c, s, o, seed)
        for p, c, s, o in cells(args.parts)
        for seed in range(1, (args.compliance_seeds if p == "compliance" else args.seeds) + 1)
    ]
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(args.workers, mp_context=ctx) as pool:
        df = pd.DataFrame(list(pool.map(one_run, jobs, chunksize=1)))
    args.out.mkdir(parents=True, exist_ok=True)
    how = (
        f"Measured with `{shlex.join(['python', *sys.argv])}`; SUMO {sumo_version()} (PyPI wheels), "
        f"libsumo, step {df['step_length_s'].iloc[0]} s, bundled scenarios at their defaults "
        "(33 % aggressive, moderate flows) plus the overrides named. Mean ± 95 % t-interval "
        "across seeds; collisions are unique pairs from SUMO's collision check."
    )
    for part in args.parts:
        d = df[df["part"] == part]
        d.to_csv(args.out / f"{part}.csv", index=False)
        lines = REPORTS[part](d, args) + ["", how, ""]
        (args.out / f"{part}.md").write_text("\n".join(lines), encoding="utf-8")
        print("\n".join(lines))
    return 0


def report_compliance(d: pd.DataFrame, args: argparse.Namespace) -> list[str]:
    d = d.assign(cell=d["case"] + " / " + d["strategy"])
    return [f"## Full compliance, 1 h of flow, seeds 1-{args.compliance_seeds}", ""] + table(
        d,
        "cell",
        {
            "collisions": "collisions",
            "deadlocks_unresolved": "unresolved deadlocks",
            "deadlocks": "deadlocks",
            "forced_releases": "watchdog releases",
            "mean_time_loss_s": "mean time loss [s]",
        },
    )


def report_incentive(d: pd.DataFrame, args: argparse.Namespace) -> list[str]:
    lines = [f"## Crossing, 33 % aggressive, envious drivers, seeds 1-{args.seeds}", ""]
    for case, g in d.groupby("case", sort=False):
        cols = (
            {
                "episode_collision_rate": "episodes with a collision",
                "episode_deadlock_rate": "episodes with a deadlock",
            }
            if case.startswith("episode")
            else {}
        )
        cols.update(
            {
                "collisions_per_1000_veh": "collisions /1000 veh",
                "collisions_per_100_auctions": "collisions /100 auctions",
                "deadlocks": "deadlocks",
                "defections": "defections",
                "time_welfare": "welfare (v/t per vehicle)",
                "welfare_efficiency": "welfare efficiency",
                "mean_welfare": "welfare per auction",
                "mean_time_loss_s": "mean time loss [s]",
            }
        )
        lines += [f"### {case}", ""] + table(g, "strategy", cols, 3) + [""]
    return lines


def report_delay(d: pd.DataFrame, args: argparse.Namespace) -> list[str]:
    return [f"## Delay: crossing flow, full compliance, seeds 1-{args.seeds}", ""] + table(
        d,
        "case",
        {
            "mean_time_loss_s": "mean time loss [s]",
            "p95_time_loss_s": "p95 time loss [s]",
            "vehicles_arrived": "vehicles arrived",
            "collisions": "collisions",
        },
    )


REPORTS = {"compliance": report_compliance, "incentive": report_incentive, "delay": report_delay}


if __name__ == "__main__":
    sys.exit(main())
