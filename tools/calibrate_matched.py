"""Calibrate the matched-compliance SUMO baseline (``drivers.sumo_rule_breaking``) from
controlled runs on calibration seeds (never a study's evaluation seeds).

Runs SCENARIO (with ``--set`` overrides, e.g. one factorial cell) under each controlled
``--strategies`` arm (``gameplan@max-speed-ratio``: GamePlan with that profile) with
``compliance: incentive`` on ``--seeds``, one run at a time, notes
which vehicles defected (the controller's ``defected`` junction entries), and prints per
class r_c = distinct defectors of class c / departed drivers of class c, pooled over every
run (``gameplan_sumo/drivers/matching.py`` says why per vehicle and per class), and the
``--set`` that gives the matched baseline. ``--out FILE`` also writes them as JSON with the
command, the commit, and per class the counts behind each rate (distinct defectors, departed
drivers) with the rate's 95 % Clopper-Pearson interval.

    python tools/calibrate_matched.py intersection --set demand.mode=episode \\
        --strategies gameplan,fifo,random --seeds 101 102 103 --out matched.json
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd

from gameplan_sumo.config import load_scenario
from gameplan_sumo.drivers.matching import matched_rates
from gameplan_sumo.run import prepare_run, run
from gameplan_sumo.run.loop import in_process_controller
from gameplan_sumo.study.stats import clopper_pearson


def defectors_of_run(scenario: str, overrides: list[str], out: Path) -> tuple[pd.DataFrame, set]:
    """One controlled run: its ground truth per vehicle and the vehicles that defected."""
    built = []

    def keep(name, ctx):
        built.append(in_process_controller(name, ctx))
        return built[-1]

    run(prepare_run(load_scenario(scenario, overrides)), out, make_controller=keep)
    entries = built[0].events.entries if built and built[0] is not None else []
    vehicles = pd.read_parquet(out / "vehicles.parquet")
    return vehicles, {e.vehicle for e in entries if e.how == "defected"}


def class_counts(
    vehicles: pd.DataFrame, defectors: set, rates: dict[str, float]
) -> dict[str, dict]:
    """Per class of ``rates``: distinct defectors k, departed drivers n and the 95 %
    Clopper-Pearson interval of k / n (the counts ``matched_rates`` divides)."""
    v = vehicles[vehicles["departed"].astype(bool) & vehicles["driver_class"].notna()]
    ids = v["run"].astype(str) + "/" + v["vehicle_id"].astype(str)
    out = {}
    for cls, rate in rates.items():
        mine = ids[(v["driver_class"] == cls).to_numpy()]
        k, n = int(mine.isin(defectors).sum()), len(mine)
        if round(k / n, 6) != rate:
            raise RuntimeError(f"class {cls}: {k} / {n} is not the rate {rate}")
        low, high = clopper_pearson(k, n)
        out[cls] = {"defectors": k, "departed": n, "ci95": [round(low, 6), round(high, 6)]}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument(
        "--strategies",
        default="gameplan,gameplan@max-speed-ratio,oracle,fifo,random,economic",
        help="controlled arms, comma-separated; STRATEGY@PROFILE sets behavior.profile",
    )
    ap.add_argument("--seeds", type=int, nargs="+", default=[101, 102, 103, 104, 105])
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    frames, defectors = [], set()
    with tempfile.TemporaryDirectory(prefix="calibrate-matched-") as tmp:
        for arm in args.strategies.split(","):
            strategy, _, profile = arm.partition("@")
            for seed in args.seeds:
                tag = f"{arm}-{seed}"
                overrides = [
                    *args.overrides,
                    *([f"behavior.profile={profile}"] if profile else []),
                    f"strategy={strategy}",
                    "compliance=incentive",
                    f"seed={seed}",
                ]
                vehicles, broke = defectors_of_run(args.scenario, overrides, Path(tmp) / tag)
                frames.append(vehicles.assign(run=tag))
                defectors |= {f"{tag}/{v}" for v in broke}
                print(f"{tag}: {len(broke)} defectors", file=sys.stderr)
    stacked = pd.concat(frames, ignore_index=True)
    rates = matched_rates(stacked, defectors)
    flow = "{" + ", ".join(f"{c}: {r:g}" for c, r in rates.items()) + "}"
    print(json.dumps(rates))
    print(f"--set 'strategy=sumo' --set 'drivers.sumo_rule_breaking={flow}'")
    if args.out:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False
        ).stdout.strip()
        record = {
            "rates": rates,
            "counts": class_counts(stacked, defectors, rates),
            "commit": commit,
            "command": shlex.join(["python", *sys.argv]),
            "runs": len(frames),
        }
        args.out.write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
