"""Which vehicle classes may use which edge, and routes checked against their vehicle's class.

Read from the ``.net.xml``'s lane permissions with sumolib's own rule (``allow`` /
``disallow``); an edge is open to a class when one of its lanes is. ``ignoring`` goes anywhere.
"""

from __future__ import annotations

import gzip
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from sumolib.net.lane import get_allowed

from ..drivers.demand import PASSENGER, GivenTrip
from ..model.errors import ScenarioError

#: The class SUMO lets onto every lane.
IGNORING = "ignoring"
#: SUMO's built-in vTypes (known without a definition) and their classes.
DEFAULT_TYPES = {
    "DEFAULT_VEHTYPE": PASSENGER,
    "DEFAULT_BIKETYPE": "bicycle",
    "DEFAULT_PEDTYPE": "pedestrian",
    "DEFAULT_TAXITYPE": "taxi",
    "DEFAULT_RAILTYPE": "rail",
}


def edge_classes(net_path: Path) -> dict[str, frozenset[str]]:
    """Vehicle classes allowed on each normal edge of a network (on any of its lanes)."""
    opener = gzip.open if str(net_path).endswith(".gz") else open
    out: dict[str, frozenset[str]] = {}
    with opener(net_path, "rb") as f:
        for _, el in ET.iterparse(f):
            if el.tag != "edge":
                continue
            if el.get("function") != "internal":
                classes: set[str] = set()
                for lane in el.iter("lane"):
                    classes |= get_allowed(lane.get("allow"), lane.get("disallow"))
                out[el.get("id", "")] = frozenset(classes)
            el.clear()
    return out


def check_route(
    vehicle: str, vclass: str, edges: Iterable[str], allowed: Mapping[str, frozenset[str]]
) -> None:
    """A ScenarioError naming the vehicle and the first edge its class may not use."""
    if vclass == IGNORING:
        return
    for edge in edges:
        if edge in allowed and vclass not in allowed[edge]:
            raise ScenarioError(
                f"demand.route_files: vehicle {vehicle!r} (vClass {vclass}) may not use "
                f"edge {edge!r} (its lanes do not allow {vclass})"
            )


def check_routes(trips: Sequence[GivenTrip], allowed: Mapping[str, frozenset[str]]) -> None:
    """Every routed vehicle's route against its own class."""
    for t in trips:
        check_route(t.id, t.vclass, t.route, allowed)


def check_input_routes(
    files: Sequence[Path], additional: Sequence[Path], allowed: Mapping[str, frozenset[str]]
) -> None:
    """The edges the user's files name (routes, from / to / via) against each vehicle's
    class, before duarouter runs (whose own error would not name the edge)."""
    classes: dict[str, str] = dict(DEFAULT_TYPES)
    routes: dict[str, list[str]] = {}
    vehicles = []
    for path in [*additional, *files]:
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as exc:
            raise ScenarioError(f"demand.route_files: cannot read {path}: {exc}") from None
        for el in root.iter("vType"):
            classes[el.get("id", "")] = el.get("vClass", PASSENGER)
        for el in root.iter("route"):
            if el.get("id"):
                routes[el.get("id", "")] = el.get("edges", "").split()
        vehicles += [el for tag in ("vehicle", "trip", "flow") for el in root.iter(tag)]
    for el in vehicles:
        vclass = classes.get(el.get("type", ""), "") if el.get("type") else PASSENGER
        if not vclass:  # a vTypeDistribution: checked once duarouter has drawn the type
            continue
        edges = [el.get("from", ""), *el.get("via", "").split(), el.get("to", "")]
        inline = el.find("route")
        if inline is not None:
            edges += inline.get("edges", "").split()
        edges += routes.get(el.get("route", ""), [])
        check_route(el.get("id", ""), vclass, [e for e in edges if e], allowed)
