"""Benchmark: the sweep machinery on the smoke sweep, measured in one run.

- speedup of 2 local workers over 1 (target >= 1.7 on 2 cores);
- per-run overhead of the sweep (processes, run folders, result tables) over bare
  ``run`` calls made one after another in this process.

Medians over --repeat repetitions. Last line: ``speedup=<float>``.

    python tools/bench_sweep.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from gameplan_sumo.config import load_scenario
from gameplan_sumo.config.sweep_file import load_sweep
from gameplan_sumo.run import prepare_run, run
from gameplan_sumo.study.pool import local_executor
from gameplan_sumo.study.sweep import run_sweep

SMOKE = Path(__file__).resolve().parent.parent / "scenarios" / "sweeps" / "smoke.yaml"


def timed_sweep(workers: int) -> float:
    sweep = load_sweep(SMOKE)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        table = run_sweep(sweep, Path(tmp), local_executor(workers))
        elapsed = time.perf_counter() - t0
    assert (table["status"] == "done").all()
    return elapsed


def timed_bare() -> float:
    sweep = load_sweep(SMOKE)
    t0 = time.perf_counter()
    for spec in sweep.runs:
        with tempfile.TemporaryDirectory() as tmp:
            run(prepare_run(load_scenario(spec.base, spec.overrides())), Path(tmp))
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n = len(load_sweep(SMOKE).runs)
    bare, one, two = [], [], []
    for _ in range(args.repeat):
        bare.append(timed_bare())
        one.append(timed_sweep(1))
        two.append(timed_sweep(2))
    b, t1, t2 = (statistics.median(x) for x in (bare, one, two))
    print(f"smoke sweep: {n} runs, medians of {args.repeat} repetitions")
    print(f"  bare run() calls, in process : {b:7.2f} s  ({b / n:.3f} s per run)")
    print(
        f"  sweep, 1 worker               : {t1:7.2f} s  (overhead {(t1 - b) / n:+.3f} s per run)"
    )
    print(f"  sweep, 2 workers              : {t2:7.2f} s")
    print(f"speedup={t1 / t2:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
