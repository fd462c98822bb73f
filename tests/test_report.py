"""Sweep reports from a hand-made runs table (pure; no SUMO)."""

from __future__ import annotations

import pandas as pd
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.study.report import accuracy_table, auctions_table, write_report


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
                            "episode_collision_rate": rate + 0.01 * seed,
                            "episode_deadlock_rate": 0.0,
                            "episode_success_rate": 1 - rate,
                            "collisions_per_1000_veh": 10 * rate,
                            "mean_time_loss_s": 3.0,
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


def test_auctions_table_has_the_papers_shape():
    table = auctions_table(runs()[lambda d: d["status"] == "done"])
    assert list(table["strategy"]) == ["gameplan", "fifo"]
    assert list(table.columns[1:]) == [
        "% aggressive: 0.2",
        "% aggressive: 0.5",
        "# vehicles: 4",
        "# vehicles: 8",
    ]
    # % of episodes: mean of 0.01, 0.02, 0.03 -> 2 %, t-interval over 3 seeds
    assert table.loc[0, "% aggressive: 0.2"].startswith("2.00 ± 2.48")


def test_accuracy_table_and_files(tmp_path):
    done = runs()[lambda d: d["status"] == "done"]
    acc = accuracy_table(done)
    assert list(acc.columns) == ["strategy", "4 vehicles (C / D / S)", "8 vehicles (C / D / S)"]
    assert acc.loc[1, "4 vehicles (C / D / S)"].endswith("/ 90.0 ± 0.0")
    runs().to_parquet(tmp_path / "runs.parquet")
    result = CliRunner().invoke(main, ["report", str(tmp_path)])
    assert result.exit_code == 0, result.output
    names = {p.name for p in (tmp_path / "report").iterdir()}
    assert {
        "summary.md",
        "auctions_table.md",
        "accuracy_table.md",
        "collisions_vs_aggressive_share.png",
    } <= names
    assert "failed" not in (tmp_path / "report" / "summary.md").read_text()
    written = write_report(tmp_path, "csv")
    assert all(p.suffix in (".csv", ".png") for p in written)


def test_report_without_runs_is_a_clear_error(tmp_path):
    result = CliRunner().invoke(main, ["report", str(tmp_path)])
    assert result.exit_code == 2 and "no runs.parquet" in result.output
