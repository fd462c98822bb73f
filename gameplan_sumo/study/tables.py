"""The figures a report shows, each with its unit and the interval that suits it, and the
tables built from a sweep's runs (numeric, one row per cell and metric).

A *cell* is one combination of block and parameters (strategy included); its rows are the
seeds. Estimates pool or average over seeds as :mod:`gameplan_sumo.study.stats` describes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd

from .stats import (
    Estimate,
    bounded_estimate,
    proportion_estimate,
    rate_estimate,
)

#: Fewer seeds than this in a cell earn a warning: its interval says little.
MIN_SEEDS = 5


@dataclass(frozen=True)
class Metric:
    """A run-level figure of ``runs.parquet`` and how to estimate it across seeds."""

    key: str
    label: str
    unit: str
    #: ``proportion`` of episodes, ``rate`` (count per exposure), ``count`` per run, ``mean``.
    kind: Literal["proportion", "rate", "count", "mean"]
    #: proportion: the column counting successes and the one counting trials; rate: the
    #: column counting events and the one giving exposure.
    numerator: str | None = None
    denominator: str | None = None
    per: float = 1.0
    #: Shown scaled (e.g. 100 for a share shown in %).
    scale: float = 1.0
    #: The range a ``mean`` figure's values lie in (its interval is kept inside it).
    bounds: tuple[float, float] = (-math.inf, math.inf)
    #: The table it is shown in (one narrow table per family).
    family: str = "other"
    #: Its endpoint class (``ENDPOINT_CLASSES``): each class is one Holm family of paired
    #: tests across a report's every cell and comparison.
    endpoint: Literal["primary", "secondary", "exploratory"] = "exploratory"

    def estimate(self, cell: pd.DataFrame) -> Estimate:
        if self.kind == "proportion":
            trials = cell[self.denominator].astype(float)
            successes = (cell[self.key].astype(float) * trials).round()
            e = proportion_estimate(successes.to_numpy(), trials.to_numpy())
        elif self.kind == "rate":
            e = rate_estimate(
                cell[self.numerator].astype(float).to_numpy(),
                cell[self.denominator].astype(float).to_numpy(),
                self.per,
            )
        elif self.kind == "count":
            values = cell[self.key].astype(float).to_numpy()
            e = rate_estimate(values, np.where(np.isnan(values), np.nan, 1.0), 1.0)
        else:
            e = bounded_estimate(cell[self.key].astype(float), *self.bounds)
        s = self.scale
        return Estimate(e.mean * s, e.ci_low * s, e.ci_high * s, e.n, e.method)

    def usable(self, runs: pd.DataFrame) -> bool:
        needed = [self.key, self.numerator, self.denominator]
        return all(c is None or c in runs for c in needed) and runs[self.key].notna().any()


SAFETY, DEADLOCKS, DELAY, ARRIVALS, BEHAVIOUR, ENERGY = (
    "safety",
    "deadlocks",
    "delay",
    "arrivals and throughput",
    "drivers and auctions",
    "stops, fuel and emissions",
)
#: The endpoint classes pre-registered for issue 19 (docs/results/factorial/README.md,
#: "Endpoints (fixed)": primary serious TTC conflicts, defections, collisions; secondary time
#: loss and throughput), and every other figure, not pre-registered. Each is its own Holm
#: family (:func:`gameplan_sumo.study.paired.comparisons`).
ENDPOINT_CLASSES = ("primary", "secondary", "exploratory")
#: The families in the order a report shows them (one narrow table each).
FAMILIES = (SAFETY, DEADLOCKS, DELAY, ARRIVALS, ENERGY, BEHAVIOUR)
NON_NEGATIVE = (0.0, math.inf)
SHARE = (0.0, 1.0)

METRICS: tuple[Metric, ...] = (
    Metric(
        "episode_collision_rate",
        "episodes with a collision",
        "%",
        "proportion",
        denominator="episodes",
        scale=100,
        family=SAFETY,
    ),
    Metric(
        "episode_deadlock_rate",
        "episodes with a deadlock",
        "%",
        "proportion",
        denominator="episodes",
        scale=100,
        family=DEADLOCKS,
    ),
    Metric(
        "episode_success_rate",
        "successful episodes",
        "%",
        "proportion",
        denominator="episodes",
        scale=100,
        family=SAFETY,
    ),
    Metric(
        "collisions_per_1000_veh",
        "collisions",
        "per 1000 vehicles",
        "rate",
        numerator="collisions",
        denominator="vehicles_departed",
        per=1000,
        family=SAFETY,
        endpoint="primary",
    ),
    Metric(
        "collisions_per_100_auctions",
        "collisions",
        "per 100 auctions",
        "rate",
        numerator="collisions",
        denominator="auctions",
        per=100,
        family=SAFETY,
    ),
    Metric(
        "ttc_conflicts_per_1000_veh",
        "conflicts TTC < 1.5 s",
        "per 1000 vehicles",
        "rate",
        numerator="ttc_conflicts",
        denominator="vehicles_departed",
        per=1000,
        family=SAFETY,
        endpoint="primary",
    ),
    Metric(
        "pet_conflicts_per_1000_veh",
        "conflicts PET < 1 s",
        "per 1000 vehicles",
        "rate",
        numerator="pet_conflicts",
        denominator="vehicles_departed",
        per=1000,
        family=SAFETY,
    ),
    Metric(
        "min_ttc_p05_s",
        "5th percentile of the minimum TTC",
        "s",
        "mean",
        bounds=NON_NEGATIVE,
        family=SAFETY,
    ),
    Metric("collisions", "collisions", "per run", "count", family=SAFETY),
    Metric("deadlocks", "deadlocks", "per run", "count", family=DEADLOCKS),
    Metric("deadlocks_unresolved", "unresolved deadlocks", "per run", "count", family=DEADLOCKS),
    Metric(
        "deadlocks_in_cycles",
        "deadlocks in a waits-for cycle",
        "per run",
        "count",
        family=DEADLOCKS,
    ),
    Metric(
        "gridlock_cycles",
        "waits-for cycles found by the controller",
        "per run",
        "count",
        family=DEADLOCKS,
    ),
    Metric("forced_releases", "watchdog releases", "per run", "count", family=DEADLOCKS),
    Metric("defections", "defections", "per run", "count", family=BEHAVIOUR, endpoint="primary"),
    Metric(
        "time_welfare",
        "welfare v/t",
        "1/s per vehicle",
        "mean",
        bounds=NON_NEGATIVE,
        family=BEHAVIOUR,
    ),
    Metric(
        "welfare_efficiency",
        "welfare efficiency (<= 1: the best order by true valuation is 1)",
        "ratio",
        "mean",
        bounds=SHARE,
        family=BEHAVIOUR,
    ),
    Metric(
        "mean_welfare",
        "welfare per auction (sizes differ)",
        "sum v alpha",
        "mean",
        bounds=NON_NEGATIVE,
        family=BEHAVIOUR,
    ),
    Metric(
        "mean_time_loss_s",
        "mean time loss",
        "s",
        "mean",
        bounds=NON_NEGATIVE,
        family=DELAY,
        endpoint="secondary",
    ),
    Metric(
        "total_delay_veh_h",
        "total delay (every planned vehicle)",
        "veh h",
        "mean",
        bounds=NON_NEGATIVE,
        family=DELAY,
    ),
    Metric("p95_time_loss_s", "p95 time loss", "s", "mean", bounds=NON_NEGATIVE, family=DELAY),
    Metric("mean_stops", "stops", "per finished trip", "mean", bounds=NON_NEGATIVE, family=ENERGY),
    Metric(
        "mean_fuel_g", "fuel", "g per finished trip", "mean", bounds=NON_NEGATIVE, family=ENERGY
    ),
    Metric("mean_co2_g", "CO2", "g per finished trip", "mean", bounds=NON_NEGATIVE, family=ENERGY),
    Metric("mean_nox_g", "NOx", "g per finished trip", "mean", bounds=NON_NEGATIVE, family=ENERGY),
    Metric(
        "arrived_share",
        "vehicles arrived",
        "% of planned",
        "proportion",
        denominator="vehicles_planned",
        scale=100,
        family=ARRIVALS,
    ),
    Metric(
        "vehicles_arrived",
        "vehicles arrived",
        "per run",
        "mean",
        bounds=NON_NEGATIVE,
        family=ARRIVALS,
    ),
    Metric(
        "served_veh_h",
        "throughput on the demand period (arrivals / duration_s)",
        "veh/h",
        "mean",
        bounds=NON_NEGATIVE,
        family=ARRIVALS,
    ),
    Metric(
        "throughput_veh_h",
        "throughput to the run's end (arrivals / simulated time)",
        "veh/h",
        "mean",
        bounds=NON_NEGATIVE,
        family=ARRIVALS,
        endpoint="secondary",
    ),
)
METRIC_BY_KEY = {m.key: m for m in METRICS}
INTERVALS = {
    "t": "95 % t-interval of the mean across seeds",
    "bootstrap": "95 % percentile bootstrap of the mean across seeds (where a t-interval "
    "would leave the figure's range)",
    "wilson": "95 % Wilson interval on the episodes pooled over seeds",
    "poisson": "95 % exact Poisson interval on the count pooled over seeds",
}


def with_derived(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with the figures derived from others: ``arrived_share`` (arrived / planned)
    and ``served_veh_h`` (arrivals per hour of the demand period ``duration_s``: on fixed
    demand where every vehicle arrives, the demand itself, whatever the last one's time)."""
    out = runs
    if {"vehicles_arrived", "vehicles_planned"} <= set(runs) and "arrived_share" not in runs:
        planned = runs["vehicles_planned"].astype(float)
        share = runs["vehicles_arrived"].astype(float) / planned.where(planned > 0)
        out = out.assign(arrived_share=share)
    if {"vehicles_arrived", "duration_s"} <= set(runs) and "served_veh_h" not in runs:
        hours = runs["duration_s"].astype(float) / 3600.0
        out = out.assign(
            served_veh_h=runs["vehicles_arrived"].astype(float) / hours.where(hours > 0)
        )
    return out


def param_columns(runs: pd.DataFrame) -> list[str]:
    return [c for c in runs.columns if c.startswith("param.")]


def cell_keys(runs: pd.DataFrame) -> list[str]:
    return ["block", *param_columns(runs)]


def constant_params(runs: pd.DataFrame) -> dict[str, object]:
    """Parameters with one value across every run (shown once, above the tables)."""
    out = {}
    for c in param_columns(runs):
        values = runs[c].astype(str).unique()
        if len(values) == 1:
            out[c.removeprefix("param.")] = runs[c].iloc[0]
    return out


def summary_long(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (cell, metric): block, parameters, metric, unit, mean, ci_low, ci_high, n,
    interval. Numeric throughout (for pandas and spreadsheets)."""
    runs = with_derived(runs)
    keys = cell_keys(runs)
    metrics = [m for m in METRICS if m.usable(runs)]
    rows = []
    for cell, g in runs.groupby(keys, dropna=False, sort=False):
        base = dict(zip(keys, cell if isinstance(cell, tuple) else (cell,), strict=True))
        for m in metrics:
            if g[m.key].isna().all():
                continue
            e = m.estimate(g)
            rows.append(
                {
                    **base,
                    "metric": m.key,
                    "label": m.label,
                    "unit": m.unit,
                    "mean": e.mean,
                    "ci_low": e.ci_low,
                    "ci_high": e.ci_high,
                    "n": e.n,
                    "interval": e.method,
                }
            )
    return pd.DataFrame(rows)


def thin_cells(runs: pd.DataFrame) -> list[str]:
    """Cells with fewer than MIN_SEEDS seeds, described for a warning."""
    out = []
    for cell, g in runs.groupby(cell_keys(runs), dropna=False, sort=False):
        if g["seed"].nunique() < MIN_SEEDS:
            values = cell if isinstance(cell, tuple) else (cell,)
            described = ", ".join(str(v) for v in values if not pd.isna(v) and v != "")
            out.append(f"{described or 'all runs'} ({g['seed'].nunique()} seeds)")
    return out
