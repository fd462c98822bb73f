"""JSON shapes shared by the service and its client: commands, controller events, vehicle
observations and junction models, to and from the package's own dataclasses.

Plain dicts (no web framework), so the client needs nothing beyond the standard library.
Floats travel as JSON numbers, which round-trip float64 exactly.
"""

from __future__ import annotations

import dataclasses

from ..control.events import AuctionHeld, JunctionEntry, VehicleReleased
from ..model.commands import Command, HoldAtStopLine, Release, SetSpeed, SetSpeedMode, SpeedMode
from ..model.network import JunctionModel
from ..model.snapshot import Snapshot


def command_to_json(cmd: Command) -> dict:
    if isinstance(cmd, HoldAtStopLine):
        return {
            "kind": "hold",
            "vehicle": cmd.vehicle,
            "edge": cmd.edge,
            "lane_index": cmd.lane_index,
            "pos_m": cmd.pos_m,
        }
    if isinstance(cmd, Release):
        return {"kind": "release", "vehicle": cmd.vehicle}
    if isinstance(cmd, SetSpeed):
        return {"kind": "set_speed", "vehicle": cmd.vehicle, "speed_m_s": cmd.speed_m_s}
    if isinstance(cmd, SetSpeedMode):
        return {"kind": "set_speed_mode", "vehicle": cmd.vehicle, "mode": int(cmd.mode)}
    raise TypeError(f"a controller does not send {type(cmd).__name__}")


def command_from_json(d: dict) -> Command:
    kind, v = d["kind"], d["vehicle"]
    if kind == "hold":
        return HoldAtStopLine(v, d["edge"], int(d["lane_index"]), float(d["pos_m"]))
    if kind == "release":
        return Release(v)
    if kind == "set_speed":
        return SetSpeed(v, float(d["speed_m_s"]))
    if kind == "set_speed_mode":
        return SetSpeedMode(v, SpeedMode(int(d["mode"])))
    raise ValueError(f"unknown command kind {kind!r}")


def event_to_json(event: AuctionHeld | VehicleReleased | JunctionEntry) -> dict:
    out = dataclasses.asdict(event)
    return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}


def auction_from_json(d: dict) -> AuctionHeld:
    tuples = ("order", "bids", "slot_quality", "payments", "released_before")
    return AuctionHeld(**{k: tuple(v) if k in tuples else v for k, v in d.items()})


def release_from_json(d: dict) -> VehicleReleased:
    return VehicleReleased(**d)


def entry_from_json(d: dict) -> JunctionEntry:
    return JunctionEntry(**d)


def snapshot_to_vehicles(snap: Snapshot) -> list[dict]:
    """The snapshot's vehicles as observation records (``next_edge`` '' when not observed)."""
    nxt = snap.next_edge or ("",) * len(snap.ids)
    after = snap.after_next_edge or ("",) * len(snap.ids)
    lengths = [snap.length_of(i) for i in range(len(snap.ids))]
    columns = zip(
        snap.ids,
        snap.x_m.tolist(),
        snap.y_m.tolist(),
        snap.speed_m_s.tolist(),
        snap.heading_deg.tolist(),
        snap.lane,
        snap.lane_pos_m.tolist(),
        nxt,
        after,
        lengths,
        strict=True,
    )
    keys = (
        "id",
        "x_m",
        "y_m",
        "speed_m_s",
        "heading_deg",
        "lane",
        "lane_pos_m",
        "next_edge",
        "after_next_edge",
        "length_m",
    )
    return [dict(zip(keys, row, strict=True)) for row in columns]


def junction_to_json(j: JunctionModel) -> dict:
    """A junction model as the registration's explicit ``junctions`` entry."""
    return {
        "id": j.id,
        "node_type": j.node_type,
        "incoming_lanes": [
            {
                "id": lane,
                "length_m": length,
                "flowing": lane in j.flowing_lanes,
                "major": lane in j.major_lanes,
            }
            for lane, length in zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True)
        ],
        "outgoing_edges": list(j.outgoing_edges),
        "links": [dataclasses.asdict(link) for link in j.links],
        "conflicts": sorted([a, b] for a, b in j.foes if a < b),
        "feeders": [dataclasses.asdict(f) for f in j.feeders],
        "upstream": [dataclasses.asdict(u) for u in j.upstream],
        "path_lanes": [
            {"lane": lane, "link": link, "offset_m": at} for lane, link, at in j.path_offsets
        ],
        "path_length_m": [[link, length] for link, length in j.path_length_m],
        "crossings": [
            {"a": a, "b": b, "at_m": at, "clear_m": j.clear_after_m(a, b)}
            for a, b, at in j.crossing_m
        ],
        "path_speed_m_s": [[link, v] for link, v in j.path_speed_m_s],
        "internal_stops": [[link, at] for link, at in j.internal_stop_m],
    }
