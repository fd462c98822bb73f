"""Release rules one at a time (pure): a vehicle on a lane that does not serve its movement
is not let go until it has changed lanes, and does not block anyone meanwhile."""

from __future__ import annotations

import numpy as np

from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.rules import Candidate, OnItsLane, ReleasePass, objection
from gameplan_sumo.control.state import JunctionState
from gameplan_sumo.control.turns import TurnController
from gameplan_sumo.model.commands import HoldAtStopLine, Release
from gameplan_sumo.model.network import JunctionModel, Link

from .conftest import make_snapshot
from .test_control import FixedBids

#: A two-lane approach W: its right lane W_0 goes straight on (E), its left lane W_1 turns
#: left (N); S_0 goes straight on (N2) and crosses the left turn only.
J = JunctionModel(
    "J",
    "right_before_left",
    ("W_0", "W_1", "S_0"),
    (150.0, 150.0, 150.0),
    ("E", "N", "N2"),
    (
        Link(0, "W_0", "E", "E_0", ":J_0_0", "s", "="),
        Link(1, "W_1", "N", "N_0", ":J_1_0", "l", "="),
        Link(2, "S_0", "N2", "N2_0", ":J_2_0", "s", "="),
    ),
    foes=frozenset({(1, 2), (2, 1)}),
)


def test_the_rule_objects_to_a_vehicle_that_must_change_lanes_and_stands_it_aside():
    walk = ReleasePass(JunctionState(J), make_snapshot(0, []), {}, True)
    wrong = Candidate("v", "W_0", 1, "N_0", on_its_lane=False)
    rule = objection((OnItsLane(),), walk, wrong)
    assert rule is not None and rule.stands_aside
    assert objection((OnItsLane(),), walk, Candidate("w", "W_1", 1, "N_0")) is None


def test_a_vehicle_on_the_wrong_lane_is_held_on_its_movement_s_lane_and_waits_aside():
    ctl = TurnController(
        {"J": J},
        FixedBids({"v": 9.0, "s": 1.0}),
        "fixed",
        ControlConfig(),
        True,
        np.random.default_rng(0),
    )
    # v is on the straight-on lane but turns left (its route goes to N): first in the order
    rows = [("v", "W_0", 149.0, 0.0, "N"), ("s", "S_0", 149.0, 0.0, "N2")]
    cmds = ctl.decide(make_snapshot(0, rows))
    hold = next(c for c in cmds if isinstance(c, HoldAtStopLine) and c.vehicle == "v")
    assert (hold.edge, hold.lane_index) == ("W", 1), "held where its movement starts"
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["s"], "s does not wait for v"
    cmds = ctl.decide(make_snapshot(1, [("v", "W_1", 140.0, 2.0, "N")]))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["v"], "on its lane: it goes"
