"""Exact statistics for rare counts and Holm across a study's whole family, against known
values (pure)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from gameplan_sumo.study.stats import clopper_pearson, holm, holm_family, rate_ratio


def test_clopper_pearson_known_values():
    assert clopper_pearson(2, 10) == pytest.approx((0.025211, 0.556095), abs=1e-6)
    assert clopper_pearson(0, 10) == pytest.approx((0.0, 1 - 0.025 ** (1 / 10)))
    assert clopper_pearson(10, 10) == pytest.approx((0.025 ** (1 / 10), 1.0))
    assert all(math.isnan(x) for x in clopper_pearson(0, 0))


def test_rate_ratio_of_the_issues_flow_collisions():
    """GamePlan 2 against FIFO 8 collisions on equal exposure (issue 19): 0.25 [0.03, 1.25],
    the Clopper-Pearson limits of 2 of 10 (0.025211, 0.556095) mapped by pi / (1 - pi)."""
    rr = rate_ratio(2, 1.0, 8, 1.0)
    assert rr.ratio == 0.25
    assert (rr.ci_low, rr.ci_high) == pytest.approx((0.025863, 1.252735), abs=1e-5)
    assert rr.p_value == pytest.approx(0.109375)  # 2 * P(Binomial(10, 1/2) <= 2) = 112/1024
    assert rr.format() == "0.25 [0.03, 1.25] (p 0.109)"


def test_rate_ratio_with_unequal_exposures_is_the_conditional_binomial():
    rr = rate_ratio(3, 2000.0, 12, 1000.0)  # 1.5 against 12 per 1000
    assert rr.ratio == pytest.approx(0.125)
    pi_low, pi_high = clopper_pearson(3, 15)
    assert rr.ci_low == pytest.approx(pi_low / (1 - pi_low) * 0.5)
    assert rr.ci_high == pytest.approx(pi_high / (1 - pi_high) * 0.5)
    assert rr.p_value == pytest.approx(stats.binomtest(3, 15, 2 / 3).pvalue)
    assert rr.p_value < 0.001


def test_rate_ratio_edge_cases():
    none = rate_ratio(0, 5.0, 0, 5.0)
    assert math.isnan(none.ratio) and (none.ci_low, none.ci_high, none.p_value) == (0, math.inf, 1)
    assert none.format() == "n/a (no events)"
    zero = rate_ratio(0, 1.0, 6, 1.0)
    assert zero.ratio == zero.ci_low == 0.0 and 0 < zero.ci_high < 1
    inf = rate_ratio(6, 1.0, 0, 1.0)
    assert inf.ratio == inf.ci_high == math.inf and inf.ci_low > 1
    with pytest.raises(ValueError, match="exposures must be > 0"):
        rate_ratio(1, 0.0, 1, 1.0)


def test_rate_ratio_interval_covers_the_true_ratio_at_least_95_percent():
    rng = np.random.default_rng(0)
    true, ea, eb = 0.5, 3.0, 2.0  # rates 1.0 and 2.0 per unit: rare counts
    covered = 0
    for _ in range(2000):
        a, b = rng.poisson(1.0 * ea), rng.poisson(2.0 * eb)
        rr = rate_ratio(a, ea, b, eb)
        covered += rr.ci_low <= true <= rr.ci_high
    assert covered / 2000 >= 0.95  # exact intervals are conservative


def test_holm_across_the_whole_family_known_values():
    family = {"a": 0.01, "b": 0.04, "c": 0.03, "d": 0.005, "e": math.nan}
    adjusted = holm_family(family)
    assert list(adjusted) == list(family)
    assert adjusted["d"] == pytest.approx(0.02)
    assert adjusted["a"] == pytest.approx(0.03)
    assert adjusted["c"] == adjusted["b"] == pytest.approx(0.06)
    assert math.isnan(adjusted["e"])


def test_a_whole_family_adjusts_more_than_one_cell_does():
    cells = {("cell1", "x"): 0.004, ("cell1", "y"): 0.2, ("cell2", "x"): 0.02, ("cell2", "y"): 0.3}
    whole = holm_family(cells)
    within = {}
    for cell in ("cell1", "cell2"):
        keys = [k for k in cells if k[0] == cell]
        within.update(zip(keys, holm([cells[k] for k in keys]), strict=True))
    assert all(whole[k] >= within[k] for k in cells)
    assert within[("cell2", "x")] < 0.05 <= whole[("cell2", "x")]  # significance lost
