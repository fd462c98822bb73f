"""Release rules one at a time (pure): a vehicle on a lane that does not serve its movement
is not let go until it has changed lanes, and does not block anyone meanwhile."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.rules import Candidate, OnItsLane, ReleasePass, objection
from gameplan_sumo.control.state import JunctionState
from gameplan_sumo.control.turns import TurnController
from gameplan_sumo.model.commands import CommandRefused, HoldAtStopLine, Release
from gameplan_sumo.model.network import Feeder, JunctionModel, Link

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


def _controller(junction: JunctionModel, bids: dict[str, float], **settings) -> TurnController:
    """A concurrent turn controller on ``junction`` with fixed bids."""
    return TurnController(
        {junction.id: junction},
        FixedBids(bids),
        "fixed",
        ControlConfig(**settings),
        True,
        np.random.default_rng(0),
    )


def test_the_rule_objects_to_a_vehicle_that_must_change_lanes_and_stands_it_aside():
    walk = ReleasePass(JunctionState(J), make_snapshot(0, []), {}, True)
    wrong = Candidate("v", "W_0", 1, "N_0", on_its_lane=False)
    rule = objection((OnItsLane(),), walk, wrong)
    assert rule is not None and rule.stands_aside
    assert objection((OnItsLane(),), walk, Candidate("w", "W_1", 1, "N_0")) is None


def test_a_vehicle_on_the_wrong_lane_is_held_on_its_movement_s_lane_and_waits_aside():
    ctl = _controller(J, {"v": 9.0, "s": 1.0})
    # v is on the straight-on lane but turns left (its route goes to N): first in the order
    rows = [("v", "W_0", 149.0, 0.0, "N"), ("s", "S_0", 149.0, 0.0, "N2")]
    cmds = ctl.decide(make_snapshot(0, rows))
    hold = next(c for c in cmds if isinstance(c, HoldAtStopLine) and c.vehicle == "v")
    assert (hold.edge, hold.lane_index) == ("W", 1), "held where its movement starts"
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["s"], "s does not wait for v"
    cmds = ctl.decide(make_snapshot(1, [("v", "W_1", 140.0, 2.0, "N")]))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["v"], "on its lane: it goes"


#: A crossing with its geometry: movement 0 (W->E) crosses movement 1 (S->N) 8 m into its
#: 20 m path; movement 1 crosses movement 0 5 m into its own.
BOX = JunctionModel(
    "X",
    "right_before_left",
    ("W_0", "S_0"),
    (150.0, 150.0),
    ("E", "N"),
    (
        Link(0, "W_0", "E", "E_0", ":X_0_0", "s", "="),
        Link(1, "S_0", "N", "N_0", ":X_1_0", "s", "="),
    ),
    foes=frozenset({(0, 1), (1, 0)}),
    path_offsets=((":X_0_0", 0, 0.0), (":X_1_0", 1, 0.0)),
    path_length_m=((0, 20.0), (1, 20.0)),
    crossing_m=((0, 1, 8.0), (1, 0, 5.0)),
)


#: b, standing 1 m before the stop line, would take movement 1
WAITING = Candidate("b", "S_0", 1, "N_0", to_stop_line_m=1.0)


def test_a_vehicle_in_the_box_blocks_a_crossing_until_its_rear_has_passed_it():
    state = JunctionState(BOX)
    rear = BOX.rear_progress_m(0, ":X_0_0", 9.0, 5.0)  # front 9 m in: rear 4 m
    assert rear == 4.0
    assert state.blocked(1, [(0, rear, 5.0, 0.0)]), "rear 4 m, crossing at 8 m (+2 m)"
    assert not state.blocked(1, [(0, 10.5, 5.0, 0.0)]), "rear past the crossing and margin"
    long_rear = BOX.rear_progress_m(0, "E_0", 3.0, 20.0)  # a 20 m truck, front 3 m out
    assert state.blocked(1, [(0, long_rear, 20.0, 5.0)]), "its rear is still in the box"


def test_a_vehicle_that_clears_the_crossing_in_time_does_not_block_a_start_from_standstill():
    state = JunctionState(BOX)
    # b from the stop line needs ~1.7 s to reach its crossing point (6 m at 4 m/s2)
    assert WAITING.reach_s(5.0) == pytest.approx(1.732, abs=1e-3)
    fast = (0, 1.0, 5.0, 15.0)  # 9 m to clear at 15 m/s: 0.6 s (+1 s margin) < 1.7 s
    slow = (0, 1.0, 5.0, 10.0)  # 0.9 s + 1 s > 1.7 s
    stopped = (0, 1.0, 5.0, 0.0)
    assert not state.blocked(1, [fast], WAITING, margin_s=1.0)
    assert state.blocked(1, [slow], WAITING, margin_s=1.0)
    assert state.blocked(1, [stopped], WAITING, margin_s=1.0)
    unknown = (0, -math.inf, 5.0, 15.0)
    assert state.blocked(1, [unknown], WAITING, margin_s=1.0), "where it is is not known"


def test_a_vehicle_on_its_way_in_does_not_block_one_that_is_past_before_it_can_arrive():
    state = JunctionState(BOX)
    # b needs at most ~3.6 s to be past: its rear 2 m beyond its crossing (5 m), from 1 m
    # before the stop line at 2 m/s2 from standstill (a car): 1 + 5 + 2 + 5 = 13 m
    assert BOX.clear_after_m(1, 0) == 7.0
    assert WAITING.clear_s(7.0) == pytest.approx(3.606, abs=1e-3)
    truck = Candidate("t", "S_0", 1, "N_0", to_stop_line_m=1.0, length_m=12.0)
    assert truck.clear_s(7.0) == pytest.approx(6.325, abs=1e-3), "a long one: 1 m/s2, 20 m"
    far = (0, -205.0, 5.0, 10.0)  # front 200 m before the stop line at 10 m/s: >= 6.6 s away
    near = (0, -35.0, 5.0, 10.0)  # front 30 m out: 2.3 s away at the earliest
    assert not state.blocked(1, [far], WAITING, margin_s=1.0)
    assert state.blocked(1, [near], WAITING, margin_s=1.0)


def test_a_turn_is_no_faster_than_its_path_allows_and_may_wait_at_its_internal_stop():
    # from the stop line at 12 m/s into a turn limited to 5 m/s: no faster than 4 m/s in it
    turning = Candidate("b", "S_0", 1, "N_0", to_stop_line_m=1.0, speed_m_s=12.0, box_speed_m_s=5.0)
    assert turning.clear_s(7.0) == pytest.approx(13.0 / 4.0)
    straight = Candidate("b", "S_0", 1, "N_0", to_stop_line_m=1.0, speed_m_s=12.0)
    assert straight.clear_s(7.0) < 1.1
    # it may wait with its front 9 m in: a crossing its rear passes before that is bounded,
    # one it must pass its stop for is not
    waits = Candidate("b", "S_0", 1, "N_0", to_stop_line_m=1.0, stop_in_box_m=9.0)
    assert waits.clear_s(3.0) < math.inf
    assert waits.clear_s(7.0) == math.inf
    # a released vehicle that may still wait at its internal stop does not clear "first"
    state = JunctionState(dataclasses.replace(BOX, internal_stop_m=((0, 6.0),)))
    fast = (0, -4.0, 5.0, 15.0)  # front 1 m past the line, stop at 6 m, clear at 10 m
    assert state.blocked(1, [fast], WAITING, margin_s=1.0)
    assert not JunctionState(BOX).blocked(1, [(0, 1.0, 5.0, 15.0)], WAITING, margin_s=1.0)


def test_an_agent_may_go_before_a_conflicting_one_ahead_only_if_it_holds_it_up_in_no_case():
    from gameplan_sumo.control.rules import ClearJunction

    walk = ReleasePass(JunctionState(BOX), make_snapshot(0, []), {}, True, margin_s=1.0)
    near_ahead = Candidate("a", "W_0", 0, "E_0", to_stop_line_m=1.0)
    far_ahead = Candidate("a", "W_0", 0, "E_0", to_stop_line_m=150.0, speed_m_s=2.0)
    walk.ahead = [near_ahead]
    assert not ClearJunction().allows(walk, WAITING), "a, let go now, would meet b"
    walk.ahead = [far_ahead]
    assert ClearJunction().allows(walk, WAITING), "a cannot get there before b is past"


def _refused_u(bids: dict[str, float], first: list, then: list) -> list:
    """A controller on J: ``first`` seen (every hold placed), u's hold refused (too close to
    brake: an uncontrolled arrival), then the commands for ``then``."""
    ctl = _controller(J, bids)
    cmds = ctl.decide(make_snapshot(0, first))
    hold_u = next(c for c in cmds if isinstance(c, HoldAtStopLine) and c.vehicle == "u")
    ctl.note_refused([CommandRefused(hold_u, "too close to brake")], 0.0)
    return ctl.decide(make_snapshot(1, then))


def test_an_unheld_arrival_queued_behind_a_held_vehicle_blocks_nobody_until_it_can_go():
    # u turns left from W_1 (crossing s's movement); far out, every vehicle gets a hold
    far = [("lead", "W_1", 90.0, 10.0, "N"), ("u", "W_1", 80.0, 10.0, "N")]
    far.append(("s", "S_0", 60.0, 10.0, "N2"))
    # queued behind the held lead, u cannot reach the junction before it: s goes
    near = [("lead", "W_1", 149.0, 0.0, "N"), ("u", "W_1", 140.0, 2.0, "N")]
    cmds = _refused_u({"s": 9.0, "lead": 1.0}, far, [*near, ("s", "S_0", 149.0, 0.0, "N2")])
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["s"]
    # first on its lane, u is on its way in: s waits for it
    cmds = _refused_u(
        {"s": 9.0},
        far[1:],
        [("u", "W_1", 145.0, 5.0, "N"), ("s", "S_0", 149.0, 0.0, "N2")],
    )
    assert not [c for c in cmds if isinstance(c, Release)], "u blocks s"


def test_the_watchdog_never_forces_a_vehicle_into_one_standing_across_its_path():
    ctl = _controller(BOX, {"a": 9.0, "b": 1.0}, watchdog_s=5.0)
    first = [("a", "W_0", 149.0, 0.0, "E"), ("b", "S_0", 149.0, 0.0, "N")]
    released = [c.vehicle for c in ctl.decide(make_snapshot(0, first)) if isinstance(c, Release)]
    assert released == ["a"]
    # a stops in the box across b's path (its rear 4 m along, short of clearing it at 10 m)
    for t in range(1, 12):
        cmds = ctl.decide(make_snapshot(t, [("a", ":X_0_0", 9.0, 0.0), first[1]]))
        assert not [c for c in cmds if isinstance(c, Release)], f"forced into a at {t} s"
    # once a is out of the way, the watchdog may force b
    cmds = ctl.decide(make_snapshot(12, [("a", ":X_0_0", 15.0, 0.0), first[1]]))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["b"]


def test_a_vehicle_on_the_junction_is_never_assumed_to_let_one_pass_first():
    """SUMO makes a released vehicle yield to one already on the junction (speed mode 23),
    maybe standing in that one's path: the candidate goes first only while the other is not
    on the junction yet."""
    long_path = dataclasses.replace(
        BOX, path_length_m=((0, 70.0), (1, 20.0)), crossing_m=((0, 1, 60.0), (1, 0, 5.0))
    )
    state = JunctionState(long_path)
    on_its_way = (0, -6.0, 5.0, 0.0)  # front 1 m before the line, 61 m from the crossing
    on_it = (0, -4.0, 5.0, 0.0)  # front 1 m in, 59 m from the crossing
    assert not state.blocked(1, [on_its_way], WAITING, margin_s=1.0), "b is past long before"
    assert state.blocked(1, [on_it], WAITING, margin_s=1.0), "on the junction: b would yield"


def test_the_watchdog_counts_from_when_a_held_agent_came_not_from_the_last_release():
    ctl = _controller(J, {"a": 9.0, "b": 1.0}, watchdog_s=5.0)
    cmds = ctl.decide(make_snapshot(0, [("a", "W_1", 149.0, 0.0, "N")]))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["a"]
    standing = ("a", ":J_1_0", 3.0, 0.0)  # a waits in the box (its path not known here)
    for t in range(1, 30):
        ctl.decide(make_snapshot(t, [standing]))
    b = ("b", "S_0", 149.0, 0.0, "N2")  # crosses a's left turn; comes 29 s after a went
    state = ctl.junctions["J"]
    for t in range(30, 35):
        cmds = ctl.decide(make_snapshot(t, [standing, b]))
        assert not [c for c in cmds if isinstance(c, Release)], f"b forced {t - 30} s after it came"
        assert state.stuck_since(["b"], t) == 30.0
    cmds = ctl.decide(make_snapshot(35, [standing, b]))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["b"], "it waited 5 s"


def test_flowing_traffic_stops_before_the_line_for_one_standing_in_the_box():
    from gameplan_sumo.control.flowing import FlowingTraffic
    from gameplan_sumo.model.commands import SetSpeed

    flowing = FlowingTraffic(ControlConfig(), {})
    slowed: set[str] = set()
    (slow,) = flowing.yield_to(slowed, "m", 14.0, True)
    assert slow == SetSpeed("m", 7.0), "half its speed: it only slows"
    (far,) = flowing.yield_to(slowed, "m", 14.0, True, stop_in_m=60.0)
    assert far.speed_m_s == 7.0, "far out, slowing is enough"
    (near,) = flowing.yield_to(slowed, "m", 7.0, True, stop_in_m=4.0)
    assert near.speed_m_s == pytest.approx(math.sqrt(2 * 3.0 * 3.0)), "3 m/s2 to 1 m short"
    (at_line,) = flowing.yield_to(slowed, "m", 1.0, True, stop_in_m=0.8)
    assert at_line.speed_m_s == 0.0
    assert flowing.yield_to(slowed, "m", 0.0, False) == [SetSpeed("m", -1.0)]
    state = JunctionState(BOX)
    inside = [(0, 1.0, 5.0, 0.2), (0, 1.0, 5.0, 6.0), (0, -9.0, 5.0, 0.0)]
    assert state.standing_inside(inside) == [inside[0]], "moving or not in yet: not standing"


def test_a_released_vehicle_still_upstream_is_queued_behind_a_hold_on_its_approach():
    """Let go by a junction upstream (through another one, say), it comes onto an approach
    where a vehicle is held: it cannot get here before that one, and blocks nobody yet."""
    ctl = _controller(J, {})
    state = JunctionState(J, held={"lead"}, released={"u": 1})
    for next_edge, queued in (("W", True), ("elsewhere", False)):
        rows = [("lead", "W_1", 149.0, 0.0, "N"), ("u", ":K_0_0", 2.0, 0.0, next_edge)]
        snap = make_snapshot(0, rows)
        _, behind = state.whereabouts(snap, {"W_1": [0]}, {"lead": 0, "u": 1}, ctl.network)
        assert (behind == {"u"}) is queued, next_edge
    # on a feeder of its approach W_1 (its first on its lane there)
    fed = dataclasses.replace(J, feeders=(Feeder("F_0", "W_1", 40.0, 0.0),))
    state = JunctionState(fed, held={"lead"}, released={"u": 1})
    rows = [("lead", "W_1", 149.0, 0.0, "N"), ("u", "F_0", 30.0, 0.0, "W")]
    on_lanes = {"W_1": [0], "F_0": [1]}
    _, behind = state.whereabouts(
        make_snapshot(0, rows), on_lanes, {"lead": 0, "u": 1}, ctl.network
    )
    assert behind == {"u"}


def test_flowing_traffic_stops_only_for_one_that_may_stand_or_crawl_in_its_way():
    # flowing movement 1 yields to movement 0 (crossing 8 m into its 20 m path); slowed, it
    # would go 7 m/s: is slowing enough, or must it stop before the line?
    state, crawl = JunctionState(BOX), 7.0
    assert not state.may_stand_in_path(1, [(0, -5.0, 5.0, 1.0)], crawl), "a car setting off"
    assert not state.may_stand_in_path(1, [(0, 2.0, 5.0, 9.0)], crawl), "a car going through"
    assert state.may_stand_in_path(1, [(0, 2.0, 5.0, 0.3)], crawl), "standing in the box"
    assert state.may_stand_in_path(1, [(0, -1.0, 1.6, 3.0)], crawl), "a bicycle at 3 m/s"
    assert not state.may_stand_in_path(1, [(0, -1.0, 1.6, 9.0)], crawl), "a fast bike"
    assert state.may_stand_in_path(1, [(0, -math.inf, 5.0, 0.0)], crawl), "not in view yet"
    assert state.may_stand_in_path(1, [(None, 0.0, 5.0, 9.0)], crawl), "movement unknown"
    assert not state.may_stand_in_path(1, [(0, 11.0, 5.0, 0.0)], crawl), "past the crossing"
    waits = JunctionState(dataclasses.replace(BOX, internal_stop_m=((0, 6.0),)))
    assert waits.may_stand_in_path(1, [(0, -5.0, 5.0, 9.0)], crawl), "may wait at 6 m, in its way"
    # without a crossing (a merge): a slower car stays ahead of it on its lane (a10kw)
    merge = JunctionState(dataclasses.replace(BOX, crossing_m=()))
    assert merge.may_stand_in_path(1, [(0, -3.0, 5.0, 2.0)], crawl), "a slow car merging"
    assert not merge.may_stand_in_path(1, [(0, -3.0, 5.0, 9.0)], crawl), "a fast one merging"
    # not in view yet, on a movement that does not meet the flowing one: no reason to stop
    apart = JunctionState(dataclasses.replace(BOX, foes=frozenset()))
    assert not apart.may_stand_in_path(1, [(0, -math.inf, 5.0, 0.0)], crawl), "no foe"
