"""A user's own SUMO route, trip and flow files, routed by SUMO's duarouter into one vehicle
per departure with its full route, its own vType and attributes (each vehicle routed by the
lane permissions of its own vClass; public transport, which duarouter skips by default, too).
"""

from __future__ import annotations

import gzip
import subprocess
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from ..drivers.demand import GivenTrip, UserVType
from ..model.errors import ScenarioError
from .binaries import binary, sumo_home
from .networks import SUMO_PREFIX
from .permissions import DEFAULT_TYPES, check_input_routes, check_routes, edge_classes

#: Vehicle attributes that are not copied as they are (the id is kept, the type is ours).
_NOT_COPIED = ("id", "type")


def route_file_path(name: str, base_dir: str | None) -> Path:
    """Where a route file named in a scenario is: ``sumo:tools/game/...`` relative to the
    installed SUMO's home (as ``network:``), else relative to the scenario's folder."""
    if name.startswith(SUMO_PREFIX):
        home = sumo_home()
        if home is None:
            raise ScenarioError(f"demand.route_files: {name!r} needs an installed SUMO")
        return home / name.removeprefix(SUMO_PREFIX)
    path = Path(name).expanduser()
    if not path.is_absolute() and base_dir:
        path = Path(base_dir) / path
    return path


def resolve_route_files(files: Sequence[str], base_dir: str | None) -> list[Path]:
    """The route files of a scenario (relative to its folder, or ``sumo:`` paths into the
    installed SUMO), checked to exist."""
    out = []
    for k, name in enumerate(files):
        path = route_file_path(name, base_dir)
        if not path.is_file():
            raise ScenarioError(f"demand.route_files[{k}]: no such file {name!r}")
        out.append(path.resolve())
    if not out:
        raise ScenarioError("demand.route_files: give at least one file for demand.mode: routes")
    return out


def read_route_files(
    files: Sequence[Path],
    net_path: Path,
    additional: Sequence[Path] = (),
    end_s: float | None = None,
) -> list[GivenTrip]:
    """Every vehicle the files describe (trips and flows expanded), with its route and own
    vType; ``additional``: the scenario's additional files (bus stops, vTypes) they refer to;
    with ``end_s`` only vehicles departing before it (the demand period: a flow running all
    day is expanded only that far). A route over an edge its vehicle's class may not use is
    a ScenarioError naming both."""
    allowed = edge_classes(net_path)
    check_input_routes(files, additional, allowed)
    with tempfile.TemporaryDirectory(prefix="gameplan-sumo-routes-") as tmp:
        out = Path(tmp) / "routed.rou.xml"
        cmd = [
            binary("duarouter"),
            "--net-file",
            str(net_path),
            "--route-files",
            ",".join(str(f) for f in _with_named_default_type(files, Path(tmp))),
            "--output-file",
            str(out),
            "--ptline-routing",
            "--no-step-log",
            "--no-warnings",
        ]
        if additional:
            cmd += ["--additional-files", ",".join(str(f) for f in additional)]
        if end_s is not None:
            cmd += ["--end", str(end_s)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not out.exists():
            lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
            errors = [ln for ln in lines if ln.startswith("Error")] or lines or ["unknown error"]
            raise ScenarioError(f"demand.route_files: duarouter: {errors[0]}")
        trips = _routed_trips(ET.parse(out).getroot(), _vtype_ids(additional))
    if end_s is not None:
        trips = [t for t in trips if t.depart_s < end_s]
    check_routes(trips, allowed)
    return trips


#: SUMO's name for the type (or type distribution) of vehicles that name none.
SUMO_DEFAULT_TYPE = "DEFAULT_VEHTYPE"
#: What it is renamed to for duarouter, which then writes the type it drew for each vehicle
#: (for the default it writes none, and the route it found may be a bicycle's).
NAMED_DEFAULT_TYPE = "gameplan_sumo_default"
_DEPARTING = ("vehicle", "flow", "trip")


def _with_named_default_type(files: Sequence[Path], tmp: Path) -> list[Path]:
    """``files``, or copies in ``tmp`` where a user's own ``DEFAULT_VEHTYPE`` (a type or a
    distribution) has another name that every vehicle without a type names."""
    roots = [_parse(f) for f in files]
    defines = any(
        el.get("id") == SUMO_DEFAULT_TYPE
        for root in roots
        for el in root.iter()
        if el.tag in ("vType", "vTypeDistribution")
    )
    if not defines:
        return list(files)
    out = []
    for k, (path, root) in enumerate(zip(files, roots, strict=True)):
        for el in root.iter():
            if el.tag in ("vType", "vTypeDistribution") and el.get("id") == SUMO_DEFAULT_TYPE:
                el.set("id", NAMED_DEFAULT_TYPE)
            elif el.tag in _DEPARTING and el.get("type", SUMO_DEFAULT_TYPE) == SUMO_DEFAULT_TYPE:
                el.set("type", NAMED_DEFAULT_TYPE)
        copy = tmp / f"{k}-{path.name.removesuffix('.gz')}"
        ET.ElementTree(root).write(copy, encoding="utf-8")
        out.append(copy)
    return out


def _parse(path: Path) -> ET.Element:
    """The root of an XML file, gzipped or not."""
    with gzip.open(path) if path.suffix == ".gz" else open(path, "rb") as fh:
        return ET.parse(fh).getroot()


def _routed_trips(root: ET.Element, external: set[str]) -> list[GivenTrip]:
    """The vehicles of duarouter's output, each with its vType (written before its first use)."""
    types = {
        name: UserVType(name, (("vClass", vclass),), external=True)
        for name, vclass in DEFAULT_TYPES.items()
    }
    trips = []
    for el in root:
        if el.tag == "vType":
            name = el.get("id", "")
            attrs = tuple((k, v) for k, v in el.attrib.items() if k != "id")
            types[name] = UserVType(name, attrs, _inner_xml(el), external=name in external)
        if el.tag != "vehicle":
            continue
        route = el.find("route")
        if route is None or not route.get("edges"):
            continue
        type_id = el.get("type")
        trips.append(
            GivenTrip(
                el.get("id", ""),
                float(el.get("depart", 0)),
                tuple(route.get("edges", "").split()),
                types.get(type_id) if type_id else None,
                tuple((k, v) for k, v in el.attrib.items() if k not in _NOT_COPIED),
                _inner_xml(el),
            )
        )
    return trips


def _inner_xml(el: ET.Element) -> str:
    return "".join(ET.tostring(child, encoding="unicode") for child in el).strip()


def _vtype_ids(files: Sequence[Path]) -> set[str]:
    """vTypes the additional files define (SUMO loads those itself)."""
    ids = set()
    for path in files:
        try:
            ids |= {el.get("id", "") for el in ET.parse(path).getroot().iter("vType")}
        except ET.ParseError as exc:
            raise ScenarioError(
                f"sumo.options.additional-files: cannot read {path}: {exc}"
            ) from None
    return ids
