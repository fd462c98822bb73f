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


#: The T with its geometry: the minor right turn (link 1) merges, so give it a crossing
#: movement instead: S->N (link 2) crosses the major road 4 m into its path; the major road
#: crosses it 6 m into its own.
CROSS = dataclasses.replace(
    T,
    links=(*T.links, Link(2, "S2C_0", "C2N", "C2N_0", ":C_2_0", "s", "m")),
    outgoing_edges=("C2E", "C2N"),
    foes=T.foes | {(0, 2), (2, 0)},
    path_offsets=((":C_0_0", 0, 0.0), (":C_1_0", 1, 0.0), (":C_2_0", 2, 0.0)),
    path_length_m=((0, 12.0), (1, 8.0), (2, 12.0)),
    crossing_m=((0, 2, 6.0), (2, 0, 4.0)),
)


def _crossing_controller():
    return TurnController(
        {"C": CROSS}, FixedBids({}), "fixed", ControlConfig(), True, np.random.default_rng(0)
    )


def _north(t, major):
    rows = [("minor", "S2C_0", 199.0, 0.0, "C2N"), *major]
    return make_snapshot(t, rows)


def test_a_minor_vehicle_crosses_the_major_road_only_if_it_is_past_before_the_major_one_comes():
    # the minor car at the stop line needs at most ~3.6 s to be past the crossing (1 + 4 + 2
    # + 5 m at 2 m/s2) and 1 s more; a major car 40 m out at 14 m/s is there in 2.9 s
    near = [("major", "W2C_0", 160.0, 14.0, "C2E")]
    cmds = _crossing_controller().decide(_north(0, near))
    assert not [c for c in cmds if isinstance(c, Release)]
    far = [("major", "W2C_0", 100.0, 14.0, "C2E")]  # 100 m: 6.9 s
    cmds = _crossing_controller().decide(_north(0, far))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["minor"]
    standing = [("major", "W2C_0", 190.0, 0.0, "C2E")]  # queued 10 m out, not moving
    cmds = _crossing_controller().decide(_north(0, standing))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["minor"]


#: A crossroads on a one-way major road W->E (link 0): the minor road S->N (link 1) crosses
#: it; a right turn N->W (link 2) crosses only the minor road's movement.
X = JunctionModel(
    "C",
    "priority",
    ("W2C_0", "S2C_0", "N2C_0"),
    (200.0, 200.0, 200.0),
    ("C2E", "C2N", "C2W"),
    (
        Link(0, "W2C_0", "C2E", "C2E_0", ":C_0_0", "s", "M"),
        Link(1, "S2C_0", "C2N", "C2N_0", ":C_1_0", "s", "m"),
        Link(2, "N2C_0", "C2W", "C2W_0", ":C_2_0", "r", "m"),
    ),
    foes=frozenset({(0, 1), (1, 0), (1, 2), (2, 1)}),
    major_lanes=frozenset({"W2C_0"}),
)


def test_a_vehicle_waiting_for_a_gap_in_the_major_road_holds_up_nobody_behind_it():
    ctl = TurnController(
        {"C": X},
        FixedBids({"first": 9.0, "second": 1.0}),
        "fixed",
        ControlConfig(merge_gap_s=3.0),
        True,
        np.random.default_rng(0),
    )
    nxt = {"W2C_0": "C2E", "S2C_0": "C2N", "N2C_0": "C2W"}
    rows = [("major", "W2C_0", 170, 20), ("first", "S2C_0", 199, 0), ("second", "N2C_0", 199, 0)]
    cmds = ctl.decide(make_snapshot(0, rows, lambda lane: nxt.get(lane, "")))
    assert ctl.turn_order("C")[0] == "first", "first keeps its turn"
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["second"], (
        "no gap for first: second, whose turn crosses first's path only, does not wait on it"
    )


def test_the_watchdog_never_forces_a_vehicle_into_flowing_traffic_without_a_gap():
    """It overrides the turn order, not a missing gap: a minor vehicle waiting for one waits
    (as under SUMO's own rules), however long nothing moves."""
    ctl = TurnController(
        {"C": T},
        FixedBids({"minor": 9.0}),
        "fixed",
        ControlConfig(merge_gap_s=40.0, watchdog_s=5.0),
        True,
        np.random.default_rng(0),
    )
    crawling = ("major", "W2C_0", 140, 2)  # 30 s away at 2 m/s: inside the 40 s merge gap
    for t in range(20):
        cmds = ctl.decide(_snap(t, [crawling, ("minor", "S2C_0", 199, 0)]))
        assert not [c for c in cmds if isinstance(c, Release)], f"forced at {t} s"


def test_the_major_road_stops_before_the_line_for_a_minor_vehicle_it_could_meet():
    """Slowing alone let a major-road vehicle into the box with one let go there (fkk_in,
    gneJ221): near the line, a major-road vehicle that may meet it stops before the line."""
    ctl = _controller()
    ctl.decide(_snap(0, [("minor", "S2C_0", 199, 0)]))  # released at once: nothing near
    cmds = ctl.decide(_snap(1, [("minor", ":C_1_0", 1, 3), ("major", "W2C_0", 195, 5)]))
    (slow,) = [c for c in cmds if isinstance(c, SetSpeed) and c.vehicle == "major"]
    assert slow.speed_m_s < 5.0, "5 m from the line: no faster than lets it stop there"


#: The T with a second minor approach: a (S->E, link 1) meets the major road (link 0) and b
#: (N->W, link 2); b meets a, not the major road (abstract conflicts, no geometry).
TWO_MINOR = JunctionModel(
    "C",
    "priority",
    ("W2C_0", "S2C_0", "N2C_0"),
    (200.0, 200.0, 200.0),
    ("C2E", "C2W"),
    (
        Link(0, "W2C_0", "C2E", "C2E_0", ":C_0_0", "s", "M"),
        Link(1, "S2C_0", "C2E", "C2E_0", ":C_1_0", "r", "m"),
        Link(2, "N2C_0", "C2W", "C2W_0", ":C_2_0", "r", "m"),
    ),
    foes=frozenset({(0, 1), (1, 0), (1, 2), (2, 1)}),
    major_lanes=frozenset({"W2C_0"}),
)


def _two_minor(t, rows):
    ahead = {"W2C_0": "C2E", "S2C_0": "C2E", "N2C_0": "C2W", ":C_0_0": "C2E"}
    return make_snapshot(t, rows, lambda lane: ahead.get(lane, ""))


def test_an_agent_waiting_for_the_major_road_to_pass_holds_up_nobody_behind_it():
    """a is first in the order but a major-road vehicle is on the junction across its path:
    waiting for it is waiting for a gap. b, after a in the order, meets only a: it goes
    (with the order alone it would wait behind a: bs3d's minor roads did, for minutes)."""
    ctl = TurnController(
        {"C": TWO_MINOR},
        FixedBids({"a": 9.0, "b": 1.0}),
        "fixed",
        ControlConfig(),
        True,
        np.random.default_rng(0),
    )
    rows = [("major", ":C_0_0", 2.0, 12.0), ("a", "S2C_0", 199, 0), ("b", "N2C_0", 199, 0)]
    cmds = ctl.decide(_two_minor(0, rows))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["b"]
    assert ctl.turn_order("C")[0] == "a", "a keeps its turn"
