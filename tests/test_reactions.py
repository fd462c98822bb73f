"""The simulated drivers' reactions on hand-built snapshots (pure, no SUMO): triggers read
only what one driver perceives, defectors drive with their own junction model, strategic
drivers speed up on the approach."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.turns import TurnController
from gameplan_sumo.drivers.population import AGGRESSIVE, CONSERVATIVE, Driver
from gameplan_sumo.drivers.reactions import STRATEGIC_SPEEDUP, Drivers
from gameplan_sumo.drivers.settings import IncentiveConfig
from gameplan_sumo.drivers.triggers import (
    EnvyOracle,
    Impatience,
    Perception,
    Unfairness,
    make_trigger,
)
from gameplan_sumo.model.agents import ActiveAgentIndex
from gameplan_sumo.model.commands import Release, SetJunctionRisk, SetSpeedFactor, SetSpeedMode

from .test_control import JUNCTION, FixedBids, snap


def driver(v, cls=None, strategic=False):
    cls = cls or (AGGRESSIVE if v >= 0.6 else CONSERVATIVE)
    return Driver(cls.name, v, cls.vtype_params(v), cls.color, strategic)


def setup(valuations, trigger="impatience", hazard="own-junction-model", bids=None, rate=0.5):
    ctl = TurnController(
        {"C": JUNCTION},
        FixedBids(bids or {}),
        "test",
        ControlConfig(),
        False,
        np.random.default_rng(0),
    )
    settings = IncentiveConfig(trigger=trigger, base_rate_per_s=rate, hazard=hazard)
    drivers = Drivers(
        {v: driver(x) for v, x in valuations.items()},
        settings,
        np.random.default_rng(1),
        0.5,
        ActiveAgentIndex([JUNCTION], 50.0),
    )
    return ctl, drivers


def test_trigger_rates():
    p = Perception(valuation=0.8, waited_s=20.0, overtaken_by=2, envied=False)
    assert Impatience(0.01, 10.0).rate_per_s(p) == pytest.approx(0.01 * 0.8 * 2)
    assert Unfairness(0.01).rate_per_s(p) == pytest.approx(0.01 * 0.8 * 2)
    assert EnvyOracle(0.01, 10.0).rate_per_s(p) == 0.0
    assert EnvyOracle(0.01, 10.0).rate_per_s(dataclasses.replace(p, envied=True)) > 0
    assert not Impatience(1, 1).uses_hidden_information and EnvyOracle(1, 1).uses_hidden_information
    with pytest.raises(ValueError, match="unknown trigger"):
        make_trigger(IncentiveConfig(trigger="astrology"))


def _rates_of_a(trigger, others):
    """Driver a waits at C while b and c (valuations ``others``) arrive, are ranked ahead, go."""
    ctl, drivers = setup({"a": 0.5, "b": others[0], "c": others[1]}, trigger, bids={"b": 9, "c": 8})
    frames = [  # x is still on the junction at first, so that a has to wait
        snap(0, [("a", "N2C_0", 99, 0), ("x", ":C_0_0", 1, 5)]),
        snap(
            2,
            [
                ("a", "N2C_0", 99, 0),
                ("b", "W2C_0", 99, 0),
                ("c", "S2C_0", 99, 0),
                ("x", ":C_0_0", 2, 5),
            ],
        ),
        snap(4, [("a", "N2C_0", 99, 0), ("b", ":C_1_0", 1, 5), ("c", "S2C_0", 99, 0)]),
        snap(6, [("a", "N2C_0", 99, 0), ("c", ":C_2_0", 1, 5)]),
    ]
    rates = []
    for f in frames:
        ctl.decide(f)
        drivers._perceive(f, drivers.zones.traffic(f), ctl)
        rates.append(drivers.hazard_rates(f, ctl).get("a", (None, 0.0, None))[1])
    return rates


@pytest.mark.parametrize("trigger", ["impatience", "unfairness"])
def test_a_trigger_cannot_read_another_drivers_valuation(trigger):
    """Whatever the others' hidden valuations, driver a's hazard is the same."""
    assert _rates_of_a(trigger, (0.1, 0.2)) == _rates_of_a(trigger, (0.9, 0.95))


def test_the_oracle_ablation_does_read_them():
    assert _rates_of_a("envy-oracle", (0.1, 0.2)) != _rates_of_a("envy-oracle", (0.9, 0.95))


def test_unfairness_counts_later_arrivals_that_went_first():
    rates = _rates_of_a("unfairness", (0.3, 0.3))
    assert rates[1] == 0.0, "nobody has jumped the queue yet"
    assert rates[3] > rates[2] > 0, "b, then c, joined after a and went first"


def test_a_defector_drives_with_its_own_junction_model_or_blind():
    for hazard, mode in (("own-junction-model", 31), ("blind", 55)):
        ctl, drivers = setup({"a": 0.9, "b": 0.2}, hazard=hazard, rate=1e6, bids={"b": 9})
        cmds = []
        for t in (0, 1, 2, 3):
            f = snap(t, [("a", "N2C_0", 99, 0), ("b", "W2C_0", 99, 0)])
            ctl.decide(f)
            cmds += drivers.step(f, ctl)
        assert any(isinstance(c, Release) and c.vehicle == "a" for c in cmds)
        assert SetSpeedMode("a", mode) in cmds
        risk = [c for c in cmds if isinstance(c, SetJunctionRisk) and c.vehicle == "a"]
        if hazard == "blind":
            assert [r.ignore_foe_prob for r in risk] == [0.0], "only the compliance reset"
        else:
            style = AGGRESSIVE.vtype_params(0.9)
            assert risk[-1].ignore_junction_foe_prob == style["jmIgnoreJunctionFoeProb"] > 0
        assert drivers.defections and drivers.defections[0].trigger == "impatience"


def test_strategic_drivers_speed_up_before_the_zone_and_calm_down_in_it():
    ctl, drivers = setup({})
    d = driver(0.2, strategic=True)
    drivers = Drivers(
        {"s": d},
        IncentiveConfig(),
        np.random.default_rng(1),
        0.5,
        ActiveAgentIndex([JUNCTION], 20.0),
        defect=False,
        strategic_range_m=60.0,
    )
    own = d.vtype_params["speedFactor"]
    far = drivers.step(snap(0, [("s", "N2C_0", 5, 10)]), ctl)  # 95 m to go: beyond the range
    near = drivers.step(snap(1, [("s", "N2C_0", 40, 10)]), ctl)  # 60 m: speeding
    inside = drivers.step(snap(2, [("s", "N2C_0", 90, 5)]), ctl)  # 10 m: in the zone
    factors = [c.factor for c in (*far, *near, *inside) if isinstance(c, SetSpeedFactor)]
    assert factors == [pytest.approx(own * STRATEGIC_SPEEDUP), pytest.approx(own)]
