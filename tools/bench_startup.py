"""What the command line costs before it does any work: CPU time of short commands.

    python tools/bench_startup.py [--repeats 5] [--scenario intersection]

Runs ``gameplan-sumo --help`` and ``gameplan-sumo validate SCENARIO`` (through
``python -m gameplan_sumo.cli``) each ``--repeats`` times in a fresh interpreter and prints
the median CPU time [s] (user + system, including the SUMO option check that ``validate``
starts), and the cumulative ``python -X importtime`` figure of ``import gameplan_sumo.cli``
[s]. Issue 21's target: 0.5 s of CPU for both commands.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys


def cpu_s(args: list[str]) -> float:
    """CPU time [s] (user + system) of ``args`` and the processes it waited for."""
    script = (
        "import resource, subprocess, sys\n"
        "proc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL)\n"
        "assert proc.returncode == 0, proc.returncode\n"
        "r = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
        "print(r.ru_utime + r.ru_stime)\n"
    )
    out = subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed: {out.stderr[-500:]}")
    return float(out.stdout)


def import_s(module: str) -> float:
    """The cumulative ``-X importtime`` of ``module`` [s] in a fresh interpreter."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", f"import {module}"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    for line in proc.stderr.splitlines():
        match = re.match(r"import time:\s+\d+ \|\s+(\d+) \| " + re.escape(module) + r"$", line)
        if match:
            return int(match.group(1)) / 1e6
    raise SystemExit(f"no importtime line for {module}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--scenario", default="intersection")
    args = parser.parse_args()
    cli = [sys.executable, "-m", "gameplan_sumo.cli"]
    commands = {"--help": [*cli, "--help"], "validate": [*cli, "validate", args.scenario]}
    for name, command in commands.items():
        times = [cpu_s(command) for _ in range(args.repeats)]
        print(f"{name:<10} cpu_s median {statistics.median(times):.2f}  (min {min(times):.2f})")
    imports = [import_s("gameplan_sumo.cli") for _ in range(args.repeats)]
    print(
        f"import gameplan_sumo.cli  importtime_s median {statistics.median(imports):.2f}"
        f"  (min {min(imports):.2f})"
    )


if __name__ == "__main__":
    main()
