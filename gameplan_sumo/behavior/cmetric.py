"""CMetric (Chandra et al.): aggressiveness zeta from centralities of the traffic graph.

Per step: vehicles closer than ``radius_m`` (mu) are neighbours (a k-d tree, no pairwise
Python loop). Two centralities per vehicle:

- degree with temporal memory: the number of distinct neighbours no faster than the
  vehicle that it has come within mu of since it was first seen (a set per vehicle, kept
  as sorted int64 pair keys; dropped when it leaves);
- Wasserman-Faust closeness on the unweighted graph (as networkx's ``closeness_centrality``).

Over the rolling window both curves become indicators (``window.cmetric_indicators``);
zeta is their weighted sum, each divided by its scale. Defaults below; each one can be
overridden in the scenario's ``behavior:`` section.
"""

from __future__ import annotations

from itertools import repeat

import numpy as np

from ..model.snapshot import Snapshot
from .base import INDICATORS, ProfileContext, ProfileScores, register_profile
from .graph import closeness, neighbour_pairs
from .window import RollingWindow, cmetric_indicators

#: Indicator weights and scales, calibrated once by ``tools/calibrate_cmetric.py`` on seeds
#: 101-105 of the three bundled flow scenarios (never the evaluation seeds); the record is
#: ``docs/results/cmetric_calibration.json``. Scales: each indicator's 95th percentile among
#: an all-conservative population. Weights: non-negative logistic regression at 33 %
#: aggressive. The graph centralities get (almost) no weight next to overspeeding at these
#: densities: vehicles rarely come within mu of each other in a 5 s window.
DEFAULT_WEIGHTS = {
    "overtaking": 0.0,
    "overspeeding": 4.1349,
    "closeness_trend": 0.8651,
    "lane_change": 0.0,
    "weaving": 0.0,
}
#: Weights of the graph-only variant ``cmetric-graph`` (same calibration, without overspeeding).
GRAPH_DEFAULT_WEIGHTS = {
    "overtaking": 4.0,
    "overspeeding": 0.0,
    "closeness_trend": 0.0,
    "lane_change": 0.0,
    "weaving": 0.0,
}
DEFAULT_SCALES = {
    "overtaking": 0.290909,
    "overspeeding": 0.039993,
    "closeness_trend": 0.013223,
    "lane_change": 0.25,
    "weaving": 0.121212,
}


#: Up to this many remembered pairs, new ones are merged in by sorting all of them again.
_SORT_MERGE = 2048


class DegreeMemory:
    """Distinct slower-or-equal neighbours met by each vehicle since it was first seen.

    Vehicles are known by their window slot (stable while present, reused after it
    leaves, when its memory is dropped first). A pair (i remembers j) is the key
    ``slot_i << 32 | slot_j`` in one sorted int64 array.
    """

    def __init__(self) -> None:
        self._seen = np.empty(0, dtype=np.int64)
        self._count = np.zeros(0, dtype=np.int64)

    def forget(self, slots: list[int]) -> None:
        """Drop the memory of vehicles that left (and memories of them)."""
        if not slots or not len(self._seen):
            if slots and len(self._count):
                self._count[[s for s in slots if s < len(self._count)]] = 0
            return
        gone = np.asarray(slots, dtype=np.int64)
        left = np.zeros(max(len(self._count), int(gone.max()) + 1), dtype=bool)
        left[gone] = True  # every remembered slot has a count, so is < len(self._count)
        drop = left[self._seen >> 32] | left[self._seen & 0xFFFFFFFF]
        self._seen = self._seen[~drop]
        self._count[gone[gone < len(self._count)]] = 0

    def update(self, slots: np.ndarray, speed: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        """Add this step's neighbours (pairs index into ``slots``); return the degree with
        memory aligned with ``slots``."""
        if len(slots) and slots.max() >= len(self._count):
            grown = np.zeros(2 * int(slots.max()) + 2, dtype=np.int64)
            grown[: len(self._count)] = self._count
            self._count = grown
        if len(pairs):
            a, b = pairs[:, 0], pairs[:, 1]
            a_remembers = speed[b] <= speed[a]  # equal speeds: both remember each other
            b_remembers = speed[a] <= speed[b]
            src = np.concatenate([a[a_remembers], b[b_remembers]])
            dst = np.concatenate([b[a_remembers], a[b_remembers]])
            keys = (slots[src] << 32) | slots[dst]
            pos = np.searchsorted(self._seen, keys)
            if len(self._seen):
                known = self._seen[np.minimum(pos, len(self._seen) - 1)] == keys
            else:
                known = np.zeros(len(keys), dtype=bool)
            new = np.flatnonzero(~known)
            if len(new):
                if len(self._seen) <= _SORT_MERGE:  # the same sorted keys, cheaper when few
                    self._seen = np.concatenate((self._seen, keys[new]))
                    self._seen.sort()
                else:
                    order = new[np.argsort(keys[new], kind="stable")]
                    self._seen = np.insert(self._seen, pos[order], keys[order])
                np.add.at(self._count, slots[src[new]], 1)
        return self._count[slots].copy()


@register_profile("cmetric+speed")
class CMetricProfile:
    """Rolling CMetric zeta for every observed vehicle: the graph indicators plus an
    overspeeding indicator (the window's top speed over the limit), hence ``+speed``; the
    calibration weights overspeeding most. ``cmetric-graph`` is the paper's graph-only form."""

    name = "cmetric+speed"
    default_weights = DEFAULT_WEIGHTS

    def __init__(self, config, context: ProfileContext) -> None:
        self.radius_m = config.radius_m
        self.dt = context.step_length_s
        self.noise = config.closeness_noise_per_s
        self.smoothing_samples = (
            int(round(config.smoothing_s / self.dt)) if config.smoothing_s else 0
        )
        self.weights = {**self.default_weights, **config.weights}
        self.scales = {**DEFAULT_SCALES, **config.scales}
        self.window = RollingWindow(
            max(2, int(round(config.window_s / self.dt))), ("degree", "closeness", "speed_ratio")
        )
        self.memory = DegreeMemory()
        self.limits = context.lane_speed_m_s
        self.overspeed_threshold = config.overspeed_threshold

    def update(self, snap: Snapshot, rows: np.ndarray | None = None) -> ProfileScores:
        pairs = neighbour_pairs(snap.x_m, snap.y_m, self.radius_m)
        slots, gone = self.window.align(snap.ids)
        self.memory.forget(gone)
        degree = self.memory.update(slots, snap.speed_m_s, pairs)
        limit = np.fromiter(map(self.limits.get, snap.lane, repeat(np.nan)), float, len(snap))
        self.window.push(
            slots,
            degree=degree,
            closeness=closeness(len(snap), pairs),
            speed_ratio=snap.speed_m_s / limit,
        )
        if rows is None:
            return self._score(snap.time_s, snap.ids, slots)
        if not len(rows):  # nobody to score this step
            empty = np.zeros(0)
            return ProfileScores(snap.time_s, (), empty, empty, dict.fromkeys(INDICATORS, empty))
        return self._score(snap.time_s, tuple(snap.ids[i] for i in rows), slots[rows])

    def _score(self, time_s: float, ids: tuple[str, ...], slots: np.ndarray) -> ProfileScores:
        (d, c, r), valid = self.window.windows(slots, ("degree", "closeness", "speed_ratio"))
        ind = cmetric_indicators(
            d,
            c,
            r,
            valid,
            self.dt,
            self.smoothing_samples,
            self.noise,
            self.overspeed_threshold,
        )
        zeta = sum(self.weights[k] * ind[k] / self.scales[k] for k in self._weighted())
        observed = self.window.samples(slots) * self.dt
        return ProfileScores(time_s, ids, np.asarray(zeta, dtype=float), observed, ind)

    def _weighted(self) -> list[str]:
        """The indicators zeta's sum needs: a term of weight 0 over a scale that is neither 0
        nor NaN is +-0.0 (every indicator is finite), and adding it to a partial sum (never
        -0.0: the sum starts at 0) changes no bit."""
        w, s = self.weights, self.scales
        kept = [k for k in INDICATORS if w[k] != 0.0 or s[k] == 0.0 or s[k] != s[k]]
        return kept or list(INDICATORS)


@register_profile("cmetric-graph")
class CMetricGraphProfile(CMetricProfile):
    """CMetric from the traffic graph's centralities only, as in the paper (no speed term):
    the overspeeding indicator is left out whatever the scenario's weights say."""

    name = "cmetric-graph"
    default_weights = GRAPH_DEFAULT_WEIGHTS

    def __init__(self, config, context: ProfileContext) -> None:
        super().__init__(config, context)
        self.weights["overspeeding"] = 0.0
