"""Replication statistics: intervals across seeds that respect what a metric is, and paired
tests on common seeds.

- rates of episodes (k of n episodes had a collision): Wilson score interval on the pooled
  episodes, never outside [0, 1];
- counts (collisions, deadlocks, defections per run) and counts per exposure (collisions per
  1000 vehicles): exact Poisson (Garwood) interval on the pooled count, never below 0;
- continuous figures (time loss, welfare): t-interval of the mean across seeds, or where
  that leaves the figure's range (time loss below 0, a ratio above 1) the percentile
  bootstrap of the mean, which stays inside it.

Every strategy of a sweep cell runs on the same seeds (the same demand and drivers), so
strategies are compared pairwise per seed: Wilcoxon signed-rank on the per-seed
differences, Holm-corrected across the comparisons of one family (``holm_family``: a
study's whole family, every cell and metric at once). Rare counts (collisions) are also
compared by an exact conditional test with a rate-ratio interval (``rate_ratio``), and
episode rates have an exact Clopper-Pearson interval (``clopper_pearson``) beside Wilson's.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95


@dataclass(frozen=True)
class Estimate:
    """A figure across seeds: its mean, a 95 % interval, how many seeds, and how."""

    mean: float
    ci_low: float
    ci_high: float
    #: Seeds (replications) behind the figure.
    n: int
    #: ``t`` (t-interval of the mean), ``wilson`` (pooled episodes), ``poisson`` (pooled counts).
    method: str

    def format(self, digits: int = 2) -> str:
        """``mean [low, high]`` for a table cell (``mean`` alone with a single seed)."""
        if math.isnan(self.mean):
            return "n/a"
        if math.isnan(self.ci_low):
            return f"{self.mean:.{digits}f}"
        return f"{self.mean:.{digits}f} [{self.ci_low:.{digits}f}, {self.ci_high:.{digits}f}]"


def _finite(values: Iterable[float]) -> np.ndarray:
    x = np.asarray(list(values), dtype=float)
    return x[~np.isnan(x)]


def mean_ci(values: Iterable[float], confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Mean and half-width of its two-sided t confidence interval (NaN half-width for n < 2).

    Use across replications (seeds), never across vehicles of one run.
    """
    x = _finite(values)
    if len(x) == 0:
        return math.nan, math.nan
    mean = float(x.mean())
    if len(x) < 2:
        return mean, math.nan
    sem = float(x.std(ddof=1)) / math.sqrt(len(x))
    return mean, float(stats.t.ppf(0.5 + confidence / 2, len(x) - 1)) * sem


def t_estimate(values: Iterable[float]) -> Estimate:
    """Mean across seeds with its t-interval."""
    x = _finite(values)
    mean, half = mean_ci(x)
    return Estimate(mean, mean - half, mean + half, len(x), "t")


#: Bootstrap resamples, and the fixed seed that makes a report the same every time.
BOOTSTRAP_RESAMPLES = 4000
BOOTSTRAP_SEED = 20241


def bounded_estimate(values: Iterable[float], low: float, high: float) -> Estimate:
    """Mean across seeds with its t-interval, or, where that interval leaves the metric's
    range [low, high] (time loss below 0, a ratio above 1), the percentile bootstrap
    interval of the mean (the mean of values in range stays in range); method
    ``bootstrap`` then."""
    e = t_estimate(values)
    if math.isnan(e.ci_low) or (e.ci_low >= low and e.ci_high <= high):
        return e
    x = _finite(values)
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    means = x[rng.integers(0, len(x), size=(BOOTSTRAP_RESAMPLES, len(x)))].mean(axis=1)
    alpha = (1 - CONFIDENCE) / 2
    lo, hi = np.quantile(means, [alpha, 1 - alpha])
    return Estimate(e.mean, max(low, float(lo)), min(high, float(hi)), e.n, "bootstrap")


def wilson_interval(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a proportion k / n (inside [0, 1]; (nan, nan) for n = 0)."""
    if n <= 0:
        return math.nan, math.nan
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    low = 0.0 if k <= 0 else min(p, max(0.0, centre - half))
    high = 1.0 if k >= n else max(p, min(1.0, centre + half))
    return low, high


def proportion_estimate(successes: Sequence[float], trials: Sequence[float]) -> Estimate:
    """Pooled proportion over seeds (e.g. episodes with a collision / episodes)."""
    k, n = float(np.nansum(successes)), float(np.nansum(trials))
    seeds = int(np.sum(~np.isnan(np.asarray(trials, dtype=float))))
    if n <= 0:
        return Estimate(math.nan, math.nan, math.nan, seeds, "wilson")
    low, high = wilson_interval(round(k), round(n))
    return Estimate(k / n, low, high, seeds, "wilson")


def poisson_interval(count: float, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Exact (Garwood) interval of a Poisson mean given an observed ``count`` (low >= 0)."""
    alpha = 1 - confidence
    low = 0.0 if count <= 0 else float(stats.chi2.ppf(alpha / 2, 2 * count)) / 2
    high = float(stats.chi2.ppf(1 - alpha / 2, 2 * (count + 1))) / 2
    return low, high


def rate_estimate(counts: Sequence[float], exposures: Sequence[float], per: float) -> Estimate:
    """Pooled count per ``per`` units of exposure (e.g. collisions per 1000 vehicles, or per
    run with exposure 1 each), with its exact Poisson interval."""
    c = np.asarray(counts, dtype=float)
    e = np.asarray(exposures, dtype=float)
    ok = ~(np.isnan(c) | np.isnan(e))
    total, exposure = float(c[ok].sum()), float(e[ok].sum())
    if exposure <= 0:
        return Estimate(math.nan, math.nan, math.nan, int(ok.sum()), "poisson")
    low, high = poisson_interval(round(total))
    scale = per / exposure
    return Estimate(total * scale, low * scale, high * scale, int(ok.sum()), "poisson")


@dataclass(frozen=True)
class PairedComparison:
    """``strategy`` minus ``baseline`` on common seeds."""

    mean_difference: float
    p_value: float
    #: Seeds present for both.
    n: int


def paired_test(strategy: dict[int, float], baseline: dict[int, float]) -> PairedComparison:
    """Wilcoxon signed-rank test of per-seed differences (seed -> value for each side).
    No difference on any seed gives p = 1; fewer than two common seeds gives p = nan."""
    seeds = sorted(s for s in strategy.keys() & baseline.keys())
    diff = np.array([strategy[s] - baseline[s] for s in seeds], dtype=float)
    diff = diff[~np.isnan(diff)]
    if len(diff) == 0:
        return PairedComparison(math.nan, math.nan, 0)
    mean = float(diff.mean())
    if len(diff) < 2:
        return PairedComparison(mean, math.nan, len(diff))
    if np.all(diff == 0):
        return PairedComparison(mean, 1.0, len(diff))
    p = float(stats.wilcoxon(diff, zero_method="zsplit").pvalue)
    return PairedComparison(mean, p, len(diff))


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm step-down adjustment of a family of p values (nan stays nan)."""
    p = np.asarray(p_values, dtype=float)
    out = np.full(len(p), math.nan)
    idx = [i for i in np.argsort(p) if not math.isnan(p[i])]
    m, running = len(idx), 0.0
    for rank, i in enumerate(idx):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out.tolist()


def holm_family(p_values: Mapping[Hashable, float]) -> dict[Hashable, float]:
    """Holm adjustment across a study's whole family of tests (every cell, metric and
    comparison at once, not within one cell): test -> adjusted p (nan stays nan)."""
    keys = list(p_values)
    return dict(zip(keys, holm([p_values[k] for k in keys]), strict=True))


def clopper_pearson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a proportion k / n ((nan, nan) for n = 0)."""
    if n <= 0:
        return math.nan, math.nan
    alpha = 1 - confidence
    low = 0.0 if k <= 0 else float(stats.beta.ppf(alpha / 2, k, n - k + 1))
    high = 1.0 if k >= n else float(stats.beta.ppf(1 - alpha / 2, k + 1, n - k))
    return low, high


@dataclass(frozen=True)
class RateRatio:
    """Rate ratio (count_a / exposure_a) / (count_b / exposure_b) of two pooled Poisson
    counts, with its exact conditional interval and two-sided p value."""

    ratio: float
    ci_low: float
    ci_high: float
    p_value: float
    count_a: int
    count_b: int

    def format(self, digits: int = 2) -> str:
        """``ratio [low, high] (p …)`` for a table cell."""
        if math.isnan(self.ratio):
            return "n/a (no events)"
        return (
            f"{self.ratio:.{digits}f} [{self.ci_low:.{digits}f}, {self.ci_high:.{digits}f}]"
            f" (p {self.p_value:.3f})"
        )


def rate_ratio(
    count_a: int,
    exposure_a: float,
    count_b: int,
    exposure_b: float,
    confidence: float = CONFIDENCE,
) -> RateRatio:
    """Exact conditional comparison of two Poisson rates (for rare counts: collisions).

    Given n = count_a + count_b events, count_a ~ Binomial(n, pi) with
    pi = exposure_a * R / (exposure_a * R + exposure_b) for rate ratio R: the two-sided
    exact binomial test of R = 1 (pi0 = exposure_a / (exposure_a + exposure_b)), and the
    Clopper-Pearson interval of pi mapped to R = pi / (1 - pi) * exposure_b / exposure_a.
    Pooled over seeds (the pairing of common seeds is not used). No event at all: ratio
    nan, interval (0, inf), p 1."""
    if exposure_a <= 0 or exposure_b <= 0:
        raise ValueError(f"exposures must be > 0, got {exposure_a} and {exposure_b}")
    a, b = round(count_a), round(count_b)
    n = a + b
    if n == 0:
        return RateRatio(math.nan, 0.0, math.inf, 1.0, a, b)
    scale = exposure_b / exposure_a
    p = float(stats.binomtest(a, n, exposure_a / (exposure_a + exposure_b)).pvalue)
    low, high = clopper_pearson(a, n, confidence)

    def to_ratio(pi: float) -> float:
        return math.inf if pi >= 1 else pi / (1 - pi) * scale

    ratio = math.inf if b == 0 else (a / exposure_a) / (b / exposure_b)
    return RateRatio(ratio, to_ratio(low), to_ratio(high), min(1.0, p), a, b)
