"""Where control helps and hurts (real SUMO): ``compare`` writes compare_junctions.csv, one
row per junction with each arm's means and arm - baseline, measured the same way with and
without a controller; ``map --against`` draws a difference."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.study.approaches import approach_table
from gameplan_sumo.study.junction_diff import DIFFERENCES

pytestmark = pytest.mark.sumo


@pytest.fixture(scope="module")
def city_compare(tmp_path_factory):
    out = tmp_path_factory.mktemp("jdiff") / "cmp"
    args = ["compare", "city-grid", "--seeds", "1", "--workers", "1"]
    args += ["--set", "duration_s=120", "--set", "drain_s=60", "--out", str(out)]
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    runs = pd.read_parquet(out / "runs.parquet").set_index("param.strategy")
    return out, {arm: out / "runs" / runs.at[arm, "key"] for arm in ("sumo", "gameplan")}


def test_compare_writes_one_row_per_junction_with_arm_minus_baseline(city_compare):
    out, folders = city_compare
    table = pd.read_csv(out / "compare_junctions.csv")
    own = pd.read_parquet(folders["gameplan"] / "junctions.parquet")
    assert sorted(table["junction"]) == sorted(own["junction"]) and len(table) == 100
    for m in DIFFERENCES:
        got = table[f"gameplan - sumo: {m}"].to_numpy(float)
        want = (table[f"gameplan: {m}"] - table[f"sumo: {m}"]).to_numpy(float)
        assert np.allclose(got, want, equal_nan=True), m
    assert table["sumo: mean_wait_s"].isna().all(), "no controller wait under SUMO's rules"
    assert table["gameplan - sumo: approach_delay_s"].notna().any(), "like for like: both sides"
    by = table.set_index("junction")
    crossings = own.set_index("junction")["crossings"]
    assert (by["gameplan: crossings"] == crossings[by.index]).all(), "one seed: its own values"
    assert (by["gameplan: seeds"] == 1).all() and (by["node_type"] == "right_before_left").all()
    assert by["gameplan: control"].str.startswith("controlled: gameplan").all()
    md = (out / "compare.md").read_text()
    assert "## By junction: gameplan against sumo" in md and "Where gameplan gains most" in md


def test_approach_delay_includes_the_time_a_controller_held_vehicles(city_compare):
    """SUMO leaves a scheduled stop (a controller's hold) out of edgeData's waitingTime and
    timeLoss, but not out of sampledSeconds, which the approach delay is made of."""
    _, folders = city_compare
    vehicles = pd.read_parquet(folders["gameplan"] / "vehicles.parquet")
    held = vehicles["stop_time_s"].sum()
    assert held > 0
    approaches = approach_table(folders["gameplan"])
    delay = (approaches["approach_delay_s"] * approaches["approach_vehicles"]).sum()
    assert delay >= held, "every held second is a second on a junction's incoming edge"


def test_map_against_a_baseline_run_draws_the_difference(city_compare):
    _, folders = city_compare
    run, base = str(folders["gameplan"]), str(folders["sumo"])
    for metric in ("approach_delay_s", "sampledSeconds"):
        result = CliRunner().invoke(main, ["map", run, "--against", base, "--metric", metric])
        assert result.exit_code == 0, result.output
        png = folders["gameplan"] / f"map_{metric}_minus_{folders['sumo'].name}.png"
        assert result.output.strip() == str(png)
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = CliRunner().invoke(main, ["map", run, "--against", base, "--metric", "mean_wait_s"])
    assert bad.exit_code == 2 and "try approach_delay_s" in bad.output
