"""Gridlock across junctions: short cycles of lanes kept from filling up, waits-for cycles
found while they form and dissolved by the controller (pure, on hand-built snapshots), and a
ring of four junctions in real SUMO (at city scale: docs/results/saturation)."""

from __future__ import annotations

import json
import subprocess

import pandas as pd
import pytest

from gameplan_sumo.control.gridlock import CycleReserve, GridlockGuard, cycles, short_cycles
from gameplan_sumo.model.commands import Release
from gameplan_sumo.model.network import JunctionModel, Link
from gameplan_sumo.sumo.binaries import binary

from .conftest import make_snapshot
from .test_control import FixedBids, controller


def test_cycles_are_the_strongly_connected_groups_of_the_waits_for_graph():
    assert cycles([("A", "B"), ("B", "C"), ("C", "A"), ("C", "D")]) == [{"A", "B", "C"}]
    assert cycles([("A", "B"), ("B", "C")]) == [], "a chain is spillback, no cycle"
    assert cycles([("A", "A")]) == [{"A"}]


def test_the_guard_holds_a_cycles_lanes_from_outside_until_it_has_cleared():
    guard = GridlockGuard({"A2B_0": "B", "B2A_0": "A", "A2Z_0": "Z", "X2A_0": "A"}, clear_s=10.0)
    guard.note_queued("B2A_0", "A2B_0")  # the lead on B2A_0 (at A) waits for room on A2B_0
    guard.note_queued("X2A_0", "A2Z_0")  # waits for Z's queue, which waits for nobody
    guard.note_queued("A2B_0", "B2A_0")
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
    guard.note_queued("X2A_0", "A2B_0")
    guard.note_queued("X2B_0", "B2A_0")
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
    return controller(
        bidder=FixedBids(bids), junctions=_ring_of_two(), gridlock_clear_s=gridlock_clear_s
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


def test_short_cycles_are_found_once_each_and_only_up_to_the_bound():
    ring = {"a": ["b"], "b": ["c"], "c": ["d"], "d": ["a", "x"], "x": ["a"]}
    assert sorted(short_cycles(ring, 4)) == [("a", "b", "c", "d")]
    assert sorted(short_cycles(ring, 5)) == [("a", "b", "c", "d"), ("a", "b", "c", "d", "x")]
    assert short_cycles({"a": ["b"], "b": ["a"]}, 1) == []


def test_an_entry_from_outside_needs_room_in_the_cycle_a_move_within_it_does_not():
    lanes = {"A2B_0": 15.0, "B2A_0": 15.0, "X2A_0": 100.0}  # 2 queued vehicles per ring lane
    moves = [
        ("B2A_0", ":A_0_0", "A2B_0"),
        ("A2B_0", ":B_0_0", "B2A_0"),
        ("X2A_0", ":A_1_0", "A2B_0"),
    ]
    reserve = CycleReserve(moves, lanes, reserve=1)
    assert reserve.capacity == [4]
    reserve.observe(make_snapshot(0, [("r1", "A2B_0", 5.0, 0.0), ("r2", "B2A_0", 5.0, 0.0)]))
    assert reserve.admits("X2A_0", "A2B_0"), "2 of 4 places taken: room for one and a reserve"
    reserve.note_entry("x1", "X2A_0", "A2B_0")
    assert not reserve.admits("X2A_0", "A2B_0"), "a third would leave no free place"
    assert reserve.admits("B2A_0", "A2B_0"), "moving on within the cycle"
    # x1 is still on its approach: it counts where it goes, until it gets there
    still = [("r1", "A2B_0", 5.0, 0.0), ("r2", "B2A_0", 5.0, 0.0), ("x1", "X2A_0", 99.0, 3.0)]
    reserve.observe(make_snapshot(0.5, still))
    assert not reserve.admits("X2A_0", "A2B_0")
    reserve.observe(make_snapshot(1.0, [("r2", "B2A_0", 5.0, 0.0), ("x1", "A2B_0", 1.0, 5.0)]))
    assert reserve.admits("X2A_0", "A2B_0"), "r1 left the cycle"


RING_NODES = """<nodes>
  <node id="A" x="0" y="0" type="right_before_left"/>
  <node id="B" x="60" y="0" type="right_before_left"/>
  <node id="C" x="60" y="60" type="right_before_left"/>
  <node id="D" x="0" y="60" type="right_before_left"/>
  <node id="As" x="0" y="-200"/> <node id="Bs" x="260" y="0"/>
  <node id="Cs" x="60" y="260"/> <node id="Ds" x="-200" y="60"/>
</nodes>
"""
RING_ROUTES = """<routes>
  <route id="rA" edges="inA AB BC CD outD"/>
  <route id="rB" edges="inB BC CD DA outA"/>
  <route id="rC" edges="inC CD DA AB outB"/>
  <route id="rD" edges="inD DA AB BC outC"/>
  <flow id="fA" begin="0" end="240" vehsPerHour="700" route="rA"
        departLane="best" departSpeed="max" departPos="base"/>
  <flow id="fB" begin="0" end="240" vehsPerHour="700" route="rB"
        departLane="best" departSpeed="max" departPos="base"/>
  <flow id="fC" begin="0" end="240" vehsPerHour="700" route="rC"
        departLane="best" departSpeed="max" departPos="base"/>
  <flow id="fD" begin="0" end="240" vehsPerHour="700" route="rD"
        departLane="best" departSpeed="max" departPos="base"/>
</routes>
"""


def _ring_edges():
    ring = [("AB", "A", "B"), ("BC", "B", "C"), ("CD", "C", "D"), ("DA", "D", "A")]
    outside = [e for n in "ABCD" for e in ((f"in{n}", f"{n}s", n), (f"out{n}", n, f"{n}s"))]
    rows = "".join(
        f'  <edge id="{i}" from="{a}" to="{b}" numLanes="1" speed="13.9"/>\n'
        for i, a, b in ring + outside
    )
    return f"<edges>\n{rows}</edges>\n"


@pytest.mark.sumo
@pytest.mark.parametrize("reserve", [1, 0])
def test_a_ring_of_junctions_keeps_turning_with_a_reserve_and_locks_without(
    simulate, tmp_path, scenario_file, reserve
):
    """Four right_before_left junctions around a block, one lane each way round, every vehicle
    driving three sides of it, far more demand than the ring carries. Without a reserve the
    ring fills until every lead waits for the next full side (a gridlock across junctions
    that never ends); keeping room for one vehicle, it keeps turning."""
    (tmp_path / "r.nod.xml").write_text(RING_NODES)
    (tmp_path / "r.edg.xml").write_text(_ring_edges())
    net = tmp_path / "ring.net.xml"
    subprocess.run(
        [
            binary("netconvert"),
            "-n",
            str(tmp_path / "r.nod.xml"),
            "-e",
            str(tmp_path / "r.edg.xml"),
            "--no-turnarounds",
            "-o",
            str(net),
        ],
        check=True,
        capture_output=True,
    )
    (tmp_path / "ring.rou.xml").write_text(RING_ROUTES)
    scenario = scenario_file(
        f"schema_version: 1\nnetwork: {net}\nstrategy: gameplan\nduration_s: 240\ndrain_s: 0\n"
        "demand: {mode: routes, route_files: [ring.rou.xml]}\n"
        f"control: {{cycle_reserve_veh: {reserve}}}\n"
    )
    summary, out = simulate(scenario)
    assert summary.collisions == 0
    events = json.loads((out / "summary.json").read_text())["deadlock_events"]
    arrivals = pd.read_parquet(out / "vehicles.parquet")["arrival_s"].dropna()
    if reserve:
        assert summary.deadlocks == 0 and arrivals.max() > 200, "still arriving at the end"
    else:
        assert summary.deadlocks_in_cycles == 4, "each side of the ring waits for the next"
        assert all(e["end_s"] is None for e in events) and not (arrivals > 120).any()
