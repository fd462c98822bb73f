"""What SUMO's SSM device (surrogate safety: TTC, PET for every vehicle) costs per run.

    python tools/bench_ssm.py [--repeats 3] [--scenario intersection]

Runs the scenario (1 simulated hour by default) under ``sumo`` and ``gameplan``, with and
without the device, one run after another in this process, and prints the median wall
time of each and the ratio with / without. Also times the crossing's default ``compare``
(strategies sumo, gameplan, seeds 1..5, local pool of 2 processes) with ``--compare``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from gameplan_sumo.config import load_scenario
from gameplan_sumo.run import prepare_run, run


def wall(scenario: str, strategy: str, ssm: bool, folder: Path) -> float:
    prep = prepare_run(load_scenario(scenario, [f"strategy={strategy}"]), ssm=ssm)
    started = time.perf_counter()
    run(prep, folder / f"{strategy}-{ssm}")
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scenario", default="intersection")
    parser.add_argument("--compare", action="store_true", help="also time the default compare")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for strategy in ("sumo", "gameplan"):
            times = {
                ssm: statistics.median(
                    wall(args.scenario, strategy, ssm, Path(tmp)) for _ in range(args.repeats)
                )
                for ssm in (False, True)
            }
            print(
                f"{args.scenario} {strategy:<9} without SSM {times[False]:6.2f} s   "
                f"with SSM {times[True]:6.2f} s   ratio {times[True] / times[False]:.2f}"
            )
        if args.compare:
            from gameplan_sumo.study.compare import compare_sweep, run_compare
            from gameplan_sumo.study.pool import local_executor

            started = time.perf_counter()
            sweep = compare_sweep(args.scenario, ["sumo", "gameplan"], 5)
            run_compare(sweep, Path(tmp) / "compare", local_executor(2))
            print(
                f"compare {args.scenario} (5 seeds, 2 workers): {time.perf_counter() - started:.1f} s"
            )


if __name__ == "__main__":
    main()
