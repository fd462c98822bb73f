"""The factorial report on real runs: a reduced grid of scenarios/sweeps/factorial.yaml (two
hazard shapes, GamePlan and FIFO, SUMO's rules and the matched arm, one assumption cell; 2
seeds of 2 short episodes) run by ``gameplan-sumo sweep`` and read by ``report``."""

from __future__ import annotations

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main

from .conftest import SCENARIOS

TINY = """schema_version: 1
name: factorial-tiny
base: {base}
set:
  compliance: incentive
  drivers.aggressive_share: 0.33
  incentive.base_rate_per_s: 0.04
  demand.mode: episode
  demand.episode_count: 2
  demand.episode_interval_s: 30
  demand.episode_vehicles: 4
  drain_s: 60
blocks:
  - name: primary
    axes:
      incentive.hazard_shape: [proportional, none]
      strategy: [gameplan, fifo]
  - name: sumo
    axes: {{strategy: [sumo]}}
  - name: matched
    axes:
      strategy: [sumo]
      incentive.hazard_shape: [proportional, none]
      drivers.sumo_rule_breaking:
        - {{aggressive: 0.5, conservative: 0.5}}
        - {{aggressive: 0.25, conservative: 0.25}}
    zip: [[incentive.hazard_shape, drivers.sumo_rule_breaking]]
  - name: assumptions
    axes:
      incentive.hazard_shape: [proportional, none]
      strategy: [gameplan, fifo]
      incentive.complier_risk: [kept]
seeds: 2
"""


@pytest.mark.sumo
def test_a_tiny_factorial_sweep_gets_its_contrasts(tmp_path):
    sweep = tmp_path / "factorial-tiny.yaml"
    sweep.write_text(TINY.format(base=SCENARIOS / "intersection.yaml"), encoding="utf-8")
    out = tmp_path / "out"
    runner = CliRunner()
    ran = runner.invoke(main, ["sweep", str(sweep), "--out", str(out), "--workers", "1"])
    assert ran.exit_code == 0, ran.output
    reported = runner.invoke(main, ["report", str(out)])
    assert reported.exit_code == 0, reported.output
    table = pd.read_csv(out / "report" / "factorial_contrasts.csv")
    # 4 controlled cells (2 hazard shapes x complier risk zeroed / kept), 2 of them primary
    assert len(table.groupby(["hazard_shape", "complier_risk"])) == 4
    c = table[table["contrast"] == "c"]
    assert set(c["complier_risk"]) == {"zeroed"} and set(c["hazard_shape"]) == {
        "proportional",
        "none",
    }
    present = table[table["arm"].isin(["gameplan", "fifo"])]
    present = present[present["reference"].isin(["fifo", "sumo", "sumo-matched"])]
    assert set(present["n"]) == {2} and set(present["planned_seeds"]) == {2}
    absent = table[table["reference"] == "oracle"]  # not in this grid: planned, no seed
    assert set(absent["n"]) == {0} and absent["p_value"].isna().all()
    decided = (out / "report" / "factorial_decisions.md").read_text(encoding="utf-8")
    assert "GamePlan against FIFO: defections" in decided
