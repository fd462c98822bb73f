"""Reports against the do-nothing case, with intervals inside each figure's range
(issue 22): ``--baseline``, bootstrap where a t-interval leaves the range, narrow tables,
figures as PNG at 200 dpi and SVG with every fixed parameter in the caption, and
``compare`` showing arrivals and throughput on the demand period."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from gameplan_sumo.study.stats import bounded_estimate
from gameplan_sumo.study.tables import METRICS, summary_long

from .conftest import ROOT


def cli(*args: object) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gameplan_sumo.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=400,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


def test_a_t_interval_leaving_the_range_becomes_a_bootstrap():
    e = bounded_estimate([0, 0, 0, 0, 9.0], 0.0, math.inf)
    assert e.method == "bootstrap" and 0.0 <= e.ci_low <= e.mean <= e.ci_high
    w = bounded_estimate([1.0, 1.0, 1.0, 0.7], 0.0, 1.0)
    assert w.method == "bootstrap" and w.ci_high <= 1.0
    inside = bounded_estimate([5.0, 6.0, 7.0], 0.0, math.inf)
    assert inside.method == "t"
    again = bounded_estimate([0, 0, 0, 0, 9.0], 0.0, math.inf)
    assert (again.ci_low, again.ci_high) == (e.ci_low, e.ci_high), "a report is reproducible"


def _seeded_runs(seed: int) -> pd.DataFrame:
    """Runs of two strategies x 6 seeds with every metric column drawn within its range,
    skewed towards the bounds (mostly zero time loss, efficiency mostly 1)."""
    rng = np.random.default_rng(seed)
    rows = []
    for strategy in ("sumo", "gameplan"):
        for s in range(1, 7):
            planned = int(rng.integers(20, 60))
            row = {"key": f"{strategy}{s}", "block": "", "status": "done", "seed": s}
            row["param.strategy"] = strategy
            row.update(vehicles_planned=planned, vehicles_departed=planned, episodes=10)
            row["vehicles_arrived"] = int(rng.integers(0, planned + 1))
            row["duration_s"] = 300.0
            for m in METRICS:
                if m.key in row:
                    continue
                if m.kind == "proportion":
                    row[m.key] = float(rng.integers(0, 11)) / 10
                elif m.kind in ("rate", "count"):
                    row[m.key] = float(rng.poisson(0.3))
                    for c in (m.numerator, m.denominator):
                        if c is None:
                            continue
                        row.setdefault(c, float(rng.poisson(0.3)) if c == m.numerator else 50.0)
                else:
                    low, high = m.bounds
                    top = 1.0 if math.isfinite(high) else 30.0
                    row[m.key] = float(top if rng.random() < 0.7 and high == 1 else 0.0)
                    if rng.random() < 0.2:
                        row[m.key] = float(rng.uniform(max(low, 0.0), top))
            rows.append(row)
    return pd.DataFrame(rows)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_no_interval_leaves_its_metric_range_on_a_seeded_sweep(seed):
    long = summary_long(_seeded_runs(seed))
    by_key = {m.key: m for m in METRICS}
    assert len(long) > 20
    for _, r in long.dropna(subset=["ci_low"]).iterrows():
        m = by_key[r["metric"]]
        low, high = m.bounds if m.kind == "mean" else (0.0, math.inf)
        if m.kind == "proportion":
            high = m.scale
        assert low - 1e-9 <= r["ci_low"] <= r["mean"] + 1e-9, r.to_dict()
        assert r["mean"] - 1e-9 <= r["ci_high"] <= high + 1e-9, r.to_dict()


@pytest.mark.sumo
def test_report_against_the_do_nothing_case(tmp_path):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(
        "schema_version: 1\nname: s\nbase: merge\n"
        "set: {duration_s: 60, drain_s: 60, signals: remove}\n"
        "axes:\n  strategy: [fifo, sumo]\n  demand.veh_per_hour: [600, 1200]\nseeds: 2\n",
        encoding="utf-8",
    )
    out = tmp_path / "out"
    assert cli("sweep", sweep, "--out", out, "--workers", "2").returncode == 0
    bad = cli("report", out, "--baseline", "nope")
    assert bad.returncode == 2 and "--baseline: 'nope' is not a strategy" in bad.stderr
    result = cli("report", out)  # default: sumo, present here, although listed second
    assert result.returncode == 0, result.stderr
    report = out / "report"
    comparisons = (report / "comparisons.md").read_text(encoding="utf-8")
    assert "Each strategy minus sumo" in comparisons and "| fifo | sumo |" in comparisons
    summary = (report / "summary.md").read_text(encoding="utf-8")
    assert "## Safety" in summary and "## Delay" in summary
    widest = max(line.count("|") - 1 for line in summary.splitlines() if line.startswith("|"))
    assert widest <= 12, "narrow tables, one per family"
    png, svg = report / "time_loss_vs_density.png", report / "time_loss_vs_density.svg"
    assert png.is_file() and svg.is_file()
    from PIL import Image

    with Image.open(png) as image:
        assert round(image.info["dpi"][0]) == 200
    assert "signals=remove" in svg.read_text(encoding="utf-8")

    compare = cli(
        "compare",
        "merge",
        "--strategies",
        "sumo,fifo",
        "--seeds",
        "1",
        "--out",
        tmp_path / "c",
        "--set",
        "duration_s=60",
        "--set",
        "drain_s=60",
        "--set",
        "signals=remove",
    )
    assert compare.returncode == 0, compare.stderr
    assert "| vehicles arrived [% of planned] |" in compare.stdout
    assert "| throughput on the demand period (arrivals / duration_s) [veh/h] |" in compare.stdout
    assert "`signals=remove`" in compare.stdout
    assert (tmp_path / "c" / "compare.svg").is_file()
