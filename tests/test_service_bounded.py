"""Tracked state stays bounded: 20,000 observation batches of an area (``gameplan``, the
explicit crossing) with vehicles coming, being held, released, crossing and leaving (and a
few vanishing while held, as teleported ones do) leave no more state behind than the
traffic of any moment needs; and an area holds at most ``PER_VEHICLE_MAX_B`` per tracked
vehicle (docs/service.md). In process, no server: the area is the service's own."""

from __future__ import annotations

import gc
import tracemalloc

import numpy as np
import pytest

from gameplan_sumo.service.app import create_app
from gameplan_sumo.service.client import ServiceClient
from gameplan_sumo.service.registry import Areas
from gameplan_sumo.service.schema import ObservationBatch, Registration, VehicleObservation
from gameplan_sumo.service.settings import ServiceSettings

from .test_service import registration
from .test_service_areas import threaded_server

STEP_S = 0.5
ROUTES = {"N2X_0": (":X_0_0", "X2S_0", "X2S"), "W2X_0": (":X_1_0", "X2E_0", "X2E")}


def state_size(root, limit: int = 6) -> int:
    """Elements held in the containers (and arrays) reachable from ``root``'s attributes."""
    seen, total, frontier = set(), 0, [(root, 0)]
    while frontier:
        obj, depth = frontier.pop()
        if id(obj) in seen or depth > limit or isinstance(obj, str | bytes | int | float | type):
            continue
        seen.add(id(obj))
        if isinstance(obj, np.ndarray):
            total += obj.size
            continue
        if isinstance(obj, dict):
            total += len(obj)
            items = [*obj.keys(), *obj.values()]
        elif isinstance(obj, list | tuple | set | frozenset) or hasattr(obj, "maxlen"):
            total += len(obj)
            items = list(obj)
        elif hasattr(obj, "__dict__") and not callable(obj):
            items = list(vars(obj).values())
        else:
            continue
        frontier += [(x, depth + 1) for x in items]
    return total


class Traffic:
    """Vehicles driving onto the crossing, stopping where held, crossing when let go."""

    def __init__(self) -> None:
        self.cars: dict[str, list] = {}  # id -> [lane, pos, stage, held]
        self.serial = 0

    def step(self, k: int, commands: list[dict]) -> list[VehicleObservation]:
        for c in commands:
            if c["vehicle"] in self.cars and c["kind"] in ("hold", "release"):
                self.cars[c["vehicle"]][3] = c["kind"] == "hold"
        if k % 3 == 0:  # a new vehicle every 1.5 s, on the approaches in turn
            self.serial += 1
            self.cars[f"v{self.serial}"] = [list(ROUTES)[self.serial % 2], 0.0, 0, False]
        out, room = [], {}  # room: lane -> where the vehicle ahead stands [m]
        for vid, car in sorted(self.cars.items(), key=lambda kv: (kv[1][2], -kv[1][1])):
            lane, pos, stage, held = car
            if held and stage == 0 and self.serial % 97 == 0:
                del self.cars[vid]  # vanished while held (teleported, removed)
                continue
            pos += 6.0
            if stage == 0:
                pos = min(pos, room.get(lane, 98.5 if held else 1e9) - 7.0 * (lane in room))
                pos = max(pos, 0.0)  # a queue past the lane's start waits at its start
                room[lane] = pos
            if pos >= (100.0 if stage == 0 else 10.0):
                stage, pos = stage + 1, 0.0
            if stage == 3:
                del self.cars[vid]  # left the network
                continue
            car[1], car[2] = pos, stage
            on = lane if stage == 0 else ROUTES[lane][stage - 1]
            nxt = ROUTES[lane][2] if stage == 0 else ""
            x, y = (pos + 300.0 * stage, 0.0) if lane[0] == "W" else (0.0, pos + 300.0 * stage)
            out.append(
                VehicleObservation.model_construct(
                    id=vid,
                    x_m=x,
                    y_m=y,
                    speed_m_s=12.0,
                    heading_deg=90.0,
                    lane=on,
                    lane_pos_m=pos,
                    next_edge=nxt,
                    after_next_edge="",
                    length_m=5.0,
                )  # fmt: skip
            )
        return out


#: The area's registration: a small neighbour radius keeps the profile's closeness step
#: cheap (its state is the same whatever the radius: one window row per vehicle).
BOUNDED = registration(area="b", strategy="gameplan", behavior={"radius_m": 1.0})


def drive(observe, area, sized=lambda: 0) -> dict[int, int]:
    """Feed 20,000 batches of :class:`Traffic` through ``observe(time_s, vehicles)`` (the
    answer's commands) and check that ``area`` keeps no more than the traffic needs; the
    sizes of its state (and ``sized()``) after 2,000 and 20,000 batches."""
    traffic, commands, sizes, most_present = Traffic(), [], {}, 0
    for k in range(20_000):
        vehicles = traffic.step(k, commands)
        commands = observe(k * STEP_S, vehicles)
        most_present = max(most_present, len(vehicles))
        if k + 1 in (2_000, 20_000):
            sizes[k + 1] = state_size(area) + sized()
    assert traffic.serial > 6_000 and most_present < 40  # many came and went
    held = [h for h in area.controller._hold_of if h not in traffic.cars]
    assert held == [] and len(area.controller._hold_of) <= most_present
    assert len(area.profile.latest) <= most_present
    assert sizes[20_000] <= sizes[2_000] * 1.05 + 50, sizes
    return sizes


def test_tracked_state_is_bounded_over_20k_batches():
    area = Areas(ServiceSettings()).build(Registration.model_validate(BOUNDED), "b")

    def observe(time_s, vehicles):
        batch = ObservationBatch.model_construct(
            area="b", time_s=time_s, complete=True, left=[], vehicles=vehicles
        )
        return area.observe(batch, str(time_s))["commands"]

    drive(observe, area)


@pytest.mark.slow  # 20,000 requests: about 70 s on the 2-core machine at load 5
def test_tracked_state_is_bounded_over_20k_batches_through_a_real_server():
    """As above, over HTTP on 127.0.0.1 (a uvicorn server in a thread of this process, so
    that the area can be looked into): the area, and what the service keeps beside it (its
    registry, its metrics' text), stay bounded."""
    app = create_app(ServiceSettings())
    with threaded_server(app) as url:
        client = ServiceClient(url)
        try:
            made = client.post("/v1/areas", BOUNDED)
            area = app.state.areas.entries["b"].area

            def observe(time_s, vehicles):
                body = {"area": "b", "time_s": time_s, "complete": True}
                body["vehicles"] = [v.model_dump() for v in vehicles]
                return client.post("/v1/observations", body, key=made["key"])["commands"]

            beside = lambda: state_size(app.state.areas) + len(app.state.metrics.text())  # noqa: E731
            drive(observe, area, beside)
        finally:
            client.close()


#: The memory an area may hold per tracked vehicle [bytes] (docs/service.md: measured
#: 1.0-1.35 kB: the vehicle table, the profile's window and degree memory, the last answer).
PER_VEHICLE_MAX_B = 2_000


def city(k: int, vehicles: int) -> list[VehicleObservation]:
    """Step ``k`` of a dense city: rows of 50 vehicles 8 m apart, rows 20 m apart, moving."""
    out = []
    for i in range(vehicles):
        row, col = divmod(i, 50)
        x = -200.0 + 8.0 * col + (2.5 * k) % 8.0
        out.append(
            VehicleObservation.model_construct(
                id=f"c{i}",
                x_m=x,
                y_m=-400.0 + 20.0 * row,
                speed_m_s=5.0,
                heading_deg=90.0,
                lane=f"street{row}_0",
                lane_pos_m=x + 200.0,
                next_edge="",
                after_next_edge="",
                length_m=5.0,
            )  # fmt: skip
        )
    return out


def held_bytes(vehicles: int, batches: int = 14) -> int:
    """Memory a new gameplan area holds after ``batches`` steps (its profile's window full)
    of a city of ``vehicles`` [bytes], traced by tracemalloc."""
    reg = Registration.model_validate(registration(area="m", strategy="gameplan"))
    steps = [
        ObservationBatch.model_construct(
            area="m", time_s=k * STEP_S, complete=True, left=[], vehicles=city(k, vehicles)
        )
        for k in range(batches)
    ]
    gc.collect()
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        area = Areas(ServiceSettings()).build(reg, "m")
        for k, batch in enumerate(steps):
            assert area.observe(batch, str(k))["tracked_vehicles"] == vehicles
        gc.collect()
        return tracemalloc.get_traced_memory()[0] - base
    finally:
        tracemalloc.stop()


def test_an_area_holds_at_most_the_documented_memory_per_tracked_vehicle():
    held_bytes(50)  # first use: the modules' own caches are no area's
    few, many = held_bytes(500), held_bytes(2_000)
    assert many / 2_000 <= PER_VEHICLE_MAX_B, many
    assert (many - few) / 1_500 <= PER_VEHICLE_MAX_B, (few, many)
