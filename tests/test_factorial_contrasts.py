"""The factorial study's pre-registered contrasts and decision rule (study.factorial,
study.factorial_decision) on hand-built runs tables: pure, no SUMO. The effects are planted;
what is checked is the mechanism (which arms are compared where, the tests, the family, the
reading), never which strategy wins."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gameplan_sumo.model.errors import ScenarioError
from gameplan_sumo.study.factorial import (
    COLLISIONS,
    CONTROLLED,
    RATE_RATIO,
    WILCOXON,
    contrasts,
)
from gameplan_sumo.study.factorial_decision import (
    DEPENDS,
    HOLDS,
    NOT_SHOWN,
    decisions,
    is_factorial,
)
from gameplan_sumo.study.stats import holm, rate_ratio

ROOT = Path(__file__).resolve().parent.parent
HAZARDS = ("proportional", "none", "class")
SEEDS = 20
#: Arm -> (strategy, profile).
ARMS = {
    "gameplan": ("gameplan", "cmetric+speed"),
    "max-speed": ("gameplan", "max-speed-ratio"),
    "oracle": ("oracle", "cmetric+speed"),
    "fifo": ("fifo", "cmetric+speed"),
    "random": ("random", "cmetric+speed"),
    "economic": ("economic", "cmetric+speed"),
}
MATCHED = json.dumps({"aggressive": 0.01, "conservative": 0.01})


def _params(mode: str, arm: str, hazard: str, risk: str, share: float) -> dict:
    """As the sweep writes them: a primary cell leaves complier risk and share unset."""
    strategy, profile = ARMS[arm]
    params = {
        "param.demand.mode": mode,
        "param.incentive.hazard_shape": hazard,
        "param.strategy": strategy,
        "param.behavior.profile": profile,
    }
    if (risk, share) != ("zeroed", 1.0):
        params |= {"param.incentive.complier_risk": risk, "param.drivers.commandable_share": share}
    return params


def design(mode: str = "episode") -> list[tuple[str, dict]]:
    """(arm, params) of every combination of one demand mode's main grid."""
    out = []
    for hazard in HAZARDS:
        for risk in ("zeroed", "kept"):
            for share in (1.0, 0.5):
                for arm in ARMS:
                    out.append((arm, _params(mode, arm, hazard, risk, share)))
        matched = {
            "param.incentive.hazard_shape": hazard,
            "param.drivers.sumo_rule_breaking": MATCHED,
        }
        out.append(
            ("sumo-matched", {"param.demand.mode": mode, "param.strategy": "sumo", **matched})
        )
    out.append(("sumo", {"param.demand.mode": mode, "param.strategy": "sumo"}))
    return out


def cell_of(params: dict) -> dict:
    return {
        "hazard_shape": params.get("param.incentive.hazard_shape"),
        "complier_risk": params.get("param.incentive.complier_risk", "zeroed"),
        "commandable_share": params.get("param.drivers.commandable_share", 1.0),
    }


def runs(effect=lambda arm, cell, metric: 0.0, seeds: int = SEEDS) -> pd.DataFrame:
    """The main grid x seeds with noise on every figure and ``effect(arm, cell, metric)``
    added to it (conflicts, defections, time loss, throughput; collisions: a Poisson mean)."""
    rng = np.random.default_rng(7)
    rows = []
    for k, (arm, params) in enumerate(design()):
        for seed in range(1, seeds + 1):
            cell = cell_of(params)

            def value(metric: str, base: float, sd: float = 1.0) -> float:
                return base + rng.normal(0, sd) + effect(arm, cell, metric)  # noqa: B023

            departed = 240 + int(rng.integers(0, 20))
            rows.append(
                {
                    "key": f"{k}-{seed}",
                    "block": f"b{k}",
                    "status": "done",
                    **params,
                    "seed": seed,
                    "ttc_conflicts_per_1000_veh": value("conflicts", 20.0),
                    "defections": value("defections", 10.0) if arm in ARMS else np.nan,
                    "collisions": float(
                        rng.poisson(max(0.0, 1.0 + effect(arm, cell, "collisions")))
                    ),
                    "vehicles_departed": float(departed),
                    "episodes": 30.0,
                    "episodes_with_collision": 0.0,
                    "mean_time_loss_s": value("time_loss", 8.0),
                    "throughput_veh_h": value("throughput", 900.0),
                }
            )
    table = pd.DataFrame(rows)
    table["episodes_with_collision"] = table["collisions"].clip(upper=30)
    return table


def conclusion(decided: pd.DataFrame, contrast: str, arm: str, ref: str, endpoint: str):
    hit = decided[
        (decided["contrast"] == contrast)
        & (decided["arm"] == arm)
        & (decided["reference"] == ref)
        & (decided["endpoint"] == endpoint)
        & (decided["scope"] == "main")
    ]
    assert len(hit) == 1
    return hit.iloc[0]


@pytest.fixture(scope="module")
def planted():
    """fifo: more defections than GamePlan everywhere; random: only with the hazard
    proportional to v; economic: more conflicts except in one cell; the max-speed bid:
    throughput higher with every vehicle commandable, lower with half."""

    def effect(arm: str, cell: dict, metric: str) -> float:
        if metric == "defections" and arm == "fifo":
            return 10.0
        if metric == "defections" and arm == "random" and cell["hazard_shape"] == "proportional":
            return 10.0
        if metric == "conflicts" and arm == "economic":
            lonely = (cell["hazard_shape"], cell["complier_risk"], cell["commandable_share"])
            return 0.0 if lonely == ("class", "kept", 0.5) else 10.0
        if metric == "throughput" and arm == "max-speed":
            return 10.0 if cell["commandable_share"] == 1.0 else -10.0
        if metric == "conflicts" and arm == "sumo":
            return 30.0
        return 0.0

    table = contrasts(runs(effect))
    return table, decisions(table)


def test_an_effect_in_every_cell_holds(planted):
    _, decided = planted
    row = conclusion(decided, "a", "gameplan", "fifo", "defections")
    assert row["decision"] == HOLDS and row["reading"] == "lower in every cell"
    assert row["cells"] == row["significant_cells"] == 12 and row["fewest_seeds"] == SEEDS


def test_an_effect_with_one_level_only_depends_and_names_the_level(planted):
    _, decided = planted
    row = conclusion(decided, "a", "gameplan", "random", "defections")
    assert row["decision"] == DEPENDS and row["significant_cells"] == 4
    assert row["reading"] == "lower only with hazard_shape=proportional"


def test_an_effect_absent_in_one_cell_depends_and_names_that_cell(planted):
    _, decided = planted
    row = conclusion(decided, "a", "gameplan", "economic", "ttc_conflicts_per_1000_veh")
    assert row["decision"] == DEPENDS and row["significant_cells"] == 11
    assert row["reading"] == (
        "lower except with hazard_shape=class, complier_risk=kept, commandable_share=0.5 "
        "(11 of 12 cells)"
    )


def test_a_sign_change_depends(planted):
    _, decided = planted
    row = conclusion(decided, "a", "gameplan", "max-speed", "throughput_veh_h")
    assert row["decision"] == DEPENDS
    assert row["reading"] == (
        "changes sign: lower only with commandable_share=1; higher only with commandable_share=0.5"
    )


def test_no_effect_is_not_shown_with_its_widest_interval(planted):
    table, decided = planted
    row = conclusion(decided, "a", "gameplan", "oracle", "mean_time_loss_s")
    assert row["decision"] == NOT_SHOWN and row["significant_cells"] == 0
    cells = table[
        (table["contrast"] == "a")
        & (table["reference"] == "oracle")
        & (table["endpoint"] == "mean_time_loss_s")
    ]
    widest = (cells["ci_high"] - cells["ci_low"]).max()
    assert f"{widest:.3g}" in row["reading"] or "widest interval: difference" in row["reading"]
    assert row["reading"].startswith("widest interval: difference")


def test_sumo_serves_every_cell_and_the_matched_arm_only_the_primary_cells(planted):
    table, _ = planted
    b = table[table["contrast"] == "b"]
    c = table[table["contrast"] == "c"]
    assert len(b.groupby(["hazard_shape", "complier_risk", "commandable_share"])) == 12
    assert c["primary_cell"].all() and set(c["hazard_shape"]) == set(HAZARDS)
    assert len(c.groupby(["hazard_shape", "complier_risk", "commandable_share"])) == 3
    assert set(c["reference"]) == {"sumo-matched"} and set(b["reference"]) == {"sumo"}
    # SUMO's conflicts were planted 30 higher than the matched arm's: neither is the other
    sumo_level = b[b["endpoint"] == "ttc_conflicts_per_1000_veh"]["reference_value"]
    matched_level = c[c["endpoint"] == "ttc_conflicts_per_1000_veh"]["reference_value"]
    assert sumo_level.min() > 45 and matched_level.max() < 25
    assert set(b["n"]) == set(c["n"]) == {SEEDS}


def test_family_holm_and_the_tests_of_each_endpoint(planted):
    table, _ = planted
    for family, size in (("primary", 12 * (15 + 12) + 3 * 12), ("secondary", 12 * 22 + 3 * 12)):
        g = table[table["holm_family"] == family]
        assert len(g) == size and set(g["family_planned"]) == {size}
        assert list(g["p_adjusted"]) == pytest.approx(holm(list(g["p_value"])), nan_ok=True)
    assert set(table[table["endpoint"] == COLLISIONS]["test"]) == {RATE_RATIO}
    assert set(table[table["endpoint"] != COLLISIONS]["test"]) == {WILCOXON}
    assert "defections" not in set(table[table["contrast"] != "a"]["endpoint"])


def test_collisions_are_a_rate_ratio_with_departed_vehicles_as_exposure():
    table_runs = runs()
    table = contrasts(table_runs)
    row = table[
        (table["contrast"] == "b")
        & (table["arm"] == "fifo")
        & (table["endpoint"] == COLLISIONS)
        & (table["hazard_shape"] == "none")
        & (table["complier_risk"] == "kept")
        & (table["commandable_share"] == 0.5)
    ].iloc[0]
    fifo = table_runs[
        (table_runs["param.strategy"] == "fifo")
        & (table_runs["param.incentive.hazard_shape"] == "none")
        & (table_runs["param.incentive.complier_risk"] == "kept")
        & (table_runs["param.drivers.commandable_share"] == 0.5)
    ]
    sumo = table_runs[
        (table_runs["param.strategy"] == "sumo")
        & table_runs["param.drivers.sumo_rule_breaking"].isna()
    ]
    expected = rate_ratio(
        int(fifo["collisions"].sum()),
        fifo["vehicles_departed"].sum(),
        int(sumo["collisions"].sum()),
        sumo["vehicles_departed"].sum(),
    )
    assert row["estimate"] == pytest.approx(expected.ratio)
    assert row["p_value"] == pytest.approx(expected.p_value)
    assert (row["ci_low"], row["ci_high"]) == pytest.approx((expected.ci_low, expected.ci_high))
    k, n = fifo["episodes_with_collision"].sum(), fifo["episodes"].sum()
    assert row["arm_episode_collision_rate"] == pytest.approx(k / n)
    assert row["arm_episode_ci_low"] <= k / n <= row["arm_episode_ci_high"]


def test_a_failed_run_leaves_its_seed_out_and_is_counted():
    table_runs = runs()
    failed = table_runs.index[
        (table_runs["param.strategy"] == "oracle")
        & (table_runs["param.incentive.hazard_shape"] == "class")
        & (table_runs["param.incentive.complier_risk"] == "kept")
        & (table_runs["param.drivers.commandable_share"] == 1.0)
        & (table_runs["seed"] == 3)
    ]
    assert len(failed) == 1
    table_runs.loc[failed, "status"] = "failed"
    table_runs.loc[failed, "ttc_conflicts_per_1000_veh"] = np.nan
    table = contrasts(table_runs)
    touched = (
        (table["hazard_shape"] == "class")
        & (table["complier_risk"] == "kept")
        & (table["commandable_share"] == 1.0)
        & ((table["arm"] == "oracle") | (table["reference"] == "oracle"))
    )
    assert set(table[touched]["n"]) == {SEEDS - 1}
    assert set(table[touched]["planned_seeds"]) == {SEEDS}
    assert set(table[~touched]["n"]) == {SEEDS}


def test_a_runs_table_without_the_demand_mode_is_refused_naming_the_column():
    with pytest.raises(ScenarioError, match="param.demand.mode"):
        contrasts(runs(seeds=2).drop(columns=["param.demand.mode"]))


@pytest.fixture(scope="module")
def real_design(tmp_path_factory):
    """scenarios/sweeps/factorial.yaml expanded with 3 seeds a block (no run)."""
    from gameplan_sumo.config.sweep_file import load_sweep

    text = (ROOT / "scenarios/sweeps/factorial.yaml").read_text(encoding="utf-8")
    text = re.sub(r"seeds: \d+", "seeds: 3", text)
    text = text.replace(
        "base: ../intersection.yaml", f"base: {ROOT / 'scenarios/intersection.yaml'}"
    )
    path = tmp_path_factory.mktemp("factorial") / "factorial.yaml"
    path.write_text(text, encoding="utf-8")
    rng = np.random.default_rng(3)
    rows = []
    for r in load_sweep(path).runs:
        rows.append(
            {
                "key": r.key,
                "block": r.block,
                "status": "done",
                **{
                    f"param.{k}": json.dumps(v) if isinstance(v, dict) else v
                    for k, v in r.params.items()
                },
                "seed": r.seed,
                **{
                    m: float(rng.normal(10, 1))
                    for m in ("ttc_conflicts_per_1000_veh", "mean_time_loss_s", "throughput_veh_h")
                },
                "defections": np.nan if r.params["strategy"] == "sumo" else float(rng.poisson(5)),
                "collisions": float(rng.poisson(1)),
                "vehicles_departed": 240.0,
            }
        )
    return pd.DataFrame(rows)


def test_the_real_designs_family_is_the_pre_registered_one(real_design):
    table = contrasts(real_design)
    sizes = table.groupby(["holm_family", "contrast"]).size().to_dict()
    # 28 controlled cells (2 modes x (12 main + 2 robustness)), 6 primary cells
    assert sizes == {
        ("primary", "a"): 28 * 5 * 3,
        ("primary", "b"): 28 * 6 * 2,
        ("primary", "c"): 6 * 6 * 2,
        ("secondary", "a"): 28 * 5 * 2,
        ("secondary", "b"): 28 * 6 * 2,
        ("secondary", "c"): 6 * 6 * 2,
    }
    assert set(table[table["holm_family"] == "primary"]["family_planned"]) == {828}
    robust = table[table["scope"] == "robustness"]
    assert set(robust["hazard_shape"]) == {"proportional", "none"}
    assert set(robust["contrast"]) == {"a", "b"}
    assert set(table["n"]) == {3}  # SUMO's single block serves every cell on common seeds
    assert set(table["arm"]) | set(table["reference"]) == {*CONTROLLED, "sumo", "sumo-matched"}


def test_the_report_detects_the_study_and_writes_its_tables(tmp_path):
    from gameplan_sumo.study.report import write_report
    from gameplan_sumo.study.runs_table import write_runs

    write_runs(tmp_path / "runs.parquet", runs(seeds=6))
    assert not is_factorial(tmp_path)
    (tmp_path / "sweep.json").write_text(json.dumps({"name": "factorial"}), encoding="utf-8")
    assert is_factorial(tmp_path)
    written = {p.name for p in write_report(tmp_path).files}
    assert {"factorial_contrasts.csv", "factorial_decisions.md"} <= written
    text = (tmp_path / "report" / "factorial_decisions.md").read_text(encoding="utf-8")
    assert "primary: 360 tests planned" in text and "## episode, main (primary endpoints)" in text


def test_significant_cells_no_level_describes_are_listed():
    from gameplan_sumo.study.factorial_decision import decide

    rows = []
    for hazard in HAZARDS:
        for risk in ("zeroed", "kept"):
            for share in (1.0, 0.5):
                hit = (hazard, risk, share) in {
                    ("proportional", "zeroed", 1.0),
                    ("none", "kept", 0.5),
                }
                rows.append(
                    {
                        "hazard_shape": hazard,
                        "complier_risk": risk,
                        "commandable_share": share,
                        "estimate": -2.0 if hit else 0.1,
                        "ci_low": -3.0 if hit else -1.0,
                        "ci_high": -1.0 if hit else 1.2,
                        "estimate_kind": "difference",
                        "p_adjusted": 0.001 if hit else 1.0,
                        "n": 30,
                    }
                )
    out = decide(pd.DataFrame(rows))
    assert out["decision"] == DEPENDS and out["significant_cells"] == 2
    assert out["reading"] == (
        "lower in 2 of 12 cells: hazard_shape=proportional, complier_risk=zeroed, "
        "commandable_share=1; hazard_shape=none, complier_risk=kept, commandable_share=0.5"
    )
