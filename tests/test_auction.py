"""The position auction's properties, property-based (pure, no SUMO)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gameplan_sumo.behavior import rank_descending
from gameplan_sumo.control.auction import (
    position_payments,
    run_auction,
    slot_qualities,
    utilities,
    welfare,
)

valuation = st.floats(min_value=0.0, max_value=100.0, allow_nan=False, allow_infinity=False)


def test_worked_payment_vector():
    # docs/algorithms.md: alpha = (0.5, 0.3, 0.1), bids (10, 8, 5, 2) -> payments (2.8, 1.2, 0.2)
    np.testing.assert_allclose(position_payments([10, 8, 5, 2], [0.5, 0.3, 0.1]), [2.8, 1.2, 0.2])


def test_highest_bid_moves_first_and_slots_decrease():
    result = run_auction({"a": 0.2, "b": 0.9, "c": 0.5}, np.random.default_rng(0))
    assert result.order == ("b", "c", "a")
    assert list(result.slot_quality) == [1.0, 0.5, 1 / 3]
    assert result.turn_of("a") == 2


@given(
    st.dictionaries(st.text(min_size=1, max_size=4), valuation, max_size=12),
    st.integers(0, 2**32 - 1),
)
def test_orders_are_permutations_and_payments_are_bounded(bids, seed):
    result = run_auction(bids, np.random.default_rng(seed))
    assert sorted(result.order) == sorted(bids)
    assert list(result.bids) == sorted(bids.values(), reverse=True)
    # individual rationality: nobody pays more than its bid is worth at its turn
    assert np.all(result.payments <= result.bids * result.slot_quality + 1e-9)
    assert np.all(result.payments >= -1e-12)


def _utility_of(agent: str, bid: float, others: dict[str, float], v: float) -> float:
    bids = {**others, agent: bid}
    result = run_auction(bids, np.random.default_rng(0))
    return float(utilities(result, {**dict.fromkeys(bids, 0.0), agent: v})[result.turn_of(agent)])


@settings(max_examples=300)
@given(st.lists(valuation, min_size=1, max_size=7, unique=True), valuation, valuation)
def test_truthful_bidding_is_dominant(other_bids, v, deviation):
    others = {f"o{k}": b for k, b in enumerate(other_bids)}
    if v in other_bids or deviation in other_bids:
        return  # exact ties are broken at random; dominance is about strict orders
    truthful = _utility_of("me", v, others, v)
    assert _utility_of("me", deviation, others, v) <= truthful + 1e-9


@settings(max_examples=200)
@given(st.lists(valuation, min_size=1, max_size=6))
def test_allocation_by_true_bids_maximises_welfare(values):
    vals = {f"a{k}": v for k, v in enumerate(values)}
    result = run_auction(vals, np.random.default_rng(1))
    best = max(
        float(np.dot([vals[a] for a in perm], slot_qualities(len(perm))))
        for perm in itertools.permutations(vals)
    )
    assert welfare(result, vals) == pytest.approx(best, rel=1e-12, abs=1e-12)


def test_ties_are_seeded():
    bids = {"a": 1.0, "b": 1.0, "c": 1.0}
    orders = [run_auction(bids, np.random.default_rng(s)).order for s in range(20)]
    assert orders[0] == run_auction(bids, np.random.default_rng(0)).order
    assert len(set(orders)) > 1


def test_small_auctions_match_the_array_formulas_to_the_bit():
    """Auctions of up to 8 agents take a plain-Python path: same order (tie-breaks drawn
    from the same stream), same payments, bit for bit, as the numpy formulas."""
    draw = np.random.default_rng(11)
    for trial in range(2000):
        n = int(draw.integers(1, 9))
        values = draw.choice([0.0, 0.5, 2.0], n) if trial % 2 else draw.random(n) * 3
        bids = {f"v{k}": float(x) for k, x in enumerate(values)}
        seed = int(draw.integers(1 << 30))
        fast = run_auction(bids, np.random.default_rng(seed))
        rank = rank_descending(values, np.random.default_rng(seed))
        alpha = slot_qualities(n)
        assert fast.order == tuple(f"v{k}" for k in rank)
        assert fast.bids.tolist() == values[rank].tolist()
        assert fast.slot_quality.tolist() == alpha.tolist()
        assert fast.payments.tolist() == position_payments(values[rank], alpha).tolist()
