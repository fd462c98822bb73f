"""Vehicles on a feeder (the lane before an approach too short to stop on) have a known
movement, from their route, and are held only if they take the short approach (pure)."""

from __future__ import annotations

import numpy as np

from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.bidding import FifoBids
from gameplan_sumo.control.turns import TurnController
from gameplan_sumo.model.commands import HoldAtStopLine
from gameplan_sumo.model.network import Feeder, JunctionModel, Link
from gameplan_sumo.model.snapshot import Snapshot

#: J's approach from the west (S_0) is 8 m long; F_0 feeds it, and also leads to a side
#: street X (which is not J's). S->E (link 0) crosses N->S2 (link 1); S->N2 (link 2) does not.
J = JunctionModel(
    "J",
    "priority",
    ("S_0", "N_0"),
    (8.0, 120.0),
    ("E", "S2", "N2"),
    (
        Link(0, "S_0", "E", "E_0", ":J_0_0", "s", "m"),
        Link(1, "N_0", "S2", "S2_0", ":J_1_0", "s", "m"),
        Link(2, "S_0", "N2", "N2_0", ":J_2_0", "r", "m"),
    ),
    foes=frozenset({(0, 1), (1, 0)}),
    feeders=(Feeder("F_0", "S_0", 100.0, 8.0, "K"),),
)


def _snap(t, rows):
    """rows: (id, lane, pos, speed, next edge, edge after)"""
    ids, lanes, pos, speed, nxt, after = zip(*rows, strict=True)
    z = np.zeros(len(ids))
    return Snapshot(
        t, ids, z, z, np.array(speed, float), z, lanes, np.array(pos, float), nxt, after
    )


def _controller():
    return TurnController(
        {"J": J}, FifoBids(), "fifo", ControlConfig(), True, np.random.default_rng(0)
    )


def test_a_feeder_vehicle_is_held_at_the_feeder_end_with_its_movement_from_the_route():
    ctl = _controller()
    cmds = ctl.decide(
        _snap(0, [("a", "F_0", 60.0, 10.0, "S", "E"), ("n", "N_0", 110.0, 0.0, "S2", "")])
    )
    hold = next(c for c in cmds if isinstance(c, HoldAtStopLine) and c.vehicle == "a")
    assert (hold.edge, hold.lane_index, hold.pos_m) == ("F", 0, 99.0), "not on the 8 m lane"
    assert J.movement("F_0", "S", "E").index == 0
    assert J.movement("F_0", "S", "N2").index == 2


def test_a_vehicle_on_the_feeder_that_does_not_take_the_short_approach_is_not_held():
    ctl = _controller()
    cmds = ctl.decide(_snap(0, [("side", "F_0", 90.0, 10.0, "X", "X2")]))
    assert not [c for c in cmds if isinstance(c, HoldAtStopLine)]
    assert J.movement("F_0", "X", "X2") is None
    assert ctl.held_agents("J") == []


def test_compatible_feeder_and_cross_movements_go_together():
    ctl = _controller()
    # a turns right (S->N2), which does not cross n (N->S2): both go; b (S->E) would wait
    rows = [("a", "F_0", 95.0, 0.0, "S", "N2"), ("n", "N_0", 115.0, 0.0, "S2", "")]
    released = {c.vehicle for c in ctl.decide(_snap(0, rows)) if type(c).__name__ == "Release"}
    assert released == {"a", "n"}


def test_a_feeder_lane_feeding_two_approach_lanes_takes_the_movement_of_the_one_that_goes_on():
    """fkk_in: feeder 737320747#4_3 feeds approach lanes _3 and _4 of gneJ21; only _3 goes on
    to the vehicle's edge after. Its movement was taken as the approach edge's first one (from
    _1), and it crossed a truck that movement did not meet."""
    import dataclasses

    from gameplan_sumo.model.network import Lane

    two = dataclasses.replace(
        J,
        incoming_lanes=("S_0", "S_1", "S_2", "N_0"),
        incoming_lane_length_m=(8.0, 8.0, 8.0, 120.0),
        links=(
            Link(0, "S_0", "E", "E_0", ":J_0_0", "s", "m"),
            Link(1, "N_0", "S2", "S2_0", ":J_1_0", "s", "m"),
            Link(2, "S_1", "E", "E_1", ":J_2_0", "s", "m"),
        ),
        feeders=(
            Feeder("F_1", "S_1", 100.0, 8.0, "K"),
            Feeder("F_1", "S_2", 100.0, 8.0, "K"),
        ),
    )
    assert two.movement("F_1", "S", "E").index == 2, "from S_1, which F_1 feeds"
    assert two.feeds("F_1") == ("S_1", "S_2") and two.fed_by("F_1") == "S_1"
    assert two.feeds("N_0") == () and Lane.of("S_1").edge == "S"
