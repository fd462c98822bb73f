"""What roadside sensors see at one instant: the controller's only view of traffic.

A :class:`Snapshot` holds ids, positions, speeds, headings and lanes. It has no field for a
vehicle's type, SUMO parameters or valuation, so nothing downstream of it can read them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: A vehicle's length when it was not observed: SUMO's default passenger car [m].
DEFAULT_LENGTH_M = 5.0
_NO_LENGTHS = np.zeros(0)


@dataclass(frozen=True)
class Snapshot:
    """Observed state of all vehicles at ``time_s``; arrays are aligned with ``ids``.

    Positions are SUMO network coordinates [m]; speeds [m/s]; heading is SUMO's angle
    [deg, 0 = north, clockwise]; ``lane_pos_m`` is the distance from the lane's start [m];
    ``next_edge`` is the next edge of the vehicle's route (what a turn signal or a
    navigation intent tells a roadside unit), ``after_next_edge`` the one after it (the turn
    it will take at a junction just beyond a short approach); ``length_m`` is what a
    roadside sensor measures of each vehicle [m].
    """

    time_s: float
    ids: tuple[str, ...]
    x_m: np.ndarray
    y_m: np.ndarray
    speed_m_s: np.ndarray
    heading_deg: np.ndarray
    lane: tuple[str, ...]
    lane_pos_m: np.ndarray
    #: Next edge of each vehicle's route ('' at its last edge); empty when not observed.
    next_edge: tuple[str, ...] = ()
    #: The edge after ``next_edge`` ('' near its route's end); empty when not observed.
    after_next_edge: tuple[str, ...] = ()
    #: Vehicle lengths [m]; empty when not observed (readers assume ``DEFAULT_LENGTH_M``).
    length_m: np.ndarray = field(default_factory=lambda: _NO_LENGTHS)

    def __len__(self) -> int:
        return len(self.ids)

    def length_of(self, i: int) -> float:
        """Length of vehicle ``i`` [m] (``DEFAULT_LENGTH_M`` when not observed)."""
        return float(self.length_m[i]) if len(self.length_m) else DEFAULT_LENGTH_M

    def next_edges(self, i: int) -> tuple[str, str]:
        """The next edge of vehicle ``i``'s route and the one after it ('' when unknown)."""
        nxt = self.next_edge[i] if self.next_edge else ""
        return nxt, self.after_next_edge[i] if self.after_next_edge else ""

    @staticmethod
    def empty(time_s: float = 0.0) -> Snapshot:
        z = np.zeros(0)
        return Snapshot(time_s, (), z, z, z, z, (), z, ())
