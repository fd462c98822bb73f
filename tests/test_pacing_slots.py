"""Slots and speed plans of ``control.pacing: advisory`` on hand-built agents, without SUMO:
the turn order is kept, no two conflicting slots overlap (with the margin), and every plan
stays within the comfort limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.pacing import Pacer, crossing_speed_m_s, slots_s
from gameplan_sumo.control.rules import NEAR_STOP_LINE_M, Candidate
from gameplan_sumo.control.timing import earliest_s, latest_s
from gameplan_sumo.model.network import JunctionModel, Link

#: A four-arm crossing with its geometry: straight on from W (0), S (1), E (2) and N (3);
#: the opposing straights 0/2 and 1/3 pass each other, every other pair crosses 8 m into
#: the path of one and 12 m into the other's (20 m paths, 10 m/s through the box).
STRAIGHTS = (
    Link(0, "W_0", "E", "E_0", ":X_0_0", "s", "="),
    Link(1, "S_0", "N", "N_0", ":X_1_0", "s", "="),
    Link(2, "E_0", "W", "W_0", ":X_2_0", "s", "="),
    Link(3, "N_0", "S", "S_0", ":X_3_0", "s", "="),
)
CROSSING = JunctionModel(
    "X",
    "right_before_left",
    ("W_0", "S_0", "E_0", "N_0"),
    (150.0,) * 4,
    ("E", "N", "W", "S"),
    STRAIGHTS,
    foes=frozenset((a, b) for a in range(4) for b in range(4) if (a - b) % 2),
    path_offsets=tuple((link.via_lane, link.index, 0.0) for link in STRAIGHTS),
    path_length_m=tuple((k, 20.0) for k in range(4)),
    crossing_m=tuple(
        (a, b, 8.0 if (b - a) % 4 == 1 else 12.0) for a in range(4) for b in range(4) if (a - b) % 2
    ),
    path_speed_m_s=tuple((k, 10.0) for k in range(4)),
)
MARGIN_S = 1.0


def agents(rng: np.random.Generator, n: int) -> list[Candidate]:
    """``n`` hand-built held agents at random distances, speeds and lengths (a turn order)."""
    out = []
    for k in range(n):
        link = STRAIGHTS[int(rng.integers(4))]
        out.append(
            Candidate(
                f"v{k}",
                link.from_lane,
                link.index,
                link.to_lane,
                to_stop_line_m=float(rng.uniform(1.0, 150.0)),
                speed_m_s=float(rng.uniform(0.0, 14.0)),
                length_m=float(rng.choice([4.5, 5.0, 12.0])),
                box_speed_m_s=CROSSING.box_speed_m_s(link.index),
            )
        )
    return out


ORDERS = [agents(np.random.default_rng(seed), int(2 + seed % 7)) for seed in range(40)]


@pytest.mark.parametrize("order", ORDERS[:20])
def test_a_slot_depends_only_on_the_vehicles_ahead_in_the_order(order):
    whole = slots_s(CROSSING, order, [], MARGIN_S)
    for k in range(1, len(order)):
        ahead = slots_s(CROSSING, order[:k], [], MARGIN_S)
        assert ahead == {c.vehicle: whole[c.vehicle] for c in order[:k]}, (
            "a vehicle later in the order never moves an earlier one's slot"
        )
    first = order[0]
    assert whole[first.vehicle] == 0.0, "first in the order, an empty junction: free now"


@pytest.mark.parametrize("order", ORDERS)
def test_no_two_conflicting_slots_overlap_with_the_margin(order):
    slots = slots_s(CROSSING, order, [], MARGIN_S)
    for k, c in enumerate(order):
        for e in order[:k]:
            # e gets to its line at its slot or as soon as it can, whichever is later, and
            # from there, starting from standstill, takes at most this long to clear c's path
            at_line = max(
                slots[e.vehicle], earliest_s(e.to_stop_line_m - NEAR_STOP_LINE_M, e.speed_m_s)
            )
            if CROSSING.conflict(e.link, c.link):
                clear = CROSSING.clear_after_m(e.link, c.link)
                busy = latest_s(clear + e.length_m, 0.0, e.length_m, e.box_speed_m_s)
                assert slots[c.vehicle] >= at_line + busy + MARGIN_S - 1e-9, (e, c)
                assert slots[c.vehicle] > slots[e.vehicle], "the order is kept"
    compatible = [c for c in order if c.link in (order[0].link, (order[0].link + 2) % 4)]
    alone = slots_s(CROSSING, compatible, [], MARGIN_S)
    assert set(alone.values()) == {0.0}, "movements that do not conflict are free together"


def test_a_vehicle_on_the_junction_delays_the_slots_across_its_path_until_it_has_cleared():
    order = [Candidate("c", "S_0", 1, "N_0", to_stop_line_m=60.0, speed_m_s=10.0)]
    # a 5 m car on movement 0, its rear 2 m along its path at 3 m/s: it blocks movement 1
    # until its rear is past the crossing (8 m along, with the default clearance after it)
    taken = [(0, 2.0, 5.0, 3.0)]
    clear = CROSSING.clear_after_m(0, 1)
    expected = latest_s(clear - 2.0, 3.0, 5.0, 10.0) + MARGIN_S
    assert slots_s(CROSSING, order, taken, MARGIN_S)["c"] == pytest.approx(expected)
    assert slots_s(CROSSING, order, [(3, 2.0, 5.0, 3.0)], MARGIN_S)["c"] == 0.0, "opposing"
    assert slots_s(CROSSING, order, [(0, 30.0, 5.0, 3.0)], MARGIN_S)["c"] == 0.0, "cleared"


def follow(pacer: Pacer, c: Candidate, slot_s: float, step_s: float) -> tuple[list[float], float]:
    """A driver who takes each step's advice exactly (and keeps its speed without advice),
    from ``c`` with its slot ``slot_s`` from now: its speed each step [m/s], and when it gets
    within ``NEAR_STOP_LINE_M`` of the line [s]."""
    d, v, t, speeds = c.to_stop_line_m, c.speed_m_s, 0.0, [c.speed_m_s]
    last = None
    while d > NEAR_STOP_LINE_M:
        here = Candidate(c.vehicle, c.lane, c.link, c.exit_lane, to_stop_line_m=d, speed_m_s=v)
        last = pacer._target(here, slot_s - t, last)
        if last is not None:
            v = last
        d -= v * step_s
        t += step_s
        speeds.append(v)
        assert t < 600.0, "never gets there"
    return speeds, t


@pytest.mark.parametrize("decel", [0.5, 1.5, 3.0])
@pytest.mark.parametrize("step_s", [0.1, 0.5, 1.0])
def test_every_speed_plan_stays_within_the_comfort_limits(decel, step_s):
    settings = ControlConfig(pacing="advisory", pacing_decel_m_s2=decel, pacing_min_speed_m_s=3)
    pacer = Pacer(settings, network=None)
    pacer._step_s = step_s
    rng = np.random.default_rng(7)
    planned = 0
    for _ in range(100):
        c = Candidate(
            "v",
            "W_0",
            0,
            "E_0",
            to_stop_line_m=float(rng.uniform(20.0, 150.0)),
            speed_m_s=float(rng.uniform(2.0, 14.0)),
        )
        # slots from a little after it would get there on its own to four times as long
        own_s = (c.to_stop_line_m - NEAR_STOP_LINE_M) / c.speed_m_s
        slot = own_s * float(rng.uniform(0.8, 4.0))
        speeds, arrived_s = follow(pacer, c, slot, step_s)
        drops = np.diff(speeds)
        assert drops.max() <= 1e-9, "a plan never asks for more speed than the vehicle has"
        assert -drops.min() <= decel * step_s + 1e-9, "nor to brake harder than the setting"
        slowed = [v for v, w in zip(speeds[1:], speeds[:-1], strict=True) if v < w]
        assert min(slowed, default=math.inf) >= min(3.0, c.speed_m_s), "never below the minimum"
        if slowed:
            # where a plan exists from the start, it gets there at its slot (no more than a
            # step early; up to two late: each step's speed is held for the whole step);
            # where not (too close, too fast) it brakes gently all the same, and its hold,
            # left in place, stops it if need be
            to_line = c.to_stop_line_m - NEAR_STOP_LINE_M
            u = crossing_speed_m_s(to_line, c.speed_m_s, slot, decel)
            if u is not None and u >= 3.0:
                planned += 1
                assert slot - step_s - 1e-9 <= arrived_s <= slot + 2.0 * step_s + 1e-9
                assert min(speeds) == pytest.approx(u, abs=decel * step_s), "it crosses at u"
    assert planned >= 10, "the draws exercise the plans"
