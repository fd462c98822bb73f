"""Where things are on a SUMO network: edge shapes and junction positions (via sumolib), for
maps and for placing surrogate-safety conflicts at junctions."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sumolib
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class NetworkGeometry:
    """Normal edges' shapes and junctions' positions, in network coordinates [m]."""

    #: Edge id -> its shape, a polyline of (x, y) points [m] (internal edges left out).
    edges: dict[str, tuple[tuple[float, float], ...]]
    #: Junction id -> (x, y) of its node [m].
    junctions: dict[str, tuple[float, float]]

    def nearest_junction(
        self, x_m: np.ndarray, y_m: np.ndarray, within_m: float
    ) -> list[str | None]:
        """The junction nearest each point, if one is within ``within_m`` [m] (else None)."""
        ids = list(self.junctions)
        if not ids or not len(x_m):
            return [None] * len(x_m)
        tree = cKDTree(np.array([self.junctions[j] for j in ids]))
        dist, k = tree.query(np.column_stack((x_m, y_m)))
        return [ids[i] if d <= within_m else None for d, i in zip(dist, k, strict=True)]


def read_geometry(net_file: Path) -> NetworkGeometry:
    """Read the shapes of ``net_file`` (a ``.net.xml``)."""
    net = sumolib.net.readNet(str(net_file), withInternal=False)
    edges = {
        e.getID(): tuple((float(x), float(y)) for x, y, *_ in e.getShape())
        for e in net.getEdges()
        if e.getFunction() != "internal"
    }
    junctions = {
        n.getID(): (float(n.getCoord()[0]), float(n.getCoord()[1]))
        for n in net.getNodes()
        if n.getType() != "internal"
    }
    return NetworkGeometry(edges, junctions)


@dataclass(frozen=True)
class Approaches:
    """A junction's node type and incoming normal edges."""

    node_type: str
    #: (edge id, length [m], speed limit [m/s]) of each incoming normal edge.
    edges: tuple[tuple[str, float, float], ...]


def read_approaches(net_file: Path) -> dict[str, Approaches]:
    """Junction id -> its node type and incoming normal edges, for every non-internal node
    of ``net_file``."""
    net = sumolib.net.readNet(str(net_file), withInternal=False)
    return {
        n.getID(): Approaches(
            str(n.getType()),
            tuple(
                (e.getID(), float(e.getLength()), float(e.getSpeed()))
                for e in n.getIncoming()
                if e.getFunction() != "internal"
            ),
        )
        for n in net.getNodes()
        if n.getType() != "internal"
    }
