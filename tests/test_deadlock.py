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
