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

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, shortest_path
from scipy.spatial import cKDTree

from ..model.snapshot import Snapshot
from .base import INDICATORS, ProfileContext, ProfileScores, register_profile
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

#: Components up to this size get their distances from batched boolean matrix products;
#: larger ones from scipy's BFS, one component at a time.
_BATCH_MAX = 16


def neighbour_pairs(x: np.ndarray, y: np.ndarray, radius_m: float) -> np.ndarray:
    """(m, 2) index pairs i < j with distance <= radius_m."""
    if len(x) < 2:
        return np.empty((0, 2), dtype=np.int64)
    return cKDTree(np.column_stack((x, y))).query_pairs(radius_m, output_type="ndarray")


def closeness(n: int, pairs: np.ndarray) -> np.ndarray:
    """Wasserman-Faust closeness of every vertex of the unweighted graph (n vertices, pairs).

    C(u) = ((k-1)/(n-1)) * (k-1)/sum_v d(u, v) over the k vertices of u's component;
    isolated vertices get 0.
    """
    out = np.zeros(n)
    if n < 2 or len(pairs) == 0:
        return out
    adj = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)).tocsr()
    n_comp, labels = connected_components(adj, directed=False)
    size = np.bincount(labels, minlength=n_comp)
    dist_sum = np.zeros(n)
    # pairs: distance 1 to the partner
    two = size[labels] == 2
    dist_sum[two] = 1.0
    # small components: batched all-pairs BFS, grouped by padded size
    for lo, hi in ((3, 4), (5, 8), (9, _BATCH_MAX)):
        comps = np.flatnonzero((size >= lo) & (size <= hi))
        if len(comps):
            _batched_distance_sums(comps, labels, pairs, hi, dist_sum)
    # large components: scipy BFS per component
    large = np.flatnonzero(size > _BATCH_MAX)
    sym = adj + adj.T if len(large) else None
    for comp in large:
        members = np.flatnonzero(labels == comp)
        d = shortest_path(sym[members][:, members], unweighted=True, directed=False)
        dist_sum[members] = d.sum(axis=1)
    k = size[labels].astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = ((k - 1) / (n - 1)) * (k - 1) / dist_sum
    return np.where(k > 1, c, 0.0)


def _batched_distance_sums(
    comps: np.ndarray, labels: np.ndarray, pairs: np.ndarray, width: int, dist_sum: np.ndarray
) -> None:
    """Sum of hop distances for every vertex of the components ``comps`` (each <= width)."""
    batch = np.full(labels.max() + 1, -1)
    batch[comps] = np.arange(len(comps))
    members = np.flatnonzero(batch[labels] >= 0)
    order = np.lexsort((members, batch[labels[members]]))
    members = members[order]
    b_of = batch[labels[members]]
    starts = np.searchsorted(b_of, np.arange(len(comps)))
    local = np.empty(len(labels), dtype=np.int64)
    local[members] = np.arange(len(members)) - starts[b_of]
    keep = batch[labels[pairs[:, 0]]] >= 0
    p = pairs[keep]
    b = batch[labels[p[:, 0]]]
    adj = np.zeros((len(comps), width, width), dtype=bool)
    adj[b, local[p[:, 0]], local[p[:, 1]]] = True
    adj[b, local[p[:, 1]], local[p[:, 0]]] = True
    reach = np.broadcast_to(np.eye(width, dtype=bool), adj.shape).copy()
    total = np.zeros((len(comps), width))
    a = adj.astype(np.float32)
    for hops in range(1, width):
        grown = (np.matmul(reach.astype(np.float32), a) > 0) | reach
        new = grown & ~reach
        if not new.any():
            break
        total += hops * new.sum(axis=2)
        reach = grown
    dist_sum[members] = total[b_of, local[members]]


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
        drop = np.isin(self._seen >> 32, gone) | np.isin(self._seen & 0xFFFFFFFF, gone)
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
        limit = np.array([self.limits.get(lane, np.nan) for lane in snap.lane], dtype=float)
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
        d, d_valid = self.window.window(slots, "degree")
        c, c_valid = self.window.window(slots, "closeness")
        r, r_valid = self.window.window(slots, "speed_ratio")
        ind = cmetric_indicators(
            d,
            d_valid,
            c,
            c_valid,
            r,
            r_valid,
            self.dt,
            self.smoothing_samples,
            self.noise,
            self.overspeed_threshold,
        )
        zeta = sum(self.weights[k] * ind[k] / self.scales[k] for k in INDICATORS)
        observed = self.window.samples(slots) * self.dt
        return ProfileScores(time_s, ids, np.asarray(zeta, dtype=float), observed, ind)


@register_profile("cmetric-graph")
class CMetricGraphProfile(CMetricProfile):
    """CMetric from the traffic graph's centralities only, as in the paper (no speed term):
    the overspeeding indicator is left out whatever the scenario's weights say."""

    name = "cmetric-graph"
    default_weights = GRAPH_DEFAULT_WEIGHTS

    def __init__(self, config, context: ProfileContext) -> None:
        super().__init__(config, context)
        self.weights["overspeeding"] = 0.0
