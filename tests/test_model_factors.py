"""The human model's assumptions as factors (pure, no SUMO): how the hazard depends on v,
what compliers keep of their junction risk, junction risk drawn apart from v, partial
deployment, and each factor's bad values named by key."""

from __future__ import annotations

import numpy as np
import pytest

from gameplan_sumo.config import load_scenario
from gameplan_sumo.control.events import ControllerEvents
from gameplan_sumo.drivers.population import (
    AGGRESSIVE,
    CONSERVATIVE,
    JUNCTION_RISK_PARAMS,
    Driver,
    deploy,
    draw_drivers,
    redraw_junction_risk,
)
from gameplan_sumo.drivers.reactions import Drivers
from gameplan_sumo.drivers.settings import IncentiveConfig
from gameplan_sumo.model.agents import ActiveAgentIndex
from gameplan_sumo.model.commands import SetJunctionRisk
from gameplan_sumo.model.errors import ScenarioError

from .conftest import make_snapshot
from .test_control import JUNCTION


class HeldEverybody:
    """A turn-order controller as the drivers see it: every vehicle of ``held`` is held at C."""

    def __init__(self, held: list[str]) -> None:
        self.held = sorted(held)
        self.events = ControllerEvents()
        self.controlled_lanes = frozenset({"N2C_0", "W2C_0", "S2C_0", "E2C_0"})

    junction_ids = ("C",)

    def turn_order(self, junction):
        return tuple(self.held)

    def held_agents(self, junction):
        return list(self.held)

    def auction_of(self, junction):
        return 0

    def movement(self, junction, lane, next_edge):
        return None

    def note_defection(self, vehicle, junction, link, now_s):
        pass


def _driver(v: float, **kw) -> Driver:
    cls = AGGRESSIVE if v >= 0.6 else CONSERVATIVE
    return Driver(cls.name, v, cls.vtype_params(v), cls.color, **kw)


def _hazards(valuations: dict[str, float], shape: str, trigger="impatience") -> dict[str, float]:
    """Every driver's hazard [1/s] after 12 s of waiting, held at C."""
    drivers = Drivers(
        {vid: _driver(v) for vid, v in valuations.items()},
        IncentiveConfig(trigger=trigger, hazard_shape=shape, base_rate_per_s=0.04),
        np.random.default_rng(0),
        0.5,
        ActiveAgentIndex([JUNCTION], 50.0),
    )
    ctl = HeldEverybody(list(valuations))
    drivers.hazard_rates(make_snapshot(0.0, []), ctl)  # the waiting clocks start
    rates = drivers.hazard_rates(make_snapshot(12.0, []), ctl)
    return {vid: rate for vid, (_, rate, _) in rates.items()}


VALUATIONS = {"a": 0.05, "b": 0.3, "c": 0.62, "d": 0.8, "e": 0.97, "f": 0.15}


def _permuted(valuations: dict[str, float], seed: int) -> dict[str, float]:
    ids = list(valuations)
    values = np.random.default_rng(seed).permutation(list(valuations.values()))
    return dict(zip(ids, map(float, values), strict=True))


def test_with_the_v_free_hazard_permuting_valuations_changes_no_drivers_hazard():
    """Metamorphic: each driver's hazard is a function of what it perceives, not of v."""
    base = _hazards(VALUATIONS, "none")
    assert min(base.values()) > 0
    for seed in range(5):
        assert _hazards(_permuted(VALUATIONS, seed), "none") == base
    # and the property can fail: with the hazard proportional to v it does change
    prop = _hazards(VALUATIONS, "proportional")
    assert _hazards(_permuted(VALUATIONS, 0), "proportional") != prop


def test_the_v_free_hazard_keeps_the_mean_rate():
    none, prop = _hazards(VALUATIONS, "none"), _hazards(VALUATIONS, "proportional")
    assert np.mean(list(none.values())) == pytest.approx(np.mean(list(prop.values())))
    assert len(set(none.values())) == 1


def test_the_class_hazard_is_v_free_within_a_class_only():
    cls = _hazards(VALUATIONS, "class")
    swapped = dict(VALUATIONS, a=VALUATIONS["b"], b=VALUATIONS["a"])  # two conservative
    assert _hazards(swapped, "class") == cls
    assert cls["a"] == cls["b"] < cls["c"] == cls["d"]  # conservative < aggressive
    across = dict(VALUATIONS, a=VALUATIONS["e"], e=VALUATIONS["a"])  # class swap
    assert _hazards(across, "class") != cls


def _comply_commands(risk: str, commandable: bool = True) -> list:
    drivers = Drivers(
        {"x": _driver(0.9, commandable=commandable)},
        IncentiveConfig(complier_risk=risk),
        np.random.default_rng(0),
        0.5,
        ActiveAgentIndex([JUNCTION], 50.0),
        defect=False,
    )
    return drivers.step(make_snapshot(1.0, [("x", "N2C_0", 150.0, 10.0)]), HeldEverybody([]))


def test_compliers_junction_risk_is_zeroed_or_kept():
    assert _comply_commands("zeroed") == [SetJunctionRisk("x", "t_x", 0.0, 0.0, 0.0)]
    assert _comply_commands("kept") == []


def test_an_uncommandable_vehicle_never_becomes_a_complier_nor_a_held_driver():
    assert _comply_commands("zeroed", commandable=False) == []
    drivers = Drivers(
        {"x": _driver(0.9, commandable=False), "y": _driver(0.9)},
        IncentiveConfig(base_rate_per_s=1.0),
        np.random.default_rng(0),
        0.5,
        ActiveAgentIndex([JUNCTION], 50.0),
    )
    ctl = HeldEverybody(["x", "y"])
    assert set(drivers.hazard_rates(make_snapshot(0.0, []), ctl)) == {"y"}


def test_junction_risk_drawn_independently_of_v_within_its_class():
    base = draw_drivers(4000, np.random.default_rng(3), aggressive_share=0.5)
    free = redraw_junction_risk(base, np.random.default_rng(4))
    assert [(d.driver_class, d.valuation) for d in free] == [
        (d.driver_class, d.valuation) for d in base
    ]
    for d, f in zip(base, free, strict=True):
        rest = {k: x for k, x in d.vtype_params.items() if k not in JUNCTION_RISK_PARAMS}
        assert {k: f.vtype_params[k] for k in rest} == rest
    aggr = [(d, f) for d, f in zip(base, free, strict=True) if d.aggressive]
    v = np.array([d.valuation for d, _ in aggr])
    for name in ("jmIgnoreFoeProb", "jmIgnoreJunctionFoeProb"):
        before = np.array([d.vtype_params[name] for d, _ in aggr])
        after = np.array([f.vtype_params[name] for _, f in aggr])
        assert np.corrcoef(v, before)[0, 1] > 0.99  # by valuation: a function of v
        assert abs(np.corrcoef(v, after)[0, 1]) < 0.06  # independent: uncorrelated
        lo, hi = AGGRESSIVE.params[name]
        assert lo <= after.min() and after.max() <= hi  # still the class's range


def test_deployment_share_is_realised_within_sampling_error():
    drivers = deploy(draw_drivers(20_000, np.random.default_rng(0)), np.random.default_rng(1), 0.7)
    assert np.mean([d.commandable for d in drivers]) == pytest.approx(0.7, abs=0.01)
    full = deploy(drivers, np.random.default_rng(1), 1.0)
    assert all(d.commandable for d in full)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("incentive.hazard_shape=sqrt", "incentive.hazard_shape: must be one of"),
        ("incentive.complier_risk=halved", "incentive.complier_risk: must be one of"),
        ("drivers.junction_risk=random", "drivers.junction_risk: must be one of"),
        ("drivers.commandable_share=1.5", "drivers.commandable_share: must be in [0, 1]"),
        ("drivers.sumo_rule_breaking={angry: 0.1}", "drivers.sumo_rule_breaking.angry: unknown"),
        ("drivers.sumo_rule_breaking={aggressive: 2}", "drivers.sumo_rule_breaking.aggressive"),
    ],
)
def test_bad_factor_values_are_named_by_key(override, message):
    with pytest.raises(ScenarioError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_scenario("intersection", [override])


def test_rule_breaking_is_only_for_sumos_rules():
    ok = load_scenario("intersection", ["drivers.sumo_rule_breaking={aggressive: 0.1}"])
    assert ok.drivers.sumo_rule_breaking == {"aggressive": 0.1}
    with pytest.raises(ScenarioError, match="drivers.sumo_rule_breaking: only for strategy sumo"):
        load_scenario(
            "intersection", ["strategy=fifo", "drivers.sumo_rule_breaking={aggressive: 0.1}"]
        )
