"""Descriptions (with units) of the API's fields that their models do not document in
place, for the OpenAPI document; the settings sections take theirs from the ``#:`` comments
of the scenario's settings dataclasses (one text for the scenario file and the API)."""

from __future__ import annotations

import inspect
import re

VEHICLE = "The vehicle's id."
JUNCTION = "The junction's id."
AUCTION = "The auction's number (per junction; -1: none yet)."
#: model name -> field -> description.
DESCRIPTIONS: dict[str, dict[str, str]] = {
    "VehicleObservation": {
        "id": VEHICLE,
        "x_m": "Position east [m], the network's coordinates.",
        "y_m": "Position north [m], the network's coordinates.",
        "speed_m_s": "Speed [m/s].",
        "heading_deg": "Heading [deg], SUMO's angle: 0 = north, clockwise.",
    },
    "ObservationBatch": {
        "area": "The area's id.",
        "time_s": "When the vehicles were seen [s], the client's clock; increases per area.",
        "complete": "These are all the area's vehicles (any other is gone).",
        "left": "Vehicles that left the area since the last batch.",
        "vehicles": "The vehicles seen.",
    },
    "DefectionReport": {
        "area": "The area's id.",
        "junction": JUNCTION,
        "vehicle": VEHICLE,
        "time_s": "When it went [s], the client's clock.",
    },
    "Registration": {
        "strategy": "A registered strategy (gameplan, fifo, economic, random, …).",
        "concurrent": "Let non-conflicting movements go together.",
        "control": "The scenario's control: section.",
        "behavior": "The scenario's behavior: section (the behaviour profile).",
        "net_file": "A .net.xml on the server (under its net_dirs), with junction_ids.",
        "junction_ids": "The junctions of net_file to control.",
        "junctions": "An explicit junction model (instead of net_file).",
    },
    "LaneSpec": {"id": "Lane id <edge>_<index>.", "length_m": "Its length [m]."},
    "FeederSpec": {"lane": "The feeding lane's id.", "length_m": "Its length [m]."},
    "UpstreamSpec": {"lane": "The upstream lane's id."},
    "PathLaneSpec": {"lane": "The internal lane's id.", "link": "The movement (link index)."},
    "CrossingSpec": {
        "a": "A movement (link index).",
        "b": "The movement it crosses (link index).",
        "at_m": "Where a vehicle on a starts to block b (its front there), from a's start [m].",
        "clear_m": "Where its rear no longer blocks b, from a's start [m] (default at_m + 2 m).",
    },
    "LinkSpec": {
        "index": "SUMO's link index at the junction.",
        "from_lane": "The incoming lane.",
        "to_edge": "The outgoing edge.",
        "to_lane": "The outgoing lane ('' if not given).",
        "direction": "SUMO's direction: s, l, r, t, L, R.",
        "state": "SUMO's link state (m, M, =, …).",
    },
    "JunctionSpec": {
        "id": JUNCTION,
        "node_type": "SUMO's node type (priority, right_before_left, …).",
        "incoming_lanes": "The approaches.",
        "outgoing_edges": "The edges leaving it.",
        "links": "The movements.",
        "feeders": "Lanes before approaches too short to stop on.",
        "upstream": "Lanes before flowing or major approaches.",
        "path_length_m": "[link index, length of its path through the box [m]] pairs.",
        "crossings": "Where movements' paths cross.",
        "path_speed_m_s": "[link index, the lowest speed limit on its path [m/s]] pairs.",
        "internal_stops": "[link index, where on its path a vehicle may wait in the box [m]] pairs.",
    },
    "CommandOut": {
        "kind": "What to do.",
        "vehicle": VEHICLE,
        "edge": "hold: the edge to stop on.",
        "lane_index": "hold: the lane's index on it.",
        "pos_m": "hold: where on the lane to stop [m from its start].",
        "speed_m_s": "set_speed: the speed [m/s] (negative: back to its own).",
        "mode": "set_speed_mode: SUMO's speed mode bits.",
    },
    "AuctionOut": {
        "auction_id": AUCTION,
        "junction": JUNCTION,
        "time_s": "When it was held [s].",
        "strategy": "The strategy that held it.",
        "concurrent": "Non-conflicting movements go together.",
        "order": "The agents, first to go first.",
        "bids": "Each agent's bid, in order.",
        "slot_quality": "Each slot's quality, in order.",
        "payments": "Each agent's payment, in order.",
        "released_before": "Agents already released when it was held.",
    },
    "ReleaseOut": {
        "auction_id": AUCTION,
        "junction": JUNCTION,
        "vehicle": VEHICLE,
        "time_s": "When it was let go [s].",
        "forced": "By the watchdog (nothing moved for watchdog_s).",
    },
    "EntryOut": {
        "junction": JUNCTION,
        "vehicle": VEHICLE,
        "how": "Why it went onto the junction.",
        "go_s": "When it went [s].",
        "active_s": "Since when it was an active agent [s].",
    },
    "JunctionDecision": {"auction_id": AUCTION, "held_agents": "Active agents held, sorted."},
    "VehicleDecision": {"junction": JUNCTION, "decision": "Held, or free to go."},
    "ObservationAnswer": {
        "area": "The area's id.",
        "time_s": "The batch's time [s].",
        "junctions": "Per junction: its turn order and holds.",
        "vehicles": "Per vehicle on an approach or in a box: hold or go.",
        "commands": "What to tell the vehicles.",
        "auctions": "Auctions held at this step.",
        "releases": "Vehicles let go at this step.",
        "entries": "Vehicles that went onto a junction at this step.",
        "tracked_vehicles": "Vehicles the area tracks now.",
        "decide_ms": "The controller's decision time [ms].",
    },
    "DefectionAnswer": {
        "junction": JUNCTION,
        "state": "The junction's turn order and holds now.",
        "entries": "The defector's entry.",
    },
    "RegistrationAnswer": {
        "area": "The area's id.",
        "strategy": "Its strategy.",
        "seed": "Its seed.",
        "junctions": "Its junctions.",
        "incoming_lanes": "Approaches over all its junctions.",
    },
    "AreaState": {
        "area": "The area's id.",
        "strategy": "Its strategy.",
        "seed": "Its seed.",
        "junctions": "Its junctions.",
        "failure": "What failed, and when (status failed).",
        "tracked_vehicles": "Vehicles it tracks now.",
    },
    "AreaList": {"areas": "Every live area."},
    "Problem": {
        "type": "A URI naming the problem type (the code's anchor).",
        "title": "The code's fixed title.",
        "status": "The HTTP status.",
        "detail": "What is wrong, naming the field.",
    },
}


def dataclass_comments(cls: type) -> dict[str, str]:
    """The ``#:`` comments above each field of a settings dataclass, joined (a field right
    under another one shares its comment)."""
    out, pending, last = {}, [], None
    for line in inspect.getsource(cls).splitlines():
        comment = re.match(r"\s+#: ?(.*)$", line)
        field = re.match(r"\s+(\w+): ", line)
        if comment:
            pending.append(comment.group(1))
        elif field:
            last = " ".join(pending) if pending else last
            if last:
                out[field.group(1)] = last
            pending = []
        else:
            pending, last = [], None
    return out


def describe(models: dict[str, type]) -> None:
    """Set the descriptions of ``DESCRIPTIONS`` on the models (name -> model, in the order
    they were defined: each is rebuilt after the models it holds)."""
    for name, fields in DESCRIPTIONS.items():
        for field, text in fields.items():
            models[name].model_fields[field].description = text
    for model in models.values():
        model.model_rebuild(force=True)
