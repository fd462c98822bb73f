"""Sweep reports from a hand-made runs table (pure; no SUMO)."""

from __future__ import annotations

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.study.paired import comparisons
from gameplan_sumo.study.report import accuracy_table, auctions_table
from gameplan_sumo.study.tables import summary_long


def runs() -> pd.DataFrame:
    rows = []
    for strategy, rate in (("gameplan", 0.0), ("fifo", 0.1)):
        for block, axis, values in (
            ("% aggressive", "param.drivers.aggressive_share", (0.2, 0.5)),
            ("# vehicles", "param.demand.episode_vehicles", (4, 8)),
        ):
            for v in values:
                for seed in (1, 2, 3):
                    rows.append(
                        {
                            "key": f"{strategy}{block}{v}{seed}",
                            "block": block,
                            "status": "done",
                            "param.strategy": strategy,
                            axis: v,
                            "seed": seed,
                            "episodes": 100,
                            "episode_collision_rate": rate + 0.01 * seed,
                            "episode_deadlock_rate": 0.0,
                            "episode_success_rate": 1 - rate,
                            "collisions": 10 * rate * seed,
                            "vehicles_departed": 1000,
                            "collisions_per_1000_veh": 10 * rate * seed,
                            "mean_time_loss_s": 3.0 + rate * seed,
                        }
                    )
    rows.append(
        {
            "key": "bad",
            "block": "# vehicles",
            "status": "failed",
            "param.strategy": "fifo",
            "seed": 9,
        }
    )
    return pd.DataFrame(rows)


def done():
    return runs()[lambda d: d["status"] == "done"]


def test_auctions_table_has_the_papers_shape():
    table = auctions_table(done())
    assert list(table["strategy"]) == ["gameplan", "fifo"]
    assert list(table.columns[1:]) == [
        "% aggressive: 0.2",
        "% aggressive: 0.5",
        "# vehicles: 4",
        "# vehicles: 8",
    ]
    # 1 + 2 + 3 of 300 episodes had a collision: 2.00 %, Wilson interval around it
    assert table.loc[0, "% aggressive: 0.2"] == "2.00 [0.92, 4.29]"


def test_summary_is_numeric_with_intervals_that_fit_the_metric():
    long = summary_long(done())
    assert {"metric", "unit", "mean", "ci_low", "ci_high", "n", "interval"} <= set(long.columns)
    assert all(long[c].dtype.kind == "f" for c in ("mean", "ci_low", "ci_high"))
    rates = long[long["interval"].isin(["wilson", "poisson"])]
    assert len(rates) and (rates["ci_low"] >= 0).all()
    zero = long[(long["metric"] == "collisions_per_1000_veh") & (long["mean"] == 0)]
    assert len(zero) and (zero["ci_high"] > 0).all(), "no collisions is not certainty of none"
    t = long[long["metric"] == "mean_time_loss_s"]
    assert set(t["interval"]) == {"t"} and set(t["n"]) == {3}


def test_comparisons_are_paired_on_seeds_against_gameplan():
    comp = comparisons(done())
    assert set(comp["strategy"]) == {"fifo"} and set(comp["baseline"]) == {"gameplan"}
    row = comp[(comp["metric"] == "mean_time_loss_s")].iloc[0]
    # fifo is worse by 0.1 * seed on every seed: mean difference 0.2 over 3 seeds
    assert row["mean_difference"] == pytest.approx(0.2) and row["n"] == 3
    assert 0 < row["p_value"] <= row["p_adjusted"] <= 1


def test_accuracy_table_and_files(tmp_path):
    acc = accuracy_table(done())
    assert list(acc.columns) == ["strategy", "4 vehicles (C / D / S)", "8 vehicles (C / D / S)"]
    assert acc.loc[1, "4 vehicles (C / D / S)"].split(" / ")[2].startswith("90.0 [")
    runs().to_parquet(tmp_path / "runs.parquet")
    result = CliRunner().invoke(main, ["report", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "fewer than 5 seeds" in result.output, "3-seed cells earn a warning"
    names = {p.name for p in (tmp_path / "report").iterdir()}
    assert {
        "summary.md",
        "summary.csv",
        "comparisons.csv",
        "comparisons.md",
        "auctions_table.md",
        "accuracy_table.md",
        "collisions_vs_aggressive_share.png",
    } <= names
    summary = (tmp_path / "report" / "summary.md").read_text()
    assert "failed" not in summary and "95 %" in summary
    assert "±" not in (tmp_path / "report" / "summary.csv").read_text()


def test_report_without_runs_is_a_clear_error(tmp_path):
    result = CliRunner().invoke(main, ["report", str(tmp_path)])
    assert result.exit_code == 2 and "neither a sweep (runs.parquet)" in result.output


def test_one_run_folder_can_be_reported(tmp_path):
    import json

    summary = {
        "strategy": "gameplan",
        "seed": 1,
        "collisions": 1,
        "vehicles_departed": 500,
        "collisions_per_1000_veh": 2.0,
        "ttc_conflicts": 10,
        "ttc_conflicts_per_1000_veh": 20.0,
        "mean_time_loss_s": 3.5,
        "sumo_options": {"seed": "1"},
    }
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    result = CliRunner().invoke(main, ["report", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "fewer than 5 seeds" in result.output
    long = pd.read_csv(tmp_path / "report" / "summary.csv")
    ttc = long[long["metric"] == "ttc_conflicts_per_1000_veh"].iloc[0]
    assert ttc["mean"] == 20.0 and ttc["ci_low"] < 20.0 < ttc["ci_high"] and ttc["n"] == 1
    assert (
        "conflicts TTC < 1.5 s [per 1000 vehicles]"
        in (tmp_path / "report" / "summary.md").read_text()
    )
