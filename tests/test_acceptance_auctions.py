"""Full compliance over many seeds (slow: ``pytest -m slow``): every collision would be a
controller failure. Which strategy does better is a study's finding (scenarios/sweeps/), not
a test's."""

from __future__ import annotations

import pytest

pytestmark = [pytest.mark.sumo, pytest.mark.slow]


@pytest.mark.parametrize("network", ["intersection", "roundabout", "merge"])
def test_full_compliance_one_hour_five_seeds(simulate, network):
    for strategy in ("gameplan", "economic", "fifo", "random"):
        for seed in range(1, 6):
            s, _ = simulate(network, f"strategy={strategy}", f"seed={seed}", "compliance=full")
            assert s.collisions == 0, f"{network} {strategy} seed {seed}: controller bug"
            assert s.deadlocks_unresolved == 0, f"{network} {strategy} seed {seed}"
