"""Study: collisions under SUMO's own right of way (no controller) vs the aggressive share.

Runs every (network, aggressive share, seed) of the bundled flow scenarios for one
simulated hour on a local process pool, and writes a Markdown table of collisions per
1000 vehicles (mean ± 95 % t-interval across seeds) plus the tidy per-run CSV.

    python tools/study_native.py --seeds 10 --out docs/results/native_right_of_way
"""

from __future__ import annotations

import argparse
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
CASES = [  # (label, scenario file, network override)
    ("crossing, right_before_left", "intersection", "intersection"),
    ("crossing, allway_stop", "intersection", "intersection_allway_stop"),
    ("crossing, priority", "intersection", "intersection_priority"),
    ("roundabout", "roundabout", "roundabout"),
    ("merge (zipper)", "merge", "merge"),
]
SHARES = (0.0, 0.2, 0.33, 0.5)


def one_run(job: tuple[str, str, str, float, int]) -> dict:
    label, scenario, network, share, seed = job
    scn = load_scenario(
        ROOT / "scenarios" / f"{scenario}.yaml",
        [f"network={network}", f"drivers.aggressive_share={share}", f"seed={seed}"],
    )
    with tempfile.TemporaryDirectory() as tmp:
        s = run(prepare_run(scn), Path(tmp))
    keep = (
        "vehicles_departed",
        "vehicles_arrived",
        "collisions",
        "collisions_junction",
        "collisions_per_1000_veh",
        "deadlocks",
        "teleports",
        "mean_time_loss_s",
        "wall_s",
    )
    return {
        "case": label,
        "network": network,
        "aggressive_share": share,
        "seed": seed,
        **{k: s[k] for k in keep},
        "step_length_s": s["step_length_s"],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results" / "native_right_of_way")
    args = ap.parse_args()
    jobs = [
        (label, scn, net, share, seed)
        for label, scn, net in CASES
        for share in SHARES
        for seed in range(1, args.seeds + 1)
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(one_run, jobs))
    df = pd.DataFrame(rows)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.out.with_suffix(".csv"), index=False)
    table = df.pivot_table(
        index="case",
        columns="aggressive_share",
        values="collisions_per_1000_veh",
        aggfunc=format_ci,
        sort=False,
    )
    header = "| network | " + " | ".join(f"{s:.0%} aggressive" for s in SHARES) + " |"
    lines = [
        "# Collisions per 1000 vehicles under SUMO's own right of way (no controller)",
        "",
        f"Measured with `{shlex.join(['python', *sys.argv])}`: bundled flow scenarios "
        f"(`scenarios/intersection.yaml`, `roundabout.yaml`, `merge.yaml`), 1 simulated hour of "
        f"Poisson demand plus drain, step length {df['step_length_s'].iloc[0]} s, seeds 1–{args.seeds}, "
        f"SUMO {sumo_version()} (PyPI wheels), libsumo. Collisions are unique vehicle pairs from "
        "SUMO's collision check (`--collision.check-junctions`), mean ± 95 % t-interval across seeds.",
        "",
        header,
        "|" + "---|" * (len(SHARES) + 1),
    ]
    for case, row in table.iterrows():
        lines.append(f"| {case} | " + " | ".join(row[s] for s in SHARES) + " |")
    veh = df.groupby("case", sort=False)["vehicles_departed"].mean()
    lines += [
        "",
        "Vehicles per run (mean): " + ", ".join(f"{c}: {v:.0f}" for c, v in veh.items()) + ".",
        f"Deadlocks detected: {int(df['deadlocks'].sum())}; teleports: {int(df['teleports'].sum())}; "
        f"median wall time per run: {df['wall_s'].median():.2f} s.",
        "",
    ]
    args.out.with_suffix(".md").write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
