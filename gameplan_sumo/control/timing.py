"""Bounds on when a vehicle can be somewhere: the controller lets two crossing movements go
together only when these bounds keep them apart at the crossing (pure)."""

from __future__ import annotations

import math

#: The hardest a vehicle is assumed to accelerate, for the earliest it can get somewhere
#: [m/s^2] (SUMO's default car: 2.6; the simulated aggressive drivers up to about 4.4).
MAX_ACCEL_M_S2 = 4.0
#: The gentlest a vehicle that is let go is assumed to accelerate, for the latest it is
#: past somewhere [m/s^2]: a car (SUMO's default 2.6, the simulated drivers from 2.4) and,
#: from ``LONG_VEHICLE_M`` (a length a sensor sees), a loaded truck or bus.
MIN_ACCEL_M_S2 = 2.0
MIN_ACCEL_LONG_M_S2 = 1.0
LONG_VEHICLE_M = 7.0
#: Shorter than this [m], a vehicle may be a bicycle: it may ride far below its path's limit
#: and not speed up (a motorbike is as short, and faster).
SHORT_VEHICLE_M = 2.5
#: A vehicle flowing at speed is assumed to get at most this much faster before a junction.
MAX_SPEED_UP = 1.1
#: A vehicle on a path through the box is assumed to go at least this share of the path's
#: speed limit once it goes (a turn's limit is lower than the road's; SUMO's drivers keep a
#: speed factor of about 0.8 to 1.2 of the limit).
MIN_SHARE_OF_LIMIT = 0.8


def earliest_s(distance_m: float, speed_m_s: float) -> float:
    """The least time to cover ``distance_m`` from ``speed_m_s`` [s] (at ``MAX_ACCEL_M_S2``,
    no speed limit)."""
    d, v = max(distance_m, 0.0), max(speed_m_s, 0.0)
    return (math.sqrt(v * v + 2.0 * MAX_ACCEL_M_S2 * d) - v) / MAX_ACCEL_M_S2


def latest_s(
    distance_m: float, speed_m_s: float, length_m: float = 5.0, limit_m_s: float = math.inf
) -> float:
    """The most time to cover ``distance_m`` from ``speed_m_s`` [s] for a vehicle of
    ``length_m`` [m] that goes: slowed at once to ``MIN_SHARE_OF_LIMIT`` of the speed limit
    ``limit_m_s`` of its path (a turn) if it is faster, then accelerating at least at
    ``MIN_ACCEL_M_S2`` (a long one at ``MIN_ACCEL_LONG_M_S2``) up to that speed. One that
    stops inside the junction is stopped for by SUMO's own check of vehicles on the junction;
    where it may stop at an internal stop, the caller gives no bound."""
    a = MIN_ACCEL_LONG_M_S2 if length_m >= LONG_VEHICLE_M else MIN_ACCEL_M_S2
    top = MIN_SHARE_OF_LIMIT * limit_m_s
    d, v = max(distance_m, 0.0), min(max(speed_m_s, 0.0), top)
    speeding_up_m = (top * top - v * v) / (2.0 * a)
    if d <= speeding_up_m:
        return (math.sqrt(v * v + 2.0 * a * d) - v) / a
    return (top - v) / a + (d - speeding_up_m) / top


def earliest_flowing_s(distance_m: float, speed_m_s: float) -> float:
    """The least time a vehicle flowing at ``speed_m_s`` needs for ``distance_m`` [s]: at
    most ``MAX_SPEED_UP`` times faster (one slower than 5 m/s may still accelerate hard)."""
    v = max(speed_m_s, 0.0)
    if v < 5.0:
        return earliest_s(distance_m, v)
    return max(distance_m, 0.0) / (MAX_SPEED_UP * v)
