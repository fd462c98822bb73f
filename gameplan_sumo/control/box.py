"""Don't block the box: a vehicle is released only if there is room for it behind the junction.

A release into an exit lane whose queue reaches back to the junction would leave the vehicle
standing in the box, blocking every movement it crosses; at city scale that spreads spillback
from junction to junction. An exit lane has no room while a slow vehicle stands within
``room_m`` of its start.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..model.network import JunctionModel
from ..model.snapshot import Snapshot


class BoxGuard:
    """Which exit lanes of the controlled movements have no room, step by step (pure)."""

    def __init__(
        self,
        junctions: Iterable[JunctionModel],
        room_m: float,
        slow_m_s: float,
        filling_m: float = 0.0,
    ) -> None:
        self.room_m = room_m
        self.slow_m_s = slow_m_s
        self.filling_m = filling_m
        self._exit_lanes = {link.to_lane for j in junctions for link in j.links}
        #: Exit lanes with no room: a slow vehicle within ``room_m`` of the start.
        self.blocked: set[str] = set()
        #: Exit lanes filling up: a slow vehicle within ``filling_m`` of the start (the
        #: early warning of gridlock, ``gameplan_sumo/control/gridlock.py``).
        self.filling: set[str] = set()

    def observe(self, snap: Snapshot) -> None:
        """Find the exit lanes blocked and filling in ``snap``: a vehicle slower than
        ``slow_m_s`` [m/s] within ``room_m`` (``filling_m``) [m] of the lane's start."""
        exits, pos, speed, slow = self._exit_lanes, snap.lane_pos_m, snap.speed_m_s, self.slow_m_s
        reach = max(self.room_m, self.filling_m)
        queued = [
            (lane, pos[i])
            for i, lane in enumerate(snap.lane)
            if lane in exits and pos[i] < reach and speed[i] < slow
        ]
        self.blocked = {lane for lane, p in queued if p < self.room_m}
        self.filling = {lane for lane, p in queued if p < self.filling_m}

    def has_room(self, junction: JunctionModel, link: int | None) -> bool:
        """Is there room behind ``junction`` on the exit lane of movement ``link``?"""
        if link is None:
            return True
        return junction.links_by_index()[link].to_lane not in self.blocked
