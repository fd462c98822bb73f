"""Intervals across seeds and paired tests (pure)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from gameplan_sumo.study.stats import (
    holm,
    mean_ci,
    paired_test,
    poisson_interval,
    proportion_estimate,
    rate_estimate,
    t_estimate,
    wilson_interval,
)


def test_known_t_interval():
    # n = 4, mean 2.5, sd 1.2910, t(0.975, 3) = 3.1824 -> half-width 2.0543
    mean, half = mean_ci([1, 2, 3, 4])
    assert mean == 2.5
    assert half == pytest.approx(2.0543, abs=1e-4)
    e = t_estimate([1, 2, 3, 4, float("nan")])
    assert (e.n, e.method) == (4, "t") and e.ci_low == pytest.approx(2.5 - 2.0543, abs=1e-4)


def test_degenerate_cases():
    assert math.isnan(mean_ci([5.0])[1])
    assert mean_ci([3, 3, 3]) == (3.0, 0.0)
    assert math.isnan(mean_ci([])[0])
    assert t_estimate([7]).format() == "7.00"


def test_known_exact_intervals():
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson_interval(10, 10)[1] == 1.0
    assert poisson_interval(0) == pytest.approx((0.0, 3.6889), abs=1e-4)
    assert poisson_interval(1) == pytest.approx((0.0253, 5.5716), abs=1e-4)


def test_rare_events_never_get_an_interval_below_zero():
    # 0 collisions in 300 episodes: the share is 0 but the interval is not "0.00 ± 0.00"
    e = proportion_estimate([0] * 10, [30] * 10)
    assert e.mean == 0 and e.ci_low == 0 and 0 < e.ci_high < 0.02 and e.n == 10
    r = rate_estimate([0, 1, 0], [1000, 1000, 1000], per=1000)
    assert r.ci_low >= 0 and r.mean == pytest.approx(1 / 3) and r.ci_high > 1


@given(
    st.lists(st.integers(0, 30), min_size=1, max_size=20),
    st.integers(1, 40),
)
def test_intervals_stay_in_range(counts, trials):
    counts = [min(c, trials) for c in counts]
    p = proportion_estimate(counts, [trials] * len(counts))
    assert 0 <= p.ci_low <= p.mean <= p.ci_high <= 1
    r = rate_estimate(counts, [trials] * len(counts), per=1000)
    assert 0 <= r.ci_low <= r.mean <= r.ci_high


def test_holm_adjustment():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    adjusted = holm([0.2, float("nan"), 0.001])
    assert adjusted[0] == pytest.approx(0.2) and math.isnan(adjusted[1])


def test_paired_test_on_common_seeds():
    base = {s: float(s) for s in range(1, 11)}
    assert paired_test(dict(base), base).p_value == 1.0
    worse = {s: v + 1.0 + 0.1 * s for s, v in base.items()}
    c = paired_test(worse, base)
    assert c.n == 10 and c.mean_difference > 1 and c.p_value < 0.01
    partial = paired_test({1: 2.0, 2: 3.0, 99: 5.0}, base)
    assert partial.n == 2, "only seeds both sides ran count"
