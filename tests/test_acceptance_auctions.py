"""Auctions-issue acceptance over many seeds (slow: ``pytest -m slow``; figures: scenarios/sweeps/auctions.yaml)."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = [pytest.mark.sumo, pytest.mark.slow]


@pytest.mark.parametrize("network", ["intersection", "roundabout", "merge"])
def test_full_compliance_one_hour_five_seeds(simulate, network):
    for strategy in ("gameplan", "economic", "fifo", "random"):
        for seed in range(1, 6):
            s, _ = simulate(network, f"strategy={strategy}", f"seed={seed}", "compliance=full")
            assert s.collisions == 0, f"{network} {strategy} seed {seed}: controller bug"
            assert s.deadlocks_unresolved == 0, f"{network} {strategy} seed {seed}"


def test_gameplan_collides_least_in_flow_with_envious_drivers(simulate):
    rates = {}
    for strategy in ("gameplan", "economic", "fifo", "random"):
        rates[strategy] = np.mean(
            [
                simulate(
                    "intersection", f"strategy={strategy}", f"seed={seed}", "compliance=incentive"
                )[0].collisions_per_1000_veh
                for seed in range(1, 11)
            ]
        )
    assert rates["gameplan"] < min(v for k, v in rates.items() if k != "gameplan"), rates
