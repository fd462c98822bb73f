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


def test_styles_are_noisy_evidence_not_a_readout():
    from gameplan_sumo.drivers.population import PARAM_BOUNDS, individualise

    base = draw_drivers(4000, np.random.default_rng(2), aggressive_share=0.33)
    noisy = individualise(base, np.random.default_rng(5), style_noise=0.1)
    assert [d.valuation for d in noisy] == [d.valuation for d in base], "valuations untouched"
    for d in noisy:
        for name, value in d.vtype_params.items():
            lo, hi = PARAM_BOUNDS[name]
            assert lo <= value <= hi, name
    # speed factor no longer reads the class out: the class ranges overlap
    sf = {
        cls: np.array([d.vtype_params["speedFactor"] for d in noisy if d.driver_class == cls])
        for cls in ("conservative", "aggressive")
    }
    assert sf["conservative"].max() > sf["aggressive"].min()
    # ... and at one valuation, drivers differ
    same_v = [d for d in individualise([base[0]] * 50, np.random.default_rng(9), 0.1)]
    assert len({d.vtype_params["tau"] for d in same_v}) > 40


def test_strategic_drivers_are_conservative_ones():
    from gameplan_sumo.drivers.population import individualise

    base = draw_drivers(2000, np.random.default_rng(4), aggressive_share=0.4)
    drivers = individualise(base, np.random.default_rng(1), strategic_share=0.5)
    strategic = [d for d in drivers if d.strategic]
    assert strategic and not any(d.aggressive for d in strategic)
    share = len(strategic) / sum(not d.aggressive for d in drivers)
    assert share == pytest.approx(0.5, abs=0.05)
