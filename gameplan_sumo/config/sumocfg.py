"""A SUMO configuration (``.sumocfg``) read as scenario keys: its network, route files
(``demand.mode: routes``), additional files (``sumo.options``), duration and step length.

Relative paths resolve against the ``.sumocfg``'s folder, as SUMO resolves them. Plain XML
(no sumolib): the loader merges the keys under the scenario's own and its ``--set``s.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from ..model.errors import ScenarioError

SUFFIX = ".sumocfg"


def is_sumocfg(name: str | Path) -> bool:
    return str(name).endswith(SUFFIX)


def sumocfg_keys(path: Path) -> dict[str, Any]:
    """Scenario keys from a ``.sumocfg``; ScenarioError when it cannot be read or has no net-file."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ScenarioError(f"network: cannot read the SUMO configuration {path}: {exc}") from None
    values = {el.tag: el.get("value", "") for el in root.iter() if el.get("value") is not None}
    folder = path.parent.resolve()

    def files(option: str) -> list[str]:
        names = [n.strip() for n in values.get(option, "").split(",") if n.strip()]
        return [str((folder / Path(n).expanduser()).resolve()) for n in names]

    nets = files("net-file")
    if len(nets) != 1:
        raise ScenarioError(f"network: {path} names no net-file (give one network)")
    keys: dict[str, Any] = {"name": path.name.removesuffix(SUFFIX), "network": nets[0]}
    if files("route-files"):
        keys["demand"] = {"mode": "routes", "route_files": files("route-files")}
    if files("additional-files"):
        keys["sumo"] = {"options": {"additional-files": ",".join(files("additional-files"))}}
    begin = _seconds(values.get("begin", "0"), "begin", path)
    if begin != 0:
        raise ScenarioError(
            f"network: {path}: begin {begin:g} s is not supported yet (a run starts at 0 s)"
        )
    if "end" in values:
        keys["duration_s"] = _seconds(values["end"], "end", path) - begin
    if "step-length" in values:
        keys["step_length_s"] = _seconds(values["step-length"], "step-length", path)
    return keys


def _seconds(text: str, option: str, path: Path) -> float:
    """SUMO's time value: seconds, or ``h:m:s`` / ``d:h:m:s``."""
    try:
        parts = [float(p) for p in text.strip().split(":")]
    except ValueError:
        raise ScenarioError(f"network: {path}: {option} {text!r} is not a time") from None
    total = 0.0
    for part, unit in zip(reversed(parts), (1, 60, 3600, 86400), strict=False):
        total += part * unit
    return total


def merged(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``base`` with every key of ``over`` put in (sections merged key by key)."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out
