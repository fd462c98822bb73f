"""The matched-compliance SUMO baseline: drivers break SUMO's rules at a target rate per
class (real SUMO: what SUMO holds as each vehicle's junction model), and the targets'
calibration from a controlled run's defectors (pure)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from gameplan_sumo.drivers.matching import matched_rates
from gameplan_sumo.drivers.population import draw_drivers, match_rule_breaking

TARGET = 0.3


def test_matched_rates_count_distinct_defectors_per_departed_driver_of_a_class():
    vehicles = pd.DataFrame(
        {
            "run": ["r1"] * 4 + ["r2"] * 4,
            "vehicle_id": ["a", "b", "c", "d"] * 2,
            "driver_class": ["aggressive", "aggressive", "conservative", None] * 2,
            "departed": [True, True, True, True, True, False, True, True],
        }
    )
    # r1/a counted once; r2/b never departed; d has no driver
    rates = matched_rates(vehicles, {"r1/a", "r2/a", "r1/c", "r1/d"})
    assert rates == {"aggressive": pytest.approx(2 / 3), "conservative": pytest.approx(0.5)}


def test_rule_breakers_keep_their_junction_risk_and_the_others_lose_it():
    base = draw_drivers(5000, np.random.default_rng(0), aggressive_share=0.5)
    matched = match_rule_breaking(base, np.random.default_rng(1), {"aggressive": TARGET})
    aggr = [(b, m) for b, m in zip(base, matched, strict=True) if b.aggressive]
    share = np.mean([m.breaks_sumo_rules for _, m in aggr])
    assert share == pytest.approx(TARGET, abs=0.03)
    for b, m in aggr:
        if m.breaks_sumo_rules:
            assert m.vtype_params == b.vtype_params
        else:
            assert m.vtype_params["jmIgnoreJunctionFoeProb"] == m.vtype_params["impatience"] == 0
            assert m.vtype_params["speedFactor"] == b.vtype_params["speedFactor"]
    assert not any(
        m.breaks_sumo_rules for b, m in zip(base, matched, strict=True) if not b.aggressive
    )


class SumoJunctionModel:
    """Reads from SUMO each new vehicle's junction model as SUMO holds it."""

    def __init__(self) -> None:
        self.risk: dict[str, tuple[float, float]] = {}

    def observe(self, snap) -> None:
        import libsumo

        for v in snap.ids:
            if v not in self.risk:
                p = libsumo.vehicletype.getParameter(f"t_{v}", "junctionModel.jmIgnoreFoeProb")
                self.risk[v] = (float(p or 0.0), libsumo.vehicle.getImpatience(v))


@pytest.mark.sumo
def test_rule_breaking_rate_in_sumo_equals_its_target_within_sampling_error(tmp_path):
    from gameplan_sumo.config import load_scenario
    from gameplan_sumo.run import prepare_run, run

    prep = prepare_run(
        load_scenario(
            "intersection",
            [
                "duration_s=180",
                "drain_s=30",
                "demand.veh_per_hour=900",
                "drivers.aggressive_share=0.5",
                f"drivers.sumo_rule_breaking={{aggressive: {TARGET}}}",
                "seed=11",
            ],
        ),
        ssm=False,
    )
    seen = SumoJunctionModel()
    run(prep, tmp_path, observers=[seen])
    truth = pd.read_parquet(tmp_path / "vehicles.parquet").set_index("vehicle_id")
    aggressive = [v for v in seen.risk if truth.loc[v, "aggressive"]]
    breaking = [v for v in aggressive if seen.risk[v][0] > 0 and seen.risk[v][1] > 0]
    n, k = len(aggressive), len(breaking)
    assert n >= 80
    assert stats.binomtest(k, n, TARGET).pvalue > 0.01, f"{k} of {n} against {TARGET}"
    assert set(breaking) == {v for v in aggressive if truth.loc[v, "breaks_sumo_rules"]}
    calm = [v for v in seen.risk if not truth.loc[v, "aggressive"]]
    assert calm and all(seen.risk[v] == (0.0, 0.0) for v in calm)
