"""A throwaway area decided at start (``serve``, and each area's worker process), so that a
real area's first decision pays no deferred import nor first-use cost: the behaviour
profile's closeness step imports scipy.spatial on its first use, and a fresh service's first
gameplan decision took 69 ms instead of 1.1 ms (``tools/bench_service_start.py``, load 2.4;
more on a busier machine, against a ``decision_deadline_s`` of 2 s)."""

from __future__ import annotations

import json

from .building import build_area
from .schema import Registration
from .settings import ServiceSettings

#: A two-approach crossing: N2X_0 -> X2S (link 0) crosses W2X_0 -> X2E (link 1), 100 m each
#: (also the service tests' and tools/bench_service_start.py's area).
CROSSING = {
    "id": "X",
    "node_type": "priority",
    "incoming_lanes": [{"id": "N2X_0", "length_m": 100.0}, {"id": "W2X_0", "length_m": 100.0}],
    "outgoing_edges": ["X2S", "X2E"],
    "links": [
        {"index": 0, "from_lane": "N2X_0", "to_edge": "X2S", "via_lane": ":X_0_0"},
        {"index": 1, "from_lane": "W2X_0", "to_edge": "X2E", "via_lane": ":X_1_0"},
    ],
    "conflicts": [[0, 1]],
}
SPEEDS = {"N2X_0": 13.9, "W2X_0": 13.9}
REGISTRATION = {"strategy": "gameplan", "junctions": [CROSSING], "lane_speed_m_s": SPEEDS}
#: Steps of the warm-up [0.5 s]: "a" and "b" drive into the control zone and meet.
STEPS = 8


def _vehicle(vid: str, lane: str, pos_m: float) -> dict:
    north = lane.startswith("N")
    return {
        "id": vid,
        "x_m": 0.0 if north else pos_m,
        "y_m": 100.0 - pos_m if north else 0.0,
        "speed_m_s": 8.0,
        "heading_deg": 180.0 if north else 90.0,
        "lane": lane,
        "lane_pos_m": pos_m,
        "next_edge": "X2S" if north else "X2E",
    }


def warm_up() -> dict:
    """Build a gameplan area over a small crossing, decide ``STEPS`` batches of two vehicles
    meeting there and read the junction with a vehicle's profile (the default settings,
    whatever the server's limits); nothing is kept. What it did, for a test: ``auctions``
    held and the junction state read."""
    registration = Registration.model_validate(REGISTRATION)
    area = build_area(registration, "warm-up", ServiceSettings(), None)
    auctions = 0
    try:
        for k in range(STEPS):
            vehicles = [_vehicle("a", "N2X_0", 40 + 7.0 * k), _vehicle("b", "W2X_0", 40 + 6.0 * k)]
            body = {"area": "warm-up", "time_s": 0.5 * k, "complete": True, "vehicles": vehicles}
            answer, _ = area.observe_body(json.dumps(body).encode(), 10)
            auctions += len(answer["auctions"])
        return {"auctions": auctions, "junction": area.read_junction("X", "a")}
    finally:
        area.close()
