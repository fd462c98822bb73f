"""Where movements cross inside a junction, from the internal lanes of a ``.net.xml``.

Two paths cross where they come closer than ``BODY_CLEARANCE_M`` (two vehicles' half widths
and a margin), not only where their centre lines meet: a vehicle on movement a blocks b from
where a's path enters that zone until its rear has left it, so a long vehicle whose front is
already out of the box may still block, and a vehicle standing at its path's internal stop
(``internal_stop_m``: where SUMO lets a turning vehicle wait inside the box) blocks the paths
that pass its body. Paths that come that close without SUMO's foe matrix saying they conflict
(custom junction shapes) conflict here too. Two movements that merge meet at the end of the
box: there a vehicle blocks until its front is out (the other then follows it). The internal
lanes are read with a light XML pass (sumolib's ``withInternal`` reading changes what a node's
incoming edges are).
"""

from __future__ import annotations

import dataclasses
import gzip
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..model.network import JunctionModel

#: Paths that first meet this close to the end of the box merge there [m].
MERGE_END_M = 1.0
#: Two vehicles on paths closer than this touch [m]: two half widths of a 1.8 m car and
#: 0.2 m to spare (SUMO's default passenger car is 1.8 m wide).
BODY_CLEARANCE_M = 2.0
#: Paths are sampled this finely for the zone where they come that close [m].
_STEP_M = 0.25
Point = tuple[float, float]


def _internal_lanes(
    path: Path,
) -> tuple[dict[str, tuple[float, list[Point], float]], dict[str, str]]:
    """Internal lane -> (length [m], shape, speed limit [m/s]); internal lane -> the internal
    lane it goes on to (a movement split at an internal junction)."""
    lanes: dict[str, tuple[float, list[Point], float]] = {}
    onward: dict[str, str] = {}
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rb") as fh:
        for _, el in ET.iterparse(fh, events=("end",)):
            if el.tag == "lane" and el.get("id", "").startswith(":"):
                shape = [tuple(map(float, p.split(",")[:2])) for p in el.get("shape", "").split()]
                length, speed = float(el.get("length", 0.0)), float(el.get("speed", "inf"))
                lanes[el.get("id", "")] = (length, shape, speed)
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
        self.length = float(self.seg_len.sum())
        self.low, self.high = pts.min(axis=0), pts.max(axis=0)
        n = max(2, int(self.length / _STEP_M) + 1)
        self.s = np.linspace(0.0, self.length, n)
        seg = np.clip(np.searchsorted(self.at, self.s, side="right") - 1, 0, len(self.step) - 1)
        t = (self.s - self.at[seg]) / np.where(self.seg_len[seg] > 0, self.seg_len[seg], 1.0)
        self.samples = self.start[seg] + np.clip(t, 0, 1)[:, None] * self.step[seg]

    def distance_to(self, points: np.ndarray) -> np.ndarray:
        """Each of ``points``' distance to this path [m]."""
        d = points[:, None, :] - self.start[None, :, :]
        seg2 = np.maximum(self.seg_len**2, 1e-12)
        t = np.clip((d * self.step[None, :, :]).sum(axis=2) / seg2, 0.0, 1.0)
        near = self.start[None, :, :] + t[..., None] * self.step[None, :, :]
        return np.hypot(*(points[:, None, :] - near).transpose(2, 0, 1)).min(axis=1)


def _near_zone(a: _Polyline, b: _Polyline) -> tuple[float, float] | None:
    """Where along path ``a`` a vehicle on it touches one on path ``b`` (within
    ``BODY_CLEARANCE_M``): (first, last) distance along ``a`` [m]; None if never."""
    if not len(a.step) or not len(b.step):
        return None
    pad = BODY_CLEARANCE_M
    if (a.low - pad > b.high).any() or (b.low - pad > a.high).any():
        return None
    near = np.flatnonzero(b.distance_to(a.samples) < pad)
    if not len(near):
        return None
    return float(a.s[near[0]]), float(a.s[near[-1]])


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
    """``junctions`` with their movements' internal paths (lanes, lengths, speed limits,
    internal stops) and, for each pair of paths that touch, where along one it starts and
    stops blocking the other; pairs that touch become foes if SUMO's matrix misses them."""
    lanes, onward = _internal_lanes(net_path)
    out = {}
    for jid, j in junctions.items():
        offsets, lengths, speeds, stops, shapes = [], [], [], [], {}
        for link in j.links:
            lane, at, shape, speed, seen = link.via_lane, 0.0, [], math.inf, []
            while lane in lanes and lane not in seen:
                seen.append(lane)
                length, points, limit = lanes[lane]
                offsets.append((lane, link.index, at))
                at += length
                shape += points
                speed = min(speed, limit)
                lane = onward.get(lane, "")
            if shape:
                lengths.append((link.index, at))
                shapes[link.index] = _Polyline(shape)
                if math.isfinite(speed):
                    speeds.append((link.index, speed))
                if len(seen) > 1:  # split at an internal junction: it may wait at its end
                    stops.append((link.index, round(lanes[seen[0]][0], 2)))
        total = dict(lengths)
        by_index = j.links_by_index()
        entries = [
            k.index for k in j.links if k.index in shapes and not k.from_lane.startswith(":")
        ]
        foes = set(j.foes)
        zones: dict[tuple[int, int], tuple[float, float] | None] = {}
        for n, a in enumerate(entries):
            for b in entries[n + 1 :]:
                la, lb = by_index[a], by_index[b]
                if (a, b) in foes or la.from_lane == lb.from_lane or la.to_lane == lb.to_lane:
                    continue
                zones[a, b] = _near_zone(shapes[a], shapes[b])
                if zones[a, b] is not None:
                    foes |= {(a, b), (b, a)}  # they touch: SUMO's matrix missed it
        clear = []
        for a, b in sorted(foes):
            if a not in shapes or b not in shapes:
                continue
            at = _first_crossing(shapes[a], shapes[b])
            zone = zones[a, b] if (a, b) in zones else _near_zone(shapes[a], shapes[b])
            if zone is None or (at is not None and at > total[a] - MERGE_END_M):
                continue  # they meet where they end (a merge): clear once a's front is out
            if at is None and by_index[a].to_lane == by_index[b].to_lane:
                continue  # they converge onto one lane: a merge
            clear.append((a, b, round(zone[0], 2), round(zone[1], 2)))
        out[jid] = dataclasses.replace(
            j,
            foes=frozenset(foes),
            path_offsets=tuple(offsets),
            path_length_m=tuple(lengths),
            crossing_m=tuple((a, b, enter) for a, b, enter, _ in clear),
            crossing_clear_m=tuple((a, b, leave) for a, b, _, leave in clear),
            path_speed_m_s=tuple(speeds),
            internal_stop_m=tuple(stops),
        )
    return out
