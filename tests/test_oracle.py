"""The ``oracle`` ablation: bids equal the hidden valuations, handed over only through the
drivers' audited lookup, and no other strategy is handed them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from gameplan_sumo.config import load_scenario
from gameplan_sumo.control import (
    ControlConfig,
    StrategyContext,
    available_strategies,
    strategy_factory,
)
from gameplan_sumo.control.oracle import OracleBids, OracleController, ReadsHiddenValuations
from gameplan_sumo.drivers.reactions import Drivers
from gameplan_sumo.drivers.settings import IncentiveConfig
from gameplan_sumo.model.agents import ActiveAgentIndex

from .test_control import JUNCTION, snap
from .test_reactions import driver

VALUATIONS = {"a": 0.12, "b": 0.93, "c": 0.71}


def _connected_oracle() -> tuple[OracleController, Drivers]:
    ctl = OracleController(
        {"C": JUNCTION}, OracleBids(), "oracle", ControlConfig(), False, np.random.default_rng(0)
    )
    drivers = Drivers(
        {v: driver(x) for v, x in VALUATIONS.items()},
        IncentiveConfig(),
        np.random.default_rng(1),
        0.5,
        ActiveAgentIndex([JUNCTION], 50.0),
        defect=False,
    )
    drivers.connect(ctl)
    return ctl, drivers


def test_oracle_bids_equal_the_hidden_valuations():
    ctl, _ = _connected_oracle()
    ctl.decide(snap(0, [("a", "N2C_0", 99, 0), ("b", "W2C_0", 99, 0), ("c", "S2C_0", 99, 0)]))
    auction = ctl.events.auctions[-1]
    assert dict(zip(auction.order, auction.bids, strict=True)) == VALUATIONS
    assert auction.order[0] == "b", "the highest valuation moves first"


def test_an_unconnected_oracle_refuses_to_bid():
    with pytest.raises(RuntimeError, match="no valuations connected"):
        OracleBids().bids("C", ["a"], {}, {}, 0.0)
    assert OracleBids().bids("C", [], {}, {}, 0.0) == {}


@pytest.fixture(scope="module")
def context() -> StrategyContext:
    from gameplan_sumo.behavior import context_for
    from gameplan_sumo.run import prepare_run

    prep = prepare_run(load_scenario("intersection"))
    s = prep.scenario
    return StrategyContext(
        network=prep.network,
        control=s.control,
        concurrent=s.concurrent,
        behavior=s.behavior,
        profile_context=context_for(prep.network, s.step_length_s, s.speed_limit_m_s),
        rng=np.random.default_rng(0),
    )


def test_no_other_strategy_is_handed_the_valuations(context):
    fields = {f.name for f in dataclasses.fields(StrategyContext)}
    assert not fields & {"vehicles", "drivers", "valuations", "truth", "ground_truth"}
    readers = []
    for name in available_strategies():
        controller = strategy_factory(name)(context)
        if isinstance(controller, ReadsHiddenValuations):
            readers.append(name)
    assert readers == ["oracle"]
    _, drivers = _connected_oracle()
    handed = []

    class Spy:  # a controller that asks for the lookup without declaring hidden information
        uses_hidden_information = False

        def connect_valuations(self, lookup):
            handed.append(lookup)

    drivers.connect(Spy())
    drivers.connect(strategy_factory("gameplan")(context))
    assert handed == []


@pytest.mark.sumo
def test_oracle_bids_in_real_sumo_are_the_drivers_valuations(simulate):
    summary, out = simulate(
        "intersection",
        "strategy=oracle",
        "demand.mode=episode",
        "demand.episode_vehicles=8",
        "demand.episode_count=2",
        "drivers.aggressive_count=3",
        "drain_s=60",
    )
    auctions = pd.read_parquet(out / "auctions.parquet")
    truth = pd.read_parquet(out / "vehicles.parquet").set_index("vehicle_id")["valuation"]
    pairs = [
        (v, b)
        for order, bids in zip(auctions["order"], auctions["bids"], strict=True)
        for v, b in zip(order, bids, strict=True)
    ]
    assert len(pairs) >= 8 and summary.control.auctions >= 2
    assert all(b == truth[v] for v, b in pairs)
