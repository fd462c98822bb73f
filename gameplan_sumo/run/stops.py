"""Stops per vehicle, counted from every step's speeds.

A stop begins when a vehicle that has been moving (at ``MOVING_FROM_M_S`` or faster since its
last stop) gets slower than ``STOPPED_BELOW_M_S``: held at a stop line, queued, or waiting to
turn alike. SUMO's tripinfo ``waitingCount`` leaves out time at scheduled stops, so a
controller's holds would not count there; the gap between the two speeds keeps a vehicle
creeping in a queue from counting one stop per step.
"""

from __future__ import annotations

import numpy as np

from ..model.snapshot import Snapshot

#: Slower than this a vehicle stands [m/s] (SUMO's halting speed).
STOPPED_BELOW_M_S = 0.1
#: A new stop counts only after the vehicle has been at least this fast again [m/s].
MOVING_FROM_M_S = 1.0


class StopCounter:
    """Sees each step's snapshot; ``stops`` maps vehicle id -> stops so far."""

    def __init__(self) -> None:
        self.stops: dict[str, int] = {}
        self._moving: set[str] = set()

    def observe(self, snap: Snapshot) -> None:
        speed = np.asarray(snap.speed_m_s)
        if not len(speed):
            return
        ids = snap.ids
        moving = self._moving
        moving.update(ids[i] for i in np.flatnonzero(speed >= MOVING_FROM_M_S))
        for i in np.flatnonzero(speed < STOPPED_BELOW_M_S):
            v = ids[i]
            if v in moving:
                moving.discard(v)
                self.stops[v] = self.stops.get(v, 0) + 1
