"""Auction strategies in real SUMO: full compliance is collision-free; defection is possible."""

from __future__ import annotations

import pandas as pd
import pytest

from gameplan_sumo.run.records import COLUMNS

pytestmark = pytest.mark.sumo

STRATEGIES = ["gameplan", "fifo", "random", "economic"]


@pytest.mark.parametrize("network", ["intersection", "roundabout", "merge"])
@pytest.mark.parametrize("strategy", STRATEGIES)
def test_full_compliance_is_collision_and_deadlock_free(simulate, network, strategy):
    summary, out = simulate(network, f"strategy={strategy}", "duration_s=300", "compliance=full")
    assert summary.collisions == 0, "a collision under full compliance is a controller bug"
    assert summary.deadlocks_unresolved == 0
    assert summary.vehicles_arrived == summary.vehicles_departed > 30
    assert summary.control.defections == 0 and summary.control.auctions > 10
    auctions = pd.read_parquet(out / "auctions.parquet")
    assert list(auctions.columns) == COLUMNS
    assert (auctions["strategy"] == strategy).all()
    assert auctions["order"].apply(len).max() >= 2, "some auctions had competition"
    assert auctions["welfare_efficiency"].between(0, 1 + 1e-9).all()


def test_envious_drivers_break_form_and_are_recorded(simulate):
    summary, out = simulate(
        "intersection",
        "strategy=fifo",
        "compliance=incentive",
        "incentive.base_rate_per_s=2.0",
        "demand.mode=episode",
        "demand.episode_vehicles=8",
        "demand.episode_count=10",
    )
    assert summary.control.defections > 0
    auctions = pd.read_parquet(out / "auctions.parquet")
    assert auctions["defections"].sum() == summary.control.defections
    assert summary.vehicles_arrived == summary.vehicles_departed == 80


def test_strict_mode_costs_time(simulate):
    common = (
        "strategy=gameplan",
        "demand.mode=episode",
        "demand.episode_vehicles=8",
        "demand.episode_count=5",
        "drivers.aggressive_share=0",
    )
    concurrent, _ = simulate("intersection", *common, "concurrent=true")
    strict, _ = simulate("intersection", *common, "concurrent=false")
    assert strict.collisions == concurrent.collisions == 0
    assert strict.trips.mean_time_loss_s > concurrent.trips.mean_time_loss_s


def test_controlled_incentive_run_is_reproducible_across_processes(tmp_path):
    """Same seed, same summary, whatever Python's per-process hash seed (set order)."""
    import json
    import subprocess
    import sys

    summaries = []
    for hash_seed in ("1", "2"):
        out = tmp_path / f"h{hash_seed}"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "gameplan_sumo.cli",
                "run",
                "intersection",
                "--quiet",
                "--strategy",
                "random",
                "--set",
                "compliance=incentive",
                "--set",
                "duration_s=600",
                "--set",
                "incentive.base_rate_per_s=0.5",
                "--out",
                str(out),
            ],
            check=True,
            env={**__import__("os").environ, "PYTHONHASHSEED": hash_seed},
            capture_output=True,
        )
        s = json.loads((out / "summary.json").read_text())
        summaries.append({k: v for k, v in s.items() if k != "wall_s"})
    assert summaries[0]["defections"] > 0
    assert summaries[0] == summaries[1]
