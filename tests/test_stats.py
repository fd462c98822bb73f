"""t-based confidence intervals across seeds (pure)."""

from __future__ import annotations

import math

import pytest

from gameplan_sumo.study.stats import format_ci, mean_ci


def test_known_interval():
    # n = 4, mean 2.5, sd 1.2910, t(0.975, 3) = 3.1824 -> half-width 2.0543
    mean, half = mean_ci([1, 2, 3, 4])
    assert mean == 2.5
    assert half == pytest.approx(2.0543, abs=1e-4)


def test_degenerate_cases():
    assert math.isnan(mean_ci([5.0])[1])
    assert mean_ci([3, 3, 3]) == (3.0, 0.0)
    assert math.isnan(mean_ci([])[0])
    assert format_ci([1.0, float("nan"), 3.0]) == "2.00 ± 12.71"
    assert format_ci([7]) == "7.00"
