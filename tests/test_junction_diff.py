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
from gameplan_sumo.study.junction_diff import (
    DIFFERENCES,
    MEASURES,
    junction_differences,
    junction_markdown,
)


@pytest.fixture(scope="module")
def city_compare(tmp_path_factory):
    out = tmp_path_factory.mktemp("jdiff") / "cmp"
    args = ["compare", "city-grid", "--seeds", "1", "--workers", "1"]
    args += ["--set", "duration_s=120", "--set", "drain_s=60", "--out", str(out)]
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    runs = pd.read_parquet(out / "runs.parquet").set_index("param.strategy")
    return out, {arm: out / "runs" / runs.at[arm, "key"] for arm in ("sumo", "gameplan")}


@pytest.mark.sumo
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


@pytest.mark.sumo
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


@pytest.mark.sumo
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


def test_arms_whose_networks_or_runs_differ_keep_every_junction():
    """Signals removed in one arm: its node type is shown beside the baseline's; a junction
    an arm lacks (or a run that is missing) gives NaN and a seed count, not an error."""
    rows = []
    for arm, kind, how in (
        ("sumo, signals keep", "traffic_light", "left to SUMO: signalized"),
        ("gameplan, signals remove", "priority", "controlled: gameplan"),
    ):
        for seed, junction in ((1, "A"), (2, "A"), (1, "B")):
            values = {m: float(seed) for m in MEASURES}
            if arm.startswith("gameplan"):
                values["approach_delay_s"] += 1.0
            rows.append(dict(junction=junction, arm=arm, seed=seed, control=how, **values))
            rows[-1]["node_type"] = kind if junction == "A" else "priority"
    rows = [r for r in rows if not (r["arm"].startswith("gameplan") and r["junction"] == "B")]
    arms = ["sumo, signals keep", "gameplan, signals remove"]
    table = junction_differences(pd.DataFrame(rows), arms[0], arms).set_index("junction")
    assert table.at["A", "node_type"] == "traffic_light"
    assert table.at["A", "gameplan, signals remove: node_type"] == "priority"
    assert table.at["A", f"{arms[1]} - {arms[0]}: approach_delay_s"] == 1.0
    assert table.at["B", f"{arms[1]}: seeds"] == 0
    assert np.isnan(table.at["B", f"{arms[1]} - {arms[0]}: approach_delay_s"])
    text = junction_markdown(table.reset_index(), arms[0], arms)
    assert "loses most (1 of 1)" in text and "| A | traffic_light | controlled: gameplan |" in text
