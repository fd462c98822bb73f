"""What roadside sensors see at one instant: the controller's only view of traffic.

A :class:`Snapshot` holds ids, positions, speeds, headings and lanes. It has no field for a
vehicle's type, SUMO parameters or valuation, so nothing downstream of it can read them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Snapshot:
    """Observed state of all vehicles at ``time_s``; arrays are aligned with ``ids``.

    Positions are SUMO network coordinates [m]; speeds [m/s]; heading is SUMO's angle
    [deg, 0 = north, clockwise]; ``lane_pos_m`` is the distance from the lane's start [m];
    ``next_edge`` is the next edge of the vehicle's route (what a turn signal or a
    navigation intent tells a roadside unit).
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

    def __len__(self) -> int:
        return len(self.ids)

    @staticmethod
    def empty(time_s: float = 0.0) -> Snapshot:
        z = np.zeros(0)
        return Snapshot(time_s, (), z, z, z, z, (), z, ())
