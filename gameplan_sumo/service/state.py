"""The service's state: areas (junctions controlled together) and what each has seen.

An :class:`Area` keeps, in memory and bounded, the last state of every vehicle reported
(forgotten after ``vehicle_expiry_s`` of silence, when listed as ``left``, or when a
``complete`` batch leaves it out), the controller built for it, the last answer (a repeated
batch gets it again) and its recent auctions. Every check runs before anything changes;
a restart loses the state, which the next observations rebuild (profiles start afresh).
"""

from __future__ import annotations

import asyncio
import hashlib
import logging
import math
import time
from collections import deque

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..behavior import ProfileScores
from ..behavior.cmetric import neighbour_pairs
from ..control.bidding import ProfileBids
from ..control.events import TurnOrderControl
from ..model.commands import HoldAtStopLine, Release
from ..model.network import JunctionModel, internal_lane_junction
from ..model.snapshot import Snapshot
from .errors import ServiceError
from .parsing import parse_batch
from .schema import DefectionReport, ObservationBatch
from .settings import ServiceSettings
from .wire import command_to_json, event_to_json

#: A vehicle's last observation: (x, y, speed, heading, lane, lane_pos, next_edge,
#: after_next_edge, length).
Row = tuple[float, float, float, float, str, float, str, str, float]

log = logging.getLogger("gameplan_sumo.service")


class RecordingProfile:
    """Wraps a behaviour profile: scores only the vehicles the bidder asks for (``rows``)
    and keeps each tracked vehicle's latest score (for ``GET /v1/areas/{area}/junctions/{id}``)."""

    def __init__(self, inner) -> None:
        self.inner, self.name = inner, inner.name
        #: vehicle -> (time scored [s], zeta, observed [s], indicators); tracked ones only.
        self.latest: dict[str, tuple[float, float, float, dict[str, float]]] = {}

    def update(self, snapshot: Snapshot, rows=None) -> ProfileScores:
        scores = self.inner.update(snapshot, rows)
        names = list(scores.indicators)
        columns = [scores.indicators[k].tolist() for k in names]
        for i, (vid, zeta, seen) in enumerate(
            zip(scores.ids, scores.zeta.tolist(), scores.observed_s.tolist(), strict=True)
        ):
            self.latest[vid] = (
                scores.time_s,
                zeta,
                seen,
                {k: c[i] for k, c in zip(names, columns, strict=True)},
            )
        if len(self.latest) > len(snapshot.ids):
            present = set(snapshot.ids)
            self.latest = {v: s for v, s in self.latest.items() if v in present}
        return scores


def largest_group(x: np.ndarray, y: np.ndarray, radius_m: float) -> int:
    """Size of the largest group of points chained by distances <= ``radius_m``."""
    pairs = neighbour_pairs(x, y, radius_m)
    if len(pairs) == 0:
        return min(1, len(x))
    n = len(x)
    adj = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(adj, directed=False)
    return int(np.bincount(labels).max())


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


class Area:
    """One controller over some junctions, fed from observation batches."""

    def __init__(
        self,
        area_id: str,
        strategy: str,
        controller: TurnOrderControl,
        junctions: dict[str, JunctionModel],
        settings: ServiceSettings,
        radius_m: float = 0.0,
    ) -> None:
        self.id, self.strategy, self.controller = area_id, strategy, controller
        #: The profile's neighbour radius [m] (bounds the closeness step's groups).
        self.radius_m = radius_m
        self.junctions = junctions
        self.settings = settings
        self.profile: RecordingProfile | None = None
        bidder = getattr(controller, "bidder", None)
        if isinstance(bidder, ProfileBids):
            self.profile = bidder.profile = RecordingProfile(bidder.profile)
        #: vehicle -> (time last reported [s], its last observation)
        self.vehicles: dict[str, tuple[float, Row]] = {}
        self.last_time_s: float | None = None
        self._last: tuple[str, dict] | None = None  # (digest of the batch, answer)
        #: vehicle -> junction, for vehicles under a hold not yet released
        self.holding: dict[str, str] = {}
        self.recent = {j: deque(maxlen=settings.recent_auctions) for j in junctions}
        self.lane_junction = {lane: j.id for j in junctions.values() for lane in j.incoming_lanes}
        #: Why the controller stopped (``controller-error at t=…``); None while it works.
        self.failed: str | None = None
        #: Held while a job runs on the area (decisions run on worker threads).
        self.turn = asyncio.Lock()

    # -- observations ------------------------------------------------------------------

    def _check_time(self, time_s: float, digest: str | None) -> dict | None:
        """The earlier answer for a repeated batch; raise for one out of time order."""
        self._check_working()
        last = self.last_time_s
        if last is None or time_s > last:
            return None
        if time_s == last and digest is not None and self._last and self._last[0] == digest:
            return {**self._last[1], "status": "repeated"}
        what = "a different batch at the same time as" if time_s == last else "earlier than"
        raise ServiceError(
            409,
            "time_s",
            f"{time_s} is {what} the last observation ({last}) of area {self.id!r}",
            code="time-order",
        )

    def _check_working(self) -> None:
        if self.failed:
            raise ServiceError(
                409, "area", f"{self.id!r} {self.failed}; its owner may reset it", "area-failed"
            )

    def _next_table(self, batch: ObservationBatch) -> tuple[dict, list[str]]:
        """The vehicle table after ``batch`` (batch order first) and the expired ids."""
        t, table, seen = batch.time_s, {}, set()
        for k, v in enumerate(batch.vehicles):
            if v.id in seen:
                raise ServiceError(422, f"vehicles.{k}.id", f"{v.id!r} appears twice")
            seen.add(v.id)
            row = (
                v.x_m,
                v.y_m,
                v.speed_m_s,
                v.heading_deg,
                v.lane,
                v.lane_pos_m,
                v.next_edge,
                v.after_next_edge,
                v.length_m,
            )
            table[v.id] = (t, row)
        expired: list[str] = []
        if not batch.complete:
            left = set(batch.left)
            horizon = t - self.settings.vehicle_expiry_s
            for vid, entry in self.vehicles.items():
                if vid in table or vid in left:
                    continue
                if entry[0] < horizon:
                    expired.append(vid)
                else:
                    table[vid] = entry
        limit = self.settings.max_tracked_per_area
        if len(table) > limit:
            raise ServiceError(
                422,
                "vehicles",
                f"area {self.id!r} would track {len(table)} vehicles (limit {limit})",
                "limit-exceeded",
            )
        return table, expired

    @staticmethod
    def _snapshot(time_s: float, table: dict[str, tuple[float, Row]]) -> Snapshot:
        ids = tuple(table)
        rows = [entry[1] for entry in table.values()]
        if not rows:
            return Snapshot.empty(time_s)
        x, y, speed, heading, lane, pos, nxt, after, length = zip(*rows, strict=True)
        arr = np.array
        return Snapshot(
            time_s,
            ids,
            arr(x),
            arr(y),
            arr(speed),
            arr(heading),
            lane,
            arr(pos),
            nxt,
            after,
            arr(length, dtype=float),
        )

    def observe_body(self, body: bytes, max_vehicles: int) -> tuple[dict, int]:
        """:meth:`observe` a batch given as JSON bytes (a repeat is the same bytes again);
        the answer and how many vehicle states the batch held."""
        batch = parse_batch(body, max_vehicles)
        if batch.area != self.id:
            raise ServiceError(422, "area", f"{batch.area!r}: this batch went to {self.id!r}")
        digest = hashlib.blake2b(body, digest_size=16).hexdigest()
        return self.observe(batch, digest), len(batch.vehicles)

    def observe(self, batch: ObservationBatch, digest: str) -> dict:
        """Feed one batch to the controller; the answer (see ``ObservationAnswer``)."""
        repeated = self._check_time(batch.time_s, digest)
        if repeated is not None:
            return repeated
        table, expired = self._next_table(batch)
        snap = self._snapshot(batch.time_s, table)
        self._check_groups(snap)
        try:
            return self._decide(batch, digest, table, expired, snap)
        except Exception:  # the controller's state is now unknown: refuse to go on
            raise self._fail(batch.time_s) from None

    def _fail(self, time_s: float) -> ServiceError:
        """Mark the area failed (its controller raised), log why; the caller's error (500,
        nothing of the exception's text)."""
        self.failed = f"failed at t={time_s}"
        log.exception("area %r: the controller failed at t=%s", self.id, time_s)
        return ServiceError(
            500, "area", f"the controller failed at t={time_s}; the area is marked failed"
        )

    def _decide(
        self, batch: ObservationBatch, digest: str, table: dict, expired: list[str], snap: Snapshot
    ) -> dict:
        """Decide on ``snap`` (the batch checked) and apply it; the answer."""
        started = time.perf_counter()
        commands = self.controller.decide(snap)
        decide_ms = (time.perf_counter() - started) * 1e3
        self.vehicles, self.last_time_s = table, batch.time_s
        for cmd in commands:
            if isinstance(cmd, HoldAtStopLine):
                lane = f"{cmd.edge}_{cmd.lane_index}"
                self.holding[cmd.vehicle] = self.lane_junction.get(lane, "")
            elif isinstance(cmd, Release):
                self.holding.pop(cmd.vehicle, None)
        for vid in [v for v in self.holding if v not in table]:
            del self.holding[vid]
        events = self._take_events()
        answer = {
            "area": self.id,
            "time_s": batch.time_s,
            "status": "applied",
            "junctions": {j: self.junction_decision(j) for j in self.junctions},
            "vehicles": self._vehicle_decisions(snap),
            "commands": [command_to_json(c) for c in commands],
            **events,
            "expired": expired,
            "tracked_vehicles": len(table),
            "decide_ms": round(decide_ms, 4),
        }
        self._last = (digest, answer)
        return answer

    def _check_groups(self, snap: Snapshot) -> None:
        """Refuse a batch whose vehicles form a group (within ``radius_m`` of each other,
        chained) larger than ``max_component_vehicles``: its profile step would be slow."""
        limit = self.settings.max_component_vehicles
        if self.profile is None or len(snap.ids) <= limit:
            return
        largest = largest_group(snap.x_m, snap.y_m, self.radius_m)
        if largest > limit:
            raise ServiceError(
                422,
                "vehicles",
                f"{largest} vehicles within {self.radius_m} m of each other, chained "
                f"(max_component_vehicles {limit})",
                "limit-exceeded",
            )

    def _take_events(self) -> dict[str, list[dict]]:
        """The controller's new events, as JSON; its lists are emptied (bounded memory)."""
        ev = self.controller.events
        out = {
            "auctions": [event_to_json(a) for a in ev.auctions],
            "releases": [event_to_json(r) for r in ev.releases],
            "entries": [event_to_json(e) for e in ev.entries],
        }
        for auction in out["auctions"]:
            self.recent[auction["junction"]].append(auction)
        ev.auctions.clear()
        ev.releases.clear()
        ev.entries.clear()
        return out

    def junction_of_lane(self, lane: str) -> str | None:
        jid = self.lane_junction.get(lane)
        if jid is None and lane.startswith(":"):
            inner = internal_lane_junction(lane)
            jid = inner if inner in self.junctions else None
        return jid

    def _vehicle_decisions(self, snap: Snapshot) -> dict[str, dict]:
        out = {}
        for vid, lane in zip(snap.ids, snap.lane, strict=True):
            jid = self.junction_of_lane(lane)
            if jid is not None:
                out[vid] = {"junction": jid, "decision": "hold" if vid in self.holding else "go"}
        return out

    def junction_decision(self, jid: str) -> dict:
        c = self.controller
        return {
            "auction_id": c.auction_of(jid),
            "turn_order": list(c.turn_order(jid)),
            "held_agents": list(c.held_agents(jid)),
        }

    # -- defections and queries --------------------------------------------------------

    def defect(self, report: DefectionReport) -> dict:
        self._check_working()
        if report.junction not in self.junctions:
            raise ServiceError(404, "junction", f"{report.junction!r} is not in area {self.id!r}")
        if report.vehicle not in self.vehicles:
            raise ServiceError(404, "vehicle", f"{report.vehicle!r} is not tracked")
        if self.last_time_s is None or report.time_s < self.last_time_s:
            raise ServiceError(
                409, "time_s", f"before the last observation ({self.last_time_s})", "time-order"
            )
        try:
            self.controller.note_defection(
                report.vehicle, report.junction, report.link, report.time_s
            )
            self.holding.pop(report.vehicle, None)
            entries = self._take_events()["entries"]
        except Exception:  # as in a decision: the controller's state is unknown
            raise self._fail(report.time_s) from None
        return {
            "junction": report.junction,
            "state": self.junction_decision(report.junction),
            "entries": entries,
        }

    def profile_of(self, vehicle: str) -> dict | None:
        """The vehicle's latest behaviour score (None: no profile, or never scored: only
        vehicles whose bid a decision needed are scored)."""
        latest = self.profile.latest.get(vehicle) if self.profile else None
        if latest is None:
            return None
        time_s, zeta, seen, indicators = latest
        return {
            "vehicle": vehicle,
            "time_s": time_s,
            "zeta": _finite(zeta),
            "observed_s": _finite(seen),
            "indicators": {k: _finite(v) for k, v in indicators.items()},
        }

    def close(self) -> None:
        """Nothing to release (an area in a worker process ends its process)."""

    def read_junction(self, jid: str, vehicle: str | None = None) -> dict:
        """``GET /v1/areas/{id}/junctions/{jid}[?vehicle=]``."""
        if jid not in self.junctions:
            raise ServiceError(404, "junction_id", f"no junction {jid!r} in {self.id!r}")
        state = self.junction_state(jid)
        if vehicle is not None:
            state["profile"] = self.profile_of(vehicle)
            if state["profile"] is None:
                raise ServiceError(404, "vehicle", f"no profile score for {vehicle!r}")
        return state

    def junction_state(self, jid: str) -> dict:
        model = self.junctions[jid]
        here = [v for v, (_, row) in self.vehicles.items() if self.junction_of_lane(row[4]) == jid]
        return {
            "id": jid,
            "area": self.id,
            "strategy": self.strategy,
            "node_type": model.node_type,
            "incoming_lanes": list(model.incoming_lanes),
            "last_time_s": self.last_time_s,
            **self.junction_decision(jid),
            "vehicles": here,
            "holding": sorted(v for v in here if self.holding.get(v) == jid),
            "recent_auctions": list(self.recent[jid]),
        }
