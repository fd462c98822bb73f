"""Where movements cross inside a junction, from the internal lanes of a ``.net.xml``.

A vehicle let onto a junction blocks a crossing movement until its rear has passed the point
where the two paths cross (plus ``CLEAR_MARGIN_M`` for the other vehicle's width): a long vehicle whose
front is already out of the box may still block it. Two movements that merge meet at the end
of the box: there a vehicle blocks until its front is out (the other then follows it). The internal lanes are read with a light XML pass (sumolib's
``withInternal`` reading changes what a node's incoming edges are).
"""

from __future__ import annotations

import dataclasses
import gzip
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..model.network import JunctionModel

#: Paths that first meet this close to the end of the box merge there [m].
MERGE_END_M = 1.0
Point = tuple[float, float]


def _internal_lanes(path: Path) -> tuple[dict[str, tuple[float, list[Point]]], dict[str, str]]:
    """Internal lane -> (length [m], shape); internal lane -> the internal lane it goes on to
    (a movement split at an internal junction)."""
    lanes: dict[str, tuple[float, list[Point]]] = {}
    onward: dict[str, str] = {}
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rb") as fh:
        for _, el in ET.iterparse(fh, events=("end",)):
            if el.tag == "lane" and el.get("id", "").startswith(":"):
                shape = [tuple(map(float, p.split(",")[:2])) for p in el.get("shape", "").split()]
                lanes[el.get("id", "")] = (float(el.get("length", 0.0)), shape)
            elif el.tag == "connection" and el.get("from", "").startswith(":") and el.get("via"):
                onward[f"{el.get('from')}_{el.get('fromLane')}"] = el.get("via", "")
            elif el.tag == "edge":
                el.clear()
    return lanes, onward


class _Polyline:
    """A path's segments, prepared once for many crossing tests."""

    def __init__(self, points: list[Point]) -> None:
        pts = np.array(points, dtype=float).reshape(-1, 2)
        self.start, self.step = pts[:-1], np.diff(pts, axis=0)
        self.seg_len = np.hypot(self.step[:, 0], self.step[:, 1])
        self.at = np.concatenate(([0.0], np.cumsum(self.seg_len)[:-1]))


def _first_crossing(a: _Polyline, b: _Polyline) -> float | None:
    """Distance along path ``a`` to its first crossing with path ``b`` [m]; None if they do
    not cross."""
    if not len(a.step) or not len(b.step):
        return None
    r, s = a.step, b.step
    cross = r[:, None, 0] * s[None, :, 1] - r[:, None, 1] * s[None, :, 0]
    qp = b.start[None, :, :] - a.start[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[..., 0] * s[None, :, 1] - qp[..., 1] * s[None, :, 0]) / cross
        u = (qp[..., 0] * r[:, None, 1] - qp[..., 1] * r[:, None, 0]) / cross
    eps = 1e-9
    hit = (np.abs(cross) > 1e-12) & (t >= -eps) & (t <= 1 + eps) & (u >= -eps) & (u <= 1 + eps)
    if not hit.any():
        return None
    along = np.where(hit, a.at[:, None] + np.clip(t, 0, 1) * a.seg_len[:, None], np.inf)
    return float(along.min())


def with_clearances(
    net_path: Path, junctions: dict[str, JunctionModel]
) -> dict[str, JunctionModel]:
    """``junctions`` with their movements' internal paths and, for each conflicting pair,
    how far along its path a vehicle must be before it no longer blocks the other."""
    lanes, onward = _internal_lanes(net_path)
    out = {}
    for jid, j in junctions.items():
        offsets, lengths, shapes = [], [], {}
        for link in j.links:
            lane, at, shape = link.via_lane, 0.0, []
            seen = set()
            while lane in lanes and lane not in seen:
                seen.add(lane)
                length, points = lanes[lane]
                offsets.append((lane, link.index, at))
                at += length
                shape += points
                lane = onward.get(lane, "")
            if shape:
                lengths.append((link.index, at))
                shapes[link.index] = _Polyline(shape)
        total = dict(lengths)
        clear = []
        for a, b in sorted(j.foes):
            if a not in shapes or b not in shapes:
                continue
            at = _first_crossing(shapes[a], shapes[b])
            if at is None or at > total[a] - MERGE_END_M:
                continue  # they meet where they end (a merge): clear once a's front is out
            clear.append((a, b, round(at, 2)))
        out[jid] = dataclasses.replace(
            j,
            path_offsets=tuple(offsets),
            path_length_m=tuple(lengths),
            crossing_m=tuple(clear),
        )
    return out
