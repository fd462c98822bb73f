"""Active agents and the deadlock detector on hand-built snapshots (pure, no SUMO)."""

from __future__ import annotations

import numpy as np

from gameplan_sumo.control.deadlock import DeadlockDetector
from gameplan_sumo.model.agents import ActiveAgentIndex
from gameplan_sumo.model.network import JunctionModel, internal_lane_junction

from .conftest import make_snapshot

J = JunctionModel(
    "C",
    "right_before_left",
    ("N2C_0", "S2C_0", "W2C_0"),
    (190.0, 190.0, 190.0),
    ("C2N", "C2S", "C2E"),
)


def snap(t, vehicles):
    return make_snapshot(t, vehicles)


def test_internal_lane_names():
    assert internal_lane_junction(":C_3_0") == "C"
    assert internal_lane_junction(":cluster_12_34_5_1") == "cluster_12_34"
    assert internal_lane_junction("N2C_0") is None


def test_leads_are_nearest_the_stop_line_and_inside_the_zone():
    index = ActiveAgentIndex([J], zone_length_m=50.0)
    s = snap(
        0,
        [
            ("a", "N2C_0", 185, 0),
            ("b", "N2C_0", 178, 0),  # b queues behind a
            ("c", "S2C_0", 100, 10),  # outside the zone (90 m from the line)
            ("d", "W2C_0", 150, 5),
            ("e", "C2E_0", 10, 5),
        ],
    )
    leads = index.leads(s)
    assert [s.ids[i] for i in leads["C"]] == ["a", "d"]


def run(detector, frames):
    for t, vehicles in frames:
        detector.update(snap(t, vehicles))
    return detector


STANDING = [("a", "N2C_0", 189, 0.0), ("b", "S2C_0", 189, 0.0)]


def test_two_standing_leads_for_the_standstill_time_is_one_deadlock():
    d = run(
        DeadlockDetector({"C": J}, standstill_s=10.0),
        [(t, STANDING) for t in np.arange(0, 30, 0.5)],
    )
    assert len(d.events) == 1
    event = d.events[0]
    assert (event.start_s, event.detected_s) == (0.0, 10.0)
    assert set(event.vehicles) == {"a", "b"}
    assert not event.resolved and d.unresolved == [event]


def test_shorter_standstill_is_not_a_deadlock():
    d = run(
        DeadlockDetector({"C": J}, standstill_s=10.0),
        [(t, STANDING) for t in np.arange(0, 9.5, 0.5)],
    )
    assert d.events == []


def test_a_vehicle_moving_on_the_junction_means_progress():
    crossing = [*STANDING, ("x", ":C_4_0", 3, 4.0)]
    d = run(
        DeadlockDetector({"C": J}, standstill_s=10.0),
        [(t, crossing) for t in np.arange(0, 30, 0.5)],
    )
    assert d.events == []


def test_one_standing_lead_is_a_queue_not_a_deadlock():
    d = run(
        DeadlockDetector({"C": J}, standstill_s=10.0),
        [(t, STANDING[:1]) for t in np.arange(0, 30, 0.5)],
    )
    assert d.events == []


def test_deadlock_resolves_when_something_moves_and_can_recur():
    frames = [(t, STANDING) for t in np.arange(0, 15, 0.5)]
    frames += [(15.0, [("a", ":C_1_0", 1, 3.0), ("b", "S2C_0", 189, 0.0)])]
    frames += [(t, STANDING) for t in np.arange(15.5, 40, 0.5)]
    d = run(DeadlockDetector({"C": J}, standstill_s=10.0), frames)
    assert len(d.events) == 2
    assert d.events[0].end_s == 15.0 and d.events[0].resolved
    assert d.events[1].start_s == 15.5 and not d.events[1].resolved


def _pair_of_junctions():
    """A and B feed each other: A's exit lane A2B_0 is B's approach, B's B2A_0 is A's."""
    from gameplan_sumo.model.network import Link

    def junction(jid, other):
        into, out, side = f"{other}2{jid}_0", f"{jid}2{other}", f"X2{jid}_0"
        links = (
            Link(0, into, out, f"{out}_0", f":{jid}_0_0", "s", "="),
            Link(1, side, f"{jid}2Z", f"{jid}2Z_0", f":{jid}_1_0", "l", "="),
        )
        return JunctionModel(
            jid, "right_before_left", (into, side), (190.0, 190.0), (out, f"{jid}2Z"), links
        )

    return {"A": junction("A", "B"), "B": junction("B", "A")}


def _heading(lane):
    return {"B2A_0": "A2B", "A2B_0": "B2A", "X2A_0": "A2Z", "X2B_0": "B2Z"}.get(lane, "")


def test_deadlocks_that_wait_for_each_others_queues_are_a_gridlock():
    """Each junction's agents stand; A's through movement needs A2B_0, whose queue (waiting
    at B) reaches back to its start, and B's needs B2A_0, queued at A: a waits-for cycle."""
    standing = [
        ("a1", "B2A_0", 189, 0.0),  # A's agent, heading onto A2B
        ("a2", "X2A_0", 189, 0.0),
        ("b1", "A2B_0", 189, 0.0),  # B's agent, heading onto B2A
        ("b2", "X2B_0", 189, 0.0),
        ("qa", "B2A_0", 4.0, 0.0),  # the tails of both queues, at the lanes' starts
        ("qb", "A2B_0", 4.0, 0.0),
    ]
    d = DeadlockDetector(_pair_of_junctions(), standstill_s=10.0)
    for t in np.arange(0, 12, 0.5):
        d.update(make_snapshot(t, standing, _heading))
    assert {e.junction: e.waits_for for e in d.events} == {"A": ("B",), "B": ("A",)}
    assert all(e.in_cycle for e in d.events) and len(d.in_cycles) == 2


def test_a_deadlock_with_room_behind_the_junction_waits_for_nobody():
    standing = [("a1", "B2A_0", 189, 0.0), ("a2", "X2A_0", 189, 0.0)]
    d = DeadlockDetector(_pair_of_junctions(), standstill_s=10.0)
    for t in np.arange(0, 12, 0.5):
        d.update(make_snapshot(t, standing, _heading))
    (event,) = d.events
    assert event.junction == "A" and event.waits_for == () and not event.in_cycle
