"""Bounds on when a vehicle can be somewhere: the controller lets two crossing movements go
together only when these bounds keep them apart at the crossing (pure)."""

from __future__ import annotations

import math

#: The hardest a vehicle is assumed to accelerate, for the earliest it can get somewhere
#: [m/s^2] (SUMO's default car: 2.6; the simulated aggressive drivers up to about 4.4).
MAX_ACCEL_M_S2 = 4.0
#: The gentlest a vehicle that is let go is assumed to accelerate, for the latest it is
#: past somewhere [m/s^2] (a loaded truck).
MIN_ACCEL_M_S2 = 1.0


def earliest_s(distance_m: float, speed_m_s: float) -> float:
    """The least time to cover ``distance_m`` from ``speed_m_s`` [s] (at ``MAX_ACCEL_M_S2``,
    no speed limit)."""
    d, v = max(distance_m, 0.0), max(speed_m_s, 0.0)
    return (math.sqrt(v * v + 2.0 * MAX_ACCEL_M_S2 * d) - v) / MAX_ACCEL_M_S2


def latest_s(distance_m: float, speed_m_s: float) -> float:
    """The most time to cover ``distance_m`` from ``speed_m_s`` [s] for a vehicle that goes
    (accelerating at least at ``MIN_ACCEL_M_S2``; one that stops inside the junction is
    stopped for by SUMO's own check of vehicles on the junction)."""
    d, v = max(distance_m, 0.0), max(speed_m_s, 0.0)
    return (math.sqrt(v * v + 2.0 * MIN_ACCEL_M_S2 * d) - v) / MIN_ACCEL_M_S2
