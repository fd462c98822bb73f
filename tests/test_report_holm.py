"""Holm across a report's whole family of each endpoint class, not within one cell (issue 19):
a hand-built runs table (pure; no SUMO)."""

from __future__ import annotations

import pandas as pd
import pytest

from gameplan_sumo.study.paired import comparisons, families
from gameplan_sumo.study.report import write_report
from gameplan_sumo.study.stats import holm

SEEDS = range(1, 9)
CELLS = ("c1", "c2", "c3", "c4")
#: Mixed signs: no effect (Wilcoxon p far from 0).
NOISE = (1.0, -1.5, 2.0, -2.5, 3.0, -3.5, 0.5, -0.25)


def runs() -> pd.DataFrame:
    """Four cells x (gameplan, fifo, random) x 8 seeds. Only in cell c1 has fifo more
    defections than gameplan, on every seed (exact Wilcoxon p = 2 / 2**8); everything else
    differs by noise. Time loss (secondary) and deadlocks (exploratory) are noise too."""
    rows = []
    for cell in CELLS:
        for strategy in ("gameplan", "fifo", "random"):
            for k, seed in enumerate(SEEDS):
                shift = 0.0 if strategy == "gameplan" else NOISE[(k + len(strategy)) % 8]
                if cell == "c1" and strategy == "fifo":
                    shift = 1.0 + 0.1 * k
                rows.append(
                    {
                        "key": f"{cell}-{strategy}-{seed}",
                        "block": cell,
                        "status": "done",
                        "param.strategy": strategy,
                        "seed": seed,
                        "defections": 10.0 + seed + shift,
                        "mean_time_loss_s": 5.0 + 0.1 * seed + 0.01 * shift,
                        "deadlocks": 2.0 + shift,
                    }
                )
    return pd.DataFrame(rows)


def the_claim(comp: pd.DataFrame) -> pd.Series:
    hit = comp[
        (comp["block"] == "c1") & (comp["strategy"] == "fifo") & (comp["metric"] == "defections")
    ]
    assert len(hit) == 1
    return hit.iloc[0]


def test_a_claim_significant_within_its_cell_is_not_across_the_family():
    comp = comparisons(runs(), "gameplan")
    claim = the_claim(comp)
    assert claim["p_value"] == pytest.approx(2 / 2**8)
    cell = comp[(comp["block"] == "c1") & (comp["metric"] == "defections")]
    within = holm(list(cell["p_value"]))[list(cell["strategy"]).index("fifo")]
    assert within < 0.05, "significant within its cell (the old adjustment)"
    # across the primary family: 4 cells x 2 strategies = 8 tests; the smallest p times 8
    assert claim["family_tests"] == 8 and claim["holm_family"] == "primary"
    assert claim["p_adjusted"] == pytest.approx(8 * 2 / 2**8)
    assert claim["p_adjusted"] >= 0.05 > claim["p_value"]


def test_each_endpoint_class_is_its_own_family_across_every_cell():
    comp = comparisons(runs(), "gameplan")
    by_family = comp.groupby("holm_family")["metric"].unique()
    assert list(by_family["primary"]) == ["defections"]
    assert list(by_family["secondary"]) == ["mean_time_loss_s"]
    assert list(by_family["exploratory"]) == ["deadlocks"]
    assert set(comp["family_tests"]) == {8}
    for _, g in comp.groupby("holm_family"):
        assert list(g["p_adjusted"]) == pytest.approx(holm(list(g["p_value"])))
        assert (g["p_adjusted"] >= g["p_value"]).all()
    table = families(comp).set_index("holm_family")
    assert table.loc["primary", "tests"] == 8 and table.loc["primary", "cells"] == 4
    assert table.loc["primary", "strategies"] == "fifo, random against gameplan"


def test_tests_without_a_p_value_are_not_counted_in_the_family():
    one_seed = runs()[lambda d: ~((d["block"] == "c4") & (d["seed"] > 1))]
    comp = comparisons(one_seed, "gameplan")
    c4 = comp[comp["block"] == "c4"]
    assert len(c4) and c4["p_value"].isna().all() and c4["p_adjusted"].isna().all()
    assert set(comp["family_tests"]) == {6}
    assert the_claim(comp)["p_adjusted"] == pytest.approx(6 * 2 / 2**8)


def test_the_report_states_each_family_and_keeps_the_unadjusted_p(tmp_path):
    # no collision anywhere: 8 more primary tests (per 1000 vehicles), 8 more exploratory
    none = {"collisions": 0.0, "vehicles_departed": 100.0, "collisions_per_1000_veh": 0.0}
    runs().assign(**none).to_parquet(tmp_path / "runs.parquet")
    write_report(tmp_path, baseline="gameplan")
    text = (tmp_path / "report" / "comparisons.md").read_text(encoding="utf-8")
    assert "## Holm families" in text
    assert (
        "primary: 16 tests (collisions_per_1000_veh, defections; fifo, random against "
        "gameplan; 4 cell(s))" in text
    )
    assert "secondary: 8 tests (mean_time_loss_s;" in text
    assert "exploratory (every figure not pre-registered): 16 tests (collisions, deadlocks;" in text
    assert "40 tests in all" in text and "docs/results/factorial/README.md" in text
    assert "Holm family secondary: 8 tests on at most 8 seeds" in text
    csv = pd.read_csv(tmp_path / "report" / "comparisons.csv")
    assert {"p_value", "p_adjusted", "holm_family", "family_tests"} <= set(csv.columns)
    claim = the_claim(csv)
    assert claim["p_value"] < 0.05 <= claim["p_adjusted"]
    assert claim["p_adjusted"] == pytest.approx(16 * 2 / 2**8)
    assert claim["test"] == "Wilcoxon signed-rank; Holm across the primary family (16 tests)"


def test_compare_shows_both_p_values_and_names_its_families():
    from gameplan_sumo.study.compare import comparison_markdown, comparison_table

    none = {"collisions": 0.0, "vehicles_departed": 100.0, "collisions_per_1000_veh": 0.0}
    one_cell = runs()[lambda d: d["block"] == "c1"].assign(**none)
    arms = ["gameplan", "fifo", "random"]
    table = comparison_table(one_cell, "gameplan", arms)
    text = comparison_markdown(table, one_cell, "gameplan", arms)
    # defections: p = 2 / 256; primary family = defections and collisions x 2 strategies
    assert "+1.35 (p 0.008; Holm 0.031)" in text
    assert "primary: 4 tests (collisions_per_1000_veh, defections;" in text


def test_a_family_out_of_reach_of_its_seeds_is_named():
    from gameplan_sumo.study.paired import out_of_reach

    comp = comparisons(runs(), "gameplan")
    # 8 seeds: p >= 2 / 256; 8 tests a family: 8 * 2 / 256 = 0.0625, nothing can pass
    warnings = out_of_reach(comp)
    assert len(warnings) == 3 and "primary: 8 tests on at most 8 seeds" in warnings[0]
    assert "needs 9 seeds or more" in warnings[0]
    two_cells = runs()[lambda d: d["block"].isin(["c1", "c2"])]  # 4 * 2 / 256 < 0.05
    assert out_of_reach(comparisons(two_cells, "gameplan")) == []
