"""The junction controller on hand-built snapshots (pure, no SUMO)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.auction import run_auction
from gameplan_sumo.control.bidding import EconomicBids, FifoBids
from gameplan_sumo.control.turns import TurnController
from gameplan_sumo.model.commands import HoldAtStopLine, Release, SetSpeed, SetSpeedMode, SpeedMode
from gameplan_sumo.model.network import JunctionModel, Link

from .conftest import make_snapshot

# A crossing C: N->S (link 0) conflicts with W->E (link 1); S->N (link 2) conflicts with
# W->E too but not with N->S.
LINKS = (
    Link(0, "N2C_0", "C2S", "C2S_0", ":C_0_0", "s", "="),
    Link(1, "W2C_0", "C2E", "C2E_0", ":C_1_0", "s", "="),
    Link(2, "S2C_0", "C2N", "C2N_0", ":C_2_0", "s", "="),
)
FOES = frozenset({(0, 1), (1, 0), (1, 2), (2, 1)})
JUNCTION = JunctionModel(
    "C",
    "right_before_left",
    ("N2C_0", "W2C_0", "S2C_0"),
    (100.0,) * 3,
    ("C2N", "C2S", "C2E"),
    LINKS,
    FOES,
)
NEXT = {"N2C_0": "C2S", "W2C_0": "C2E", "S2C_0": "C2N"}
#: The same junction as a merge: N2C is the main road (flowing, never held).
ZIPPER = dataclasses.replace(JUNCTION, node_type="zipper", flowing_lanes=frozenset({"N2C_0"}))


class FixedBids(FifoBids):
    def __init__(self, bids):
        self.fixed = bids

    def bids(self, junction, agents, queued, zone_entry_s, now_s):
        return {a: self.fixed.get(a, 0.0) for a in agents}


def snap(t, vehicles):
    """vehicles: (id, lane, lane_pos, speed)"""
    return make_snapshot(t, vehicles, lambda lane: NEXT.get(lane, "C2E"))


def controller(concurrent=True, bidder=None, junction=JUNCTION, junctions=None, **settings):
    """A FIFO-strategy controller of ``junctions`` (default: C alone); ``settings``: control keys."""
    return TurnController(
        junctions or {"C": junction},
        bidder or FifoBids(),
        "fifo",
        ControlConfig(**settings),
        concurrent,
        np.random.default_rng(0),
    )


def released(commands):
    return sorted(c.vehicle for c in commands if isinstance(c, Release))


def test_every_approaching_vehicle_is_held_at_its_stop_line():
    ctl = controller()
    cmds = ctl.decide(snap(0, [("a", "N2C_0", 10, 10), ("b", "W2C_0", 20, 10)]))
    holds = {c.vehicle: c for c in cmds if isinstance(c, HoldAtStopLine)}
    assert holds["a"] == HoldAtStopLine("a", "N2C", 0, 99.0)
    assert set(holds) == {"a", "b"} and not released(cmds)
    assert not any(
        isinstance(c, HoldAtStopLine) for c in ctl.decide(snap(0.5, [("a", "N2C_0", 15, 10)]))
    )


def test_conflicting_leads_go_one_after_the_other_in_auction_order():
    ctl = controller()
    # a alone at an empty junction goes at once (its hold is lifted before it stops)
    assert released(ctl.decide(snap(0, [("a", "N2C_0", 60, 5)]))) == ["a"]
    # b conflicts with a, which has not left the junction yet: b waits
    assert released(ctl.decide(snap(1, [("a", "N2C_0", 99, 3), ("b", "W2C_0", 99, 0)]))) == []
    assert ctl.turn_order("C") == ("b",)
    assert released(ctl.decide(snap(2, [("a", ":C_0_0", 3, 5), ("b", "W2C_0", 99, 0)]))) == []
    cmds = ctl.decide(snap(3, [("a", "C2S_0", 5, 8), ("b", "W2C_0", 99, 0)]))
    assert released(cmds) == ["b"]
    assert SetSpeedMode("b", SpeedMode.released()) in cmds
    assert SetSpeedMode("a", SpeedMode.default()) in cmds, "speed mode restored after the junction"


def test_the_auction_decides_who_goes_first():
    ctl = controller(concurrent=False, bidder=FixedBids({"a": 1.0, "c": 5.0}))
    ctl.junctions["C"].released["x"] = 1  # x crosses W->E, which conflicts with both
    busy = [("x", ":C_1_0", 1, 5), ("a", "N2C_0", 99, 0), ("c", "S2C_0", 99, 0)]
    assert released(ctl.decide(snap(1, busy))) == []
    assert ctl.turn_order("C") == ("c", "a")
    cmds = ctl.decide(snap(2, [("a", "N2C_0", 99, 0), ("c", "S2C_0", 99, 0)]))
    assert released(cmds) == ["c"], "the higher bid goes first (strict: alone)"


def test_concurrent_lets_compatible_movements_go_together_strict_does_not():
    both = [("a", "N2C_0", 99, 0), ("c", "S2C_0", 99, 0)]  # N->S and S->N do not conflict
    assert released(controller(concurrent=True).decide(snap(0, both))) == ["a", "c"]
    strict = controller(concurrent=False)
    assert len(released(strict.decide(snap(0, both)))) == 1


def test_a_later_agent_does_not_jump_a_conflicting_one_ahead_of_it():
    ctl = controller()
    ctl.decide(snap(0, [("b", "W2C_0", 60, 5)]))
    ctl.decide(snap(0.5, [("b", "W2C_0", 70, 5), ("a", "N2C_0", 60, 5)]))
    # a (N->S) is on the junction; b (W->E, first in order) must wait for it; c (S->N)
    # conflicts with b, which is ahead of it, so c waits too although a does not block it
    ctl.junctions["C"].released["x"] = 0
    cmds = ctl.decide(
        snap(
            1,
            [
                ("x", ":C_0_0", 2, 5),
                ("b", "W2C_0", 99, 0),
                ("c", "S2C_0", 99, 0),
                ("a", "N2C_0", 99, 0),
            ],
        )
    )
    assert "c" not in released(cmds) and "b" not in released(cmds)


def test_new_auction_when_the_active_set_changes_and_watchdog_releases():
    ctl = controller()
    ctl.decide(snap(0, [("a", "N2C_0", 99, 0)]))
    ctl.junctions["C"].released["stuck"] = 1  # a released car that never leaves (W->E)
    n = len(ctl.events.auctions)
    ctl.decide(snap(1, [("stuck", ":C_1_0", 1, 0), ("b", "W2C_0", 99, 0), ("d", "S2C_0", 99, 0)]))
    assert len(ctl.events.auctions) == n + 1
    frames = [
        snap(1 + k, [("stuck", ":C_1_0", 1, 0), ("b", "W2C_0", 99, 0), ("d", "S2C_0", 99, 0)])
        for k in range(1, 25)
    ]
    forced = [c for f in frames for c in ctl.decide(f) if isinstance(c, Release)]
    assert forced, "the watchdog must release someone when nothing moves"
    assert any(r.forced for r in ctl.events.releases)


def test_flowing_lanes_are_slowed_never_held():
    j = ZIPPER
    ctl = controller(junction=j, bidder=FixedBids({"ramp": 5.0, "main": 1.0}), merge_gap_s=1.0)
    ctl.junctions["C"].released["x"] = 2  # a conflicting movement (S->N) is busy for now
    cmds = ctl.decide(
        snap(0, [("x", ":C_2_0", 1, 5), ("ramp", "W2C_0", 99, 0), ("main", "N2C_0", 60, 20)])
    )
    assert not any(isinstance(c, HoldAtStopLine) and c.vehicle == "main" for c in cmds)
    assert any(isinstance(c, HoldAtStopLine) and c.vehicle == "ramp" for c in cmds)
    cmds = ctl.decide(snap(1, [("ramp", "W2C_0", 99, 0), ("main", "N2C_0", 70, 20)]))
    assert released(cmds) == ["ramp"]
    assert SetSpeedMode("ramp", SpeedMode.released()) in cmds
    cmds = ctl.decide(snap(1.5, [("ramp", ":C_1_0", 1, 3), ("main", "N2C_0", 75, 20)]))
    assert SetSpeed("main", 10.0) in cmds, "main road traffic behind in the order slows down"
    cmds = ctl.decide(snap(2, [("ramp", "C2E_0", 5, 8), ("main", "N2C_0", 80, 10)]))
    assert SetSpeed("main", -1.0) in cmds


def test_economic_payments_come_out_of_the_wallet():
    bidder = EconomicBids(
        np.random.default_rng(0), wallet_range=(100, 100), bid_share=0.1, subsidy_per_s=0
    )
    bids = bidder.bids("C", ["a", "b"], {"a": ["q"]}, {}, 0.0)
    assert bids == {"a": pytest.approx(20.0), "b": pytest.approx(10.0)}  # q's 10 added to a's
    result = run_auction(bids, np.random.default_rng(0))
    bidder.on_release("a", result)
    assert bidder.wallets["a"] == pytest.approx(100 - float(result.payments[0]))
    assert bidder.paid["a"] == pytest.approx(10.0 * 0.5)  # b's bid x (alpha_1 - alpha_2)


def test_merging_waits_for_a_gap_in_flowing_traffic():
    j = ZIPPER
    ctl = controller(junction=j, bidder=FixedBids({"ramp": 5.0, "main": 1.0}), merge_gap_s=3.0)
    # main is 30 m away at 20 m/s: 1.5 s from the junction, so the ramp must not go yet,
    # though it is first in the order; main slows down to open the gap
    cmds = ctl.decide(snap(0, [("ramp", "W2C_0", 99, 0), ("main", "N2C_0", 70, 20)]))
    assert released(cmds) == [] and SetSpeed("main", 10.0) in cmds
    cmds = ctl.decide(snap(1, [("ramp", "W2C_0", 99, 0), ("main", "N2C_0", 72, 5)]))
    assert released(cmds) == ["ramp"], "5.6 s away now: the gap is open"


def test_time_welfare_rewards_short_waits_of_impatient_drivers():
    from gameplan_sumo.control.events import JunctionEntry
    from gameplan_sumo.run.records import time_welfare

    vals = {"hi": 0.9, "lo": 0.1}
    hi_first = [
        JunctionEntry("C", "hi", "released", 0, 0),
        JunctionEntry("C", "lo", "released", 4, 0),
    ]
    lo_first = [
        JunctionEntry("C", "lo", "released", 0, 0),
        JunctionEntry("C", "hi", "released", 4, 0),
    ]
    assert time_welfare(hi_first, vals) == pytest.approx((0.9 / 1 + 0.1 / 5) / 2)
    assert time_welfare(hi_first, vals) > time_welfare(lo_first, vals)
    assert time_welfare([JunctionEntry("C", "x", "unheld", 0, 0)], vals) is None


def test_dont_block_the_box_waits_for_room_on_the_exit_lane():
    """b (W->E) is first in the order, but a car stands just behind the junction on C2E_0:
    b waits (keeping its turn) while d (S->N, another exit) goes; b goes once it clears."""
    ctl = controller(bidder=FixedBids({"b": 9.0, "d": 1.0}))
    queue = ("q", "C2E_0", 3.0, 0.0)
    cmds = ctl.decide(snap(0, [("b", "W2C_0", 99, 0), ("d", "S2C_0", 99, 0), queue]))
    cmds += ctl.decide(snap(1, [("b", "W2C_0", 99, 0), ("d", "S2C_0", 99, 0), queue]))
    assert released(cmds) == ["d"], "no release into a blocked exit; a conflicting foe may go"
    frames = [snap(2 + k, [("b", "W2C_0", 99, 0), queue]) for k in range(30)]
    later = [c for f in frames for c in ctl.decide(f)]
    assert "b" not in released(later), "not even the watchdog releases into spillback"
    moving = ("q", "C2E_0", 20.0, 8.0)
    assert released(ctl.decide(snap(40, [("b", "W2C_0", 99, 0), moving]))) == ["b"]


def test_a_refused_hold_makes_an_uncontrolled_arrival_that_blocks_its_foes():
    from gameplan_sumo.model.commands import CommandRefused

    ctl = controller(bidder=FixedBids({"b": 9.0}))
    # x crosses W->E, so a (N->S) is held; SUMO refuses a's hold: too close to brake
    cmds = ctl.decide(snap(0, [("a", "N2C_0", 97, 12), ("x", ":C_1_0", 1, 5)]))
    hold = next(c for c in cmds if isinstance(c, HoldAtStopLine) and c.vehicle == "a")
    ctl.note_refused([CommandRefused(hold, "too close to brake")], 0.0)
    assert ("a", "unheld") in [(e.vehicle, e.how) for e in ctl.events.entries]
    assert "a" not in ctl.held_agents("C")
    # b (W->E) conflicts with a's N->S movement: it waits while a approaches and crosses
    cmds = ctl.decide(snap(1, [("a", "N2C_0", 99, 10), ("b", "W2C_0", 99, 0)]))
    assert "a" not in released(cmds), "nothing to release: a goes anyway"
    cmds += ctl.decide(snap(2, [("a", ":C_0_0", 2, 10), ("b", "W2C_0", 99, 0)]))
    assert "b" not in released(cmds)
    assert "b" in released(ctl.decide(snap(3, [("b", "W2C_0", 99, 0)]))), "a has left"
