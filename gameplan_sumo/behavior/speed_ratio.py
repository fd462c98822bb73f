"""The naive yardsticks: observed speed over the lane's speed limit over the window, as a
mean (``speed-ratio``) or as the window's top value (``max-speed-ratio``).

Profiles that any CMetric result should be compared with: aggressive drivers in the bundled
population drive faster, so speed alone already says a lot. The mean includes braking on the
approach; the maximum is what CMetric's overspeeding indicator looks at.
"""

from __future__ import annotations

import numpy as np

from ..model.snapshot import Snapshot
from .base import ProfileContext, ProfileScores, register_profile
from .window import RollingWindow


@register_profile("speed-ratio")
class SpeedRatioProfile:
    """zeta = mean over the window of speed / lane speed limit (samples on normal lanes only)."""

    name = "speed-ratio"

    def __init__(self, config, context: ProfileContext) -> None:
        self.dt = context.step_length_s
        self.limits = context.lane_speed_m_s
        self.window = RollingWindow(
            max(2, int(round(config.window_s / self.dt))), ("ratio", "on_lane")
        )

    def update(self, snap: Snapshot, rows: np.ndarray | None = None) -> ProfileScores:
        slots, _gone = self.window.align(snap.ids)
        limit = np.array([self.limits.get(lane, np.nan) for lane in snap.lane], dtype=float)
        on_lane = ~np.isnan(limit)
        ratio = np.where(on_lane, snap.speed_m_s / np.where(on_lane, limit, 1.0), 0.0)
        self.window.push(slots, ratio=ratio, on_lane=on_lane.astype(float))
        ids = snap.ids
        if rows is not None:
            ids, slots = tuple(snap.ids[i] for i in rows), slots[rows]
        r, valid = self.window.window(slots, "ratio")
        w, _ = self.window.window(slots, "on_lane")
        w = w * valid
        n = w.sum(axis=1)
        return ProfileScores(
            snap.time_s, ids, self._combine(r, w, n), self.window.samples(slots) * self.dt
        )

    @staticmethod
    def _combine(ratio: np.ndarray, weight: np.ndarray, n: np.ndarray) -> np.ndarray:
        """Mean of the samples on normal lanes (0 without any)."""
        return np.where(n > 0, (ratio * weight).sum(axis=1) / np.maximum(n, 1), 0.0)


@register_profile("max-speed-ratio")
class MaxSpeedRatioProfile(SpeedRatioProfile):
    """zeta = the window's highest speed / lane speed limit (samples on normal lanes only)."""

    name = "max-speed-ratio"

    @staticmethod
    def _combine(ratio: np.ndarray, weight: np.ndarray, n: np.ndarray) -> np.ndarray:
        return np.where(n > 0, np.max(ratio * weight, axis=1), 0.0)
