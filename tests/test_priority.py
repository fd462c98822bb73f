"""Priority junctions under ``control.priority`` (pure): with ``flow`` the major road is
never held and slows only for a vehicle already let onto the junction; minor roads go by the
turn order through its gaps. With ``auction`` every approach is held."""

from __future__ import annotations

import dataclasses

import numpy as np

from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.turns import TurnController
from gameplan_sumo.model.commands import HoldAtStopLine, Release, SetSpeed
from gameplan_sumo.model.network import JunctionModel, Link

from .conftest import make_snapshot
from .test_control import FixedBids

#: A T: the major road W->E (link 0, state M), the minor road S->E (link 1) merging into it.
T = JunctionModel(
    "C",
    "priority",
    ("W2C_0", "S2C_0"),
    (200.0, 200.0),
    ("C2E",),
    (
        Link(0, "W2C_0", "C2E", "C2E_0", ":C_0_0", "s", "M"),
        Link(1, "S2C_0", "C2E", "C2E_0", ":C_1_0", "r", "m"),
    ),
    foes=frozenset({(0, 1), (1, 0)}),
    major_lanes=frozenset({"W2C_0"}),
)


def _controller(priority="flow", bids=None):
    return TurnController(
        {"C": T},
        FixedBids(bids or {}),
        "fixed",
        ControlConfig(priority=priority, merge_gap_s=3.0),
        True,
        np.random.default_rng(0),
    )


def _snap(t, rows):
    return make_snapshot(t, rows, lambda lane: "C2E")


def test_the_major_road_is_never_held_and_does_not_slow_for_a_waiting_minor_vehicle():
    ctl = _controller(bids={"minor": 9.0, "major": 1.0})
    # the minor vehicle is first in the order, but the major one is 1.5 s away: no gap
    cmds = ctl.decide(_snap(0, [("major", "W2C_0", 170, 20), ("minor", "S2C_0", 199, 0)]))
    assert {c.vehicle for c in cmds if isinstance(c, HoldAtStopLine)} == {"minor"}
    assert not [c for c in cmds if isinstance(c, Release | SetSpeed)], "major flows on"
    cmds = ctl.decide(_snap(1, [("major", ":C_0_0", 2, 20), ("minor", "S2C_0", 199, 0)]))
    assert not [c for c in cmds if isinstance(c, Release)], "it waits while major crosses"
    cmds = ctl.decide(_snap(2, [("major", "C2E_0", 10, 20), ("minor", "S2C_0", 199, 0)]))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["minor"]


def test_the_major_road_slows_for_a_minor_vehicle_already_on_the_junction():
    ctl = _controller()
    ctl.decide(_snap(0, [("minor", "S2C_0", 199, 0)]))  # released at once: nothing near
    cmds = ctl.decide(_snap(1, [("minor", ":C_1_0", 1, 3), ("major", "W2C_0", 180, 15)]))
    assert [c for c in cmds if isinstance(c, SetSpeed) and c.vehicle == "major"]


def test_with_the_auction_setting_every_approach_is_held():
    ctl = _controller(priority="auction")
    cmds = ctl.decide(_snap(0, [("major", "W2C_0", 100, 20), ("minor", "S2C_0", 100, 10)]))
    assert {c.vehicle for c in cmds if isinstance(c, HoldAtStopLine)} == {"major", "minor"}


def test_a_ring_is_not_a_major_road():
    ring = dataclasses.replace(T, flowing_lanes=frozenset({"W2C_0"}), major_lanes=frozenset())
    ctl = TurnController(
        {"C": ring},
        FixedBids({"minor": 9.0, "major": 1.0}),
        "fixed",
        ControlConfig(merge_gap_s=3.0),
        True,
        np.random.default_rng(0),
    )
    cmds = ctl.decide(_snap(0, [("major", "W2C_0", 170, 20), ("minor", "S2C_0", 199, 0)]))
    assert SetSpeed("major", 10.0) in cmds, "ring traffic behind in the order opens a gap"


def test_the_gap_check_looks_upstream_past_a_sub_metre_ring_approach():
    """The ring lane into C is 0.5 m long; a ring vehicle 20 m before it on the lane
    upstream (the neighbouring junction's exit), at 8.5 m/s, is 2.4 s away: no entry yet."""
    from gameplan_sumo.model.network import Upstream

    ring = dataclasses.replace(
        T,
        incoming_lane_length_m=(0.5, 200.0),
        flowing_lanes=frozenset({"W2C_0"}),
        major_lanes=frozenset(),
        upstream=(
            Upstream("U_0", "W2C_0", "W2C", 40.0, 0.5),
            Upstream(":K_0_0", "W2C_0", "W2C", 0.0, 0.5),
        ),
    )
    ctl = TurnController(
        {"C": ring},
        FixedBids({}),
        "fixed",
        ControlConfig(merge_gap_s=3.0),
        True,
        np.random.default_rng(0),
    )
    coming = ("ring", "U_0", 20.0, 8.5, "W2C")
    cmds = ctl.decide(_snap(0, [coming, ("entry", "S2C_0", 199, 0)]))
    assert not [c for c in cmds if isinstance(c, Release)]
    elsewhere = ("ring", "U_0", 20.0, 8.5, "X")  # it turns off before C
    cmds = ctl.decide(_snap(0.5, [elsewhere, ("entry", "S2C_0", 199, 0)]))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["entry"]
