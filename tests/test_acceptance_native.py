"""Issue-2 acceptance over 10 seeds (slow: ``pytest -m slow``)."""

from __future__ import annotations

import pytest

pytestmark = [pytest.mark.sumo, pytest.mark.slow]


def test_native_right_of_way_over_ten_seeds(simulate):
    collided = []
    for seed in range(1, 11):
        with_aggr, _ = simulate("intersection", f"seed={seed}")
        without, _ = simulate("intersection", f"seed={seed}", "drivers.aggressive_share=0")
        assert without.collisions == 0, f"seed {seed}: conservative drivers collided"
        assert with_aggr.deadlocks == 0 and with_aggr.teleports == 0
        collided.append(with_aggr.collisions > 0)
    assert sum(collided) >= 8, f"collisions in only {sum(collided)} of 10 seeds at 33 % aggressive"
