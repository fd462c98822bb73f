"""Driver population: hidden valuations and the styles that follow from them (pure)."""

from __future__ import annotations

import numpy as np
import pytest

from gameplan_sumo.drivers.population import AGGRESSIVE, CONSERVATIVE, draw_drivers


def test_share_is_realised_within_sampling_error():
    drivers = draw_drivers(20_000, np.random.default_rng(0), aggressive_share=0.33)
    share = np.mean([d.aggressive for d in drivers])
    assert share == pytest.approx(0.33, abs=0.01)


def test_exact_count():
    drivers = draw_drivers(8, np.random.default_rng(3), aggressive_count=2)
    assert sum(d.aggressive for d in drivers) == 2
    with pytest.raises(ValueError, match="3 aggressive drivers requested among 2"):
        draw_drivers(2, np.random.default_rng(3), aggressive_count=3)


def test_valuations_lie_in_their_class_range_and_classes_do_not_overlap():
    drivers = draw_drivers(2000, np.random.default_rng(1), aggressive_share=0.5)
    for d in drivers:
        lo, hi = (AGGRESSIVE if d.aggressive else CONSERVATIVE).valuation_range
        assert lo <= d.valuation <= hi
    assert CONSERVATIVE.valuation_range[1] < AGGRESSIVE.valuation_range[0]


def test_style_is_continuous_and_harder_with_valuation():
    low, high = AGGRESSIVE.vtype_params(0.6), AGGRESSIVE.vtype_params(1.0)
    mid = AGGRESSIVE.vtype_params(0.8)
    assert low["speedFactor"] < mid["speedFactor"] < high["speedFactor"]
    assert low["tau"] > mid["tau"] > high["tau"]
    assert low["jmIgnoreJunctionFoeProb"] < high["jmIgnoreJunctionFoeProb"]
    assert "jmIgnoreJunctionFoeProb" not in CONSERVATIVE.vtype_params(0.2)


def test_same_seed_same_drivers():
    a = draw_drivers(50, np.random.default_rng(7), aggressive_share=0.3)
    b = draw_drivers(50, np.random.default_rng(7), aggressive_share=0.3)
    assert [(d.driver_class, d.valuation) for d in a] == [(d.driver_class, d.valuation) for d in b]
