"""Parsing of quantities with units, e.g. speed limits given as ``45mph``."""

from __future__ import annotations

import re

#: Conversion factors to metres per second.
SPEED_UNITS_TO_M_S = {
    "m/s": 1.0,
    "mps": 1.0,
    "km/h": 1.0 / 3.6,
    "kmh": 1.0 / 3.6,
    "kph": 1.0 / 3.6,
    "mph": 0.44704,
}

_SPEED_RE = re.compile(r"^\s*([0-9]*\.?[0-9]+)\s*([a-zA-Z/]+)?\s*$")


def parse_speed(value: float | int | str) -> float:
    """Return a speed in m/s from a number (m/s) or a string such as ``"45mph"``, ``"50 km/h"``.

    Raises ``ValueError`` with the accepted units when the string cannot be read.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a speed, got {value!r}")
    if isinstance(value, (int, float)):
        speed = float(value)
    else:
        match = _SPEED_RE.match(str(value))
        if not match:
            raise ValueError(f"cannot read speed {value!r} (use e.g. 13.9, '45mph', '50km/h')")
        number, unit = match.groups()
        unit = (unit or "m/s").lower()
        if unit not in SPEED_UNITS_TO_M_S:
            known = ", ".join(sorted(SPEED_UNITS_TO_M_S))
            raise ValueError(f"unknown speed unit {unit!r} in {value!r} (known: {known})")
        speed = float(number) * SPEED_UNITS_TO_M_S[unit]
    if not speed > 0:
        raise ValueError(f"speed must be > 0, got {value!r}")
    return speed
