"""A user's own SUMO route, trip and flow files, routed by SUMO's duarouter into one vehicle
per departure with its full route (lane permissions respected for passenger cars)."""

from __future__ import annotations

import subprocess
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from ..drivers.demand import GivenTrip
from ..model.errors import ScenarioError
from .binaries import binary


def resolve_route_files(files: Sequence[str], base_dir: str | None) -> list[Path]:
    """The route files of a scenario (relative to its folder), checked to exist."""
    out = []
    for k, name in enumerate(files):
        path = Path(name).expanduser()
        if not path.is_absolute() and base_dir:
            path = Path(base_dir) / path
        if not path.is_file():
            raise ScenarioError(f"demand.route_files[{k}]: no such file {name!r}")
        out.append(path.resolve())
    if not out:
        raise ScenarioError("demand.route_files: give at least one file for demand.mode: routes")
    return out


def read_route_files(files: Sequence[Path], net_path: Path) -> list[GivenTrip]:
    """Every vehicle the files describe (trips and flows expanded), with its route."""
    with tempfile.TemporaryDirectory(prefix="gameplan-sumo-routes-") as tmp:
        out = Path(tmp) / "routed.rou.xml"
        cmd = [
            binary("duarouter"),
            "--net-file",
            str(net_path),
            "--route-files",
            ",".join(str(f) for f in files),
            "--output-file",
            str(out),
            "--no-step-log",
            "--no-warnings",
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not out.exists():
            lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
            errors = [ln for ln in lines if ln.startswith("Error")] or lines or ["unknown error"]
            raise ScenarioError(f"demand.route_files: duarouter: {errors[0]}")
        trips = []
        for el in ET.parse(out).getroot().iter("vehicle"):
            route = el.find("route")
            if route is None or not route.get("edges"):
                continue
            trips.append(
                GivenTrip(
                    el.get("id", ""), float(el.get("depart", 0)), tuple(route.get("edges").split())
                )
            )
    return trips
