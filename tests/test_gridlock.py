"""Gridlock across junctions: waits-for cycles found while they form and dissolved by the
controller (pure, no SUMO; the SUMO side is measured in docs/results/saturation)."""

from __future__ import annotations

import numpy as np

from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.gridlock import GridlockGuard, cycles
from gameplan_sumo.control.turns import TurnController
from gameplan_sumo.model.commands import Release
from gameplan_sumo.model.network import JunctionModel, Link

from .conftest import make_snapshot
from .test_control import FixedBids


def test_cycles_are_the_strongly_connected_groups_of_the_waits_for_graph():
    assert cycles([("A", "B"), ("B", "C"), ("C", "A"), ("C", "D")]) == [{"A", "B", "C"}]
    assert cycles([("A", "B"), ("B", "C")]) == [], "a chain is spillback, no cycle"
    assert cycles([("A", "A")]) == [{"A"}]


def test_the_guard_holds_a_cycles_lanes_from_outside_until_it_has_cleared():
    guard = GridlockGuard({"A2B_0": "B", "B2A_0": "A", "A2Z_0": "Z", "X2A_0": "A"}, clear_s=10.0)
    guard.note_blocked("B2A_0", "A2B_0")  # the lead on B2A_0 (at A) waits for room on A2B_0
    guard.note_blocked("X2A_0", "A2Z_0")  # waits for Z's queue, which waits for nobody
    guard.note_blocked("A2B_0", "B2A_0")
    guard.update(0.5)
    (found,) = guard.found
    assert found.junctions == ("A", "B") and found.lanes == ("A2B_0", "B2A_0")
    assert not guard.admits("X2A_0", "A2B_0"), "from outside into the cycle"
    assert guard.admits("B2A_0", "A2B_0"), "within the cycle"
    assert guard.admits("X2A_0", "A2Z_0")
    assert guard.leaves("B2A_0", "A2Z_0") and not guard.leaves("B2A_0", "A2B_0")
    guard.update(5.0)  # the cycle is no longer seen...
    assert guard.active and not guard.admits("X2A_0", "A2B_0"), "...but has not cleared yet"
    guard.update(10.5)
    assert not guard.active and guard.admits("X2A_0", "A2B_0")
    assert len(guard.found) == 1


def test_queues_that_meet_head_on_are_no_cycle_of_lanes():
    """A's lead from the side waits for A2B_0 (queued at B), B's for B2A_0 (queued at A):
    the junctions wait for each other, but neither queue waits for the other's lane."""
    guard = GridlockGuard({"A2B_0": "B", "B2A_0": "A", "X2A_0": "A", "X2B_0": "B"})
    guard.note_blocked("X2A_0", "A2B_0")
    guard.note_blocked("X2B_0", "B2A_0")
    guard.update(0.5)
    assert guard.found == [] and not guard.active


def _ring_of_two():
    """A and B feed each other (A2B_0 is B's approach, B2A_0 is A's); each also has
    approaches from outside (X, Y) and an exit out of the pair (Z)."""

    def junction(jid, other):
        ring_in, ring_out = f"{other}2{jid}_0", f"{jid}2{other}"
        links = (
            Link(0, ring_in, ring_out, f"{ring_out}_0", f":{jid}_0_0", "s", "="),
            Link(1, f"X2{jid}_0", ring_out, f"{ring_out}_0", f":{jid}_1_0", "r", "="),
            Link(2, ring_in, f"{jid}2Z", f"{jid}2Z_0", f":{jid}_2_0", "l", "="),
            Link(3, f"Y2{jid}_0", f"{jid}2Z", f"{jid}2Z_0", f":{jid}_3_0", "s", "="),
        )
        foes = frozenset({(0, 1), (1, 0), (2, 3), (3, 2), (1, 2), (2, 1)})
        lanes = (ring_in, f"X2{jid}_0", f"Y2{jid}_0")
        return JunctionModel(
            jid, "right_before_left", lanes, (100.0,) * 3, (ring_out, f"{jid}2Z"), links, foes
        )

    return {"A": junction("A", "B"), "B": junction("B", "A")}


def _controller(bids, gridlock_clear_s=20.0):
    return TurnController(
        _ring_of_two(),
        FixedBids(bids),
        "fifo",
        ControlConfig(gridlock_clear_s=gridlock_clear_s),
        True,
        np.random.default_rng(0),
    )


def _released(commands):
    return sorted(c.vehicle for c in commands if isinstance(c, Release))


#: Both ring lanes queued back to their starts; the lead of each waits for room on the ring
#: lane ahead (a0 at A for A2B_0, b1 at B for B2A_0): a cycle of lanes. x, from outside,
#: waits for A2B_0 too.
_CYCLE = [
    ("qa", "B2A_0", 4.0, 0.0),
    ("qb", "A2B_0", 4.0, 0.0),
    ("a0", "B2A_0", 99.0, 0.0, "A2B"),
    ("b1", "A2B_0", 99.0, 0.0, "B2A"),
    ("x", "X2A_0", 99.0, 0.0, "A2B"),
]


def _form_cycle(ctl):
    for t in (0.0, 0.5):
        assert _released(ctl.decide(make_snapshot(t, _CYCLE))) == []


def test_room_on_a_cycles_lane_goes_to_the_cycle_not_to_an_entry_from_outside():
    """qb moves on, so A2B_0 has room: x (from outside, first in the order) and a0 (in the
    cycle) both want it. While the cycle is being dissolved a0 gets it; otherwise x."""
    for clear_s, expected in ((20.0, ["a0"]), (0.0, ["x"])):
        ctl = _controller({"x": 9.0, "a0": 1.0}, gridlock_clear_s=clear_s)
        _form_cycle(ctl)
        room = [("qb", "A2B_0", 30.0, 8.0) if v[0] == "qb" else v for v in _CYCLE]
        assert _released(ctl.decide(make_snapshot(1.0, room))) == expected
        assert len(ctl.events.gridlocks) == (1 if clear_s else 0)


def test_a_vehicle_leaving_the_cycle_goes_ahead_of_the_auction_order():
    """a0 has gone; the next on B2A_0, a1, turns out of the pair, and a2 (from Y, bid
    higher) merges onto A2Z too: while the cycle is being dissolved a1 goes first; otherwise
    the auction decides."""
    for clear_s, expected in ((20.0, ["a1"]), (0.0, ["a2"])):
        ctl = _controller({"a2": 9.0, "a1": 1.0, "x": 5.0}, gridlock_clear_s=clear_s)
        _form_cycle(ctl)
        arrive = [("a1", "B2A_0", 99.0, 0.0, "A2Z"), ("a2", "Y2A_0", 99.0, 0.0, "A2Z")]
        rest = [v for v in _CYCLE if v[0] != "a0"]
        assert _released(ctl.decide(make_snapshot(1.0, rest + arrive))) == expected
