"""``compare`` on the crossing (real SUMO): the same seeds for every strategy, one table with
intervals and paired tests, written as compare.md / compare.csv / compare.png."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.run.ssm import read_conflicts, safety_figures

pytestmark = pytest.mark.sumo


def test_compare_on_the_crossing(tmp_path):
    out = tmp_path / "cmp"
    args = ["compare", "intersection", "--seeds", "2", "--set", "duration_s=300"]
    result = CliRunner().invoke(main, [*args, "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    text = result.output
    assert "| metric | sumo | gameplan | gameplan - sumo |" in text
    labels = ("collisions [per 1000 vehicles]", "conflicts TTC < 1.5 s", "mean time loss [s]")
    for label in (*labels, "vehicles arrived [per run]", "vehicles arrived [% of planned]"):
        assert label in text
    assert "fewer than 5 seeds" in text  # the warning (stderr is mixed in here)
    table = pd.read_csv(out / "compare.csv")
    assert set(table["strategy"]) == {"sumo", "gameplan"}
    assert pd.api.types.is_float_dtype(table["mean"]) and pd.api.types.is_float_dtype(
        table["ci_low"]
    )
    assert (table["n"] == 2).all()
    runs = pd.read_parquet(out / "runs.parquet")
    seeds = runs.groupby("param.strategy")["seed"].apply(sorted)
    assert seeds["sumo"] == seeds["gameplan"] == [1, 2], "the same seeds for every strategy"
    by_seed = runs.pivot(index="seed", columns="param.strategy", values="vehicles_planned")
    assert (by_seed["sumo"] == by_seed["gameplan"]).all(), "the same demand on a seed"
    gameplan = table[(table["strategy"] == "gameplan") & (table["metric"] == "mean_time_loss_s")]
    assert not math.isnan(gameplan["mean_difference"].iloc[0])
    assert (out / "compare.png").stat().st_size > 10_000
    assert (out / "compare.md").read_text().startswith("Fixed: scenario `intersection`")
    again = CliRunner().invoke(main, [*args, "--out", str(out)])
    assert again.exit_code == 2 and "--resume keeps it" in again.output


def test_compare_refuses_bad_arguments(tmp_path):
    for extra, words in (
        (["--strategies", "sumo,sumo"], "given twice"),
        (["--strategies", "sumo,telepathy"], "unknown strategy"),
        (["--set", "seed=3"], "what compare varies"),
        (["--baseline", "fifo"], "--baseline: 'fifo' is not among"),
    ):
        out = tmp_path / "never"
        result = CliRunner().invoke(
            main, ["compare", "merge", "--set", "duration_s=60", *extra, "--out", str(out)]
        )
        assert result.exit_code == 2 and words in result.output, (extra, result.output)
        assert not (out / "compare.md").exists()


SSM_LOG = """<SSMLog>
  <conflict begin="1" end="5" ego="a" foe="b">
    <minTTC time="2" position="0,0" type="2" value="1.20" speed="9"/>
    <PET time="NA" position="NA" type="NA" value="NA" speed="NA"/>
  </conflict>
  <conflict begin="1" end="6" ego="b" foe="a">
    <minTTC time="3" position="0,0" type="3" value="0.90" speed="6"/>
    <PET time="4" position="0,0" type="17" value="0.50" speed="9"/>
  </conflict>
  <conflict begin="7" end="9" ego="c" foe="a">
    <minTTC time="8" position="0,0" type="2" value="2.50" speed="9"/>
    <PET time="NA" position="NA" type="NA" value="NA" speed="NA"/>
  </conflict>
</SSMLog>
"""


def test_ssm_conflicts_are_pairs_with_their_worst_values(tmp_path):
    path = tmp_path / "ssm.xml"
    path.write_text(SSM_LOG)
    conflicts = read_conflicts(path)
    assert len(conflicts) == 2, "ego/foe records of one pair are one conflict"
    ab = conflicts[(conflicts["vehicle_a"] == "a") & (conflicts["vehicle_b"] == "b")].iloc[0]
    assert ab["min_ttc_s"] == 0.9 and ab["pet_s"] == 0.5 and ab["end_s"] == 6
    figures = safety_figures(conflicts, vehicles_departed=100)
    assert figures.ttc_conflicts == 1 and figures.pet_conflicts == 1
    assert figures.ttc_conflicts_per_1000_veh == 10.0 and figures.min_ttc_s == 0.9
    ET.parse(path)  # the fixture is what SUMO 1.28 writes (checked against a real run)
    assert safety_figures(read_conflicts(tmp_path / "absent.xml"), 10).min_ttc_s is None


def test_serious_conflicts_are_placed_at_the_nearest_junction_within_reach(tmp_path):
    from gameplan_sumo.run.junctions import conflicts_at_junctions
    from gameplan_sumo.sumo.geometry import NetworkGeometry

    path = tmp_path / "ssm.xml"
    path.write_text(
        SSM_LOG.replace('position="0,0" type="3"', 'position="98,3" type="3"').replace(
            'position="0,0" type="2" value="2.50"', 'position="1,1" type="2" value="2.50"'
        )
    )
    conflicts = read_conflicts(path)
    ab = conflicts[conflicts["vehicle_b"] == "b"].iloc[0]
    assert (ab["x_m"], ab["y_m"]) == (98.0, 3.0), "where the minimum TTC was seen"
    geometry = NetworkGeometry(edges={}, junctions={"J0": (0.0, 0.0), "J1": (100.0, 0.0)})
    # a-b is serious (TTC 0.9 s) and 3.6 m from J1; a-c (TTC 2.5 s) is not serious
    assert conflicts_at_junctions(conflicts, geometry) == {"J1": 1}
    far = NetworkGeometry(edges={}, junctions={"J0": (0.0, 0.0), "J9": (500.0, 0.0)})
    assert conflicts_at_junctions(conflicts, far) == {}, "nothing within 25 m"
