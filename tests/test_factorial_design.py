"""``scenarios/sweeps/factorial.yaml`` encodes the pre-registered design (not run here): its
factors, arms and seeds, every combination valid through the sweep's own loader."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from gameplan_sumo.config.sweep_file import load_sweep
from gameplan_sumo.config.yaml_strict import load_yaml

ROOT = Path(__file__).resolve().parent.parent
FACTORIAL = ROOT / "scenarios" / "sweeps" / "factorial.yaml"
ARMS = {
    "gameplan",
    "gameplan@max-speed-ratio",
    "oracle",
    "fifo",
    "random",
    "economic",
    "sumo",
    "sumo-matched",
}
CONTROLLED = ARMS - {"sumo", "sumo-matched"}


@pytest.fixture(scope="module")
def one_seed(tmp_path_factory):
    """The sweep with one seed a block: every distinct combination once."""
    text = re.sub(r"seeds: \d+", "seeds: 1", FACTORIAL.read_text(encoding="utf-8"))
    text = text.replace(
        "base: ../intersection.yaml", f"base: {ROOT / 'scenarios/intersection.yaml'}"
    )
    path = tmp_path_factory.mktemp("factorial") / "factorial.yaml"
    path.write_text(text, encoding="utf-8")
    return load_sweep(path)


def _arm(params: dict) -> str:
    if params.get("drivers.sumo_rule_breaking") is not None:
        return "sumo-matched"
    profile = params.get("behavior.profile", "cmetric+speed")
    strategy = params["strategy"]
    return f"{strategy}@{profile}" if profile != "cmetric+speed" else strategy


def test_seeds_primary_cells_100_and_every_other_cell_30():
    raw = load_yaml(FACTORIAL.read_text(encoding="utf-8"))
    seeds = {b["name"]: b["seeds"] for b in raw["blocks"]}
    for name, n in seeds.items():
        assert n >= (100 if name.endswith(("primary", "sumo", "matched")) else 30), name
    assert {n.split("-")[0] for n in seeds} == {"episode", "flow"}


def test_every_controlled_cell_has_every_arm_and_the_factors_every_level(one_seed):
    cells: dict[tuple, set[str]] = {}
    for r in one_seed.runs:
        p = r.params
        if p["strategy"] == "sumo":
            continue
        cell = (
            p["demand.mode"],
            p.get("drivers.junction_risk", "by-valuation"),
            p["incentive.hazard_shape"],
            p.get("incentive.complier_risk", "zeroed"),
            p.get("drivers.commandable_share", 1.0),
        )
        cells.setdefault(cell, set()).add(_arm(p))
    levels = [{c[i] for c in cells} for i in range(5)]
    assert levels[0] == {"episode", "flow"}
    assert levels[2] == {"proportional", "none", "class"}
    assert levels[3] == {"zeroed", "kept"} and levels[4] == {1.0, 0.5}
    main = [c for c in cells if c[1] == "by-valuation"]
    assert len(main) == 2 * 3 * 2 * 2
    for cell in main:
        assert cells[cell] == CONTROLLED, cell
    arms = {_arm(r.params) for r in one_seed.runs}
    assert arms == ARMS


def test_matched_rates_are_given_per_hazard_shape_and_demand_mode(one_seed):
    matched = [r.params for r in one_seed.runs if _arm(r.params) == "sumo-matched"]
    cells = {(p["demand.mode"], p["incentive.hazard_shape"]) for p in matched}
    assert len(matched) == len(cells) == 6
    for p in matched:
        rates = p["drivers.sumo_rule_breaking"]
        assert set(rates) == {"aggressive", "conservative"}
        assert all(0 < r < 1 for r in rates.values())


def test_one_combination_of_each_block_prepares(one_seed):
    from gameplan_sumo.config import load_scenario
    from gameplan_sumo.run import prepare_run

    first = {}
    for r in one_seed.runs:
        first.setdefault(r.block, r)
    for spec in first.values():
        prepare_run(load_scenario(spec.base, spec.overrides()))


@pytest.mark.slow
def test_the_whole_sweep_passes_the_sweeps_own_checks():
    """What ``gameplan-sumo sweep`` checks before it runs anything (about a minute)."""
    from gameplan_sumo.study.sweep import load_checked_sweep

    assert len(load_checked_sweep(FACTORIAL).runs) == 8420
