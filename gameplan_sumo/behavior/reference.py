"""Readable networkx reference of CMetric's centralities, to check the fast path in tests.

Brute-force neighbour search, a Python set per vehicle for the degree memory, and
networkx's ``closeness_centrality`` (Wasserman-Faust). Slow by design; never used in a run.
"""

from __future__ import annotations

import itertools
import math

import networkx as nx

from ..model.snapshot import Snapshot


class ReferenceCentralities:
    """Degree with temporal memory and closeness per step, the obvious way."""

    def __init__(self, radius_m: float) -> None:
        self.radius_m = radius_m
        self.memory: dict[str, set[str]] = {}

    def update(self, snap: Snapshot) -> tuple[dict[str, int], dict[str, float]]:
        present = set(snap.ids)
        for vid in [v for v in self.memory if v not in present]:
            del self.memory[vid]
        graph = nx.Graph()
        graph.add_nodes_from(snap.ids)
        for i, j in itertools.combinations(range(len(snap)), 2):
            d = math.hypot(snap.x_m[i] - snap.x_m[j], snap.y_m[i] - snap.y_m[j])
            if d <= self.radius_m:
                graph.add_edge(snap.ids[i], snap.ids[j], distance=d)
        speed = dict(zip(snap.ids, snap.speed_m_s, strict=True))
        for vid in snap.ids:
            mem = self.memory.setdefault(vid, set())
            mem.update(n for n in graph.neighbors(vid) if speed[n] <= speed[vid])
        degree = {vid: len(self.memory[vid]) for vid in snap.ids}
        return degree, nx.closeness_centrality(graph)
