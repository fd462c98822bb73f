"""All areas of one service process: who owns each (the area key issued at creation) and
how long each lives without traffic (its lease). Junction ids are an area's own: two
simulations of one network may each have an area over the same junction ids."""

from __future__ import annotations

import hashlib
import hmac
import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass

from .building import NetworkReader, build_area
from .errors import ServiceError
from .schema import Registration
from .settings import ServiceSettings
from .state import Area
from .workers import AreaProcess


def _digest(key: str) -> bytes:
    return hashlib.sha256(key.encode("utf-8", "surrogatepass")).digest()


@dataclass
class Owned:
    """An area with its owner's key (as a digest), its registration and its lease."""

    area: Area
    registration: Registration
    key_digest: bytes
    #: When the lease ends (``time.monotonic()`` [s]); renewed by traffic.
    expires_s: float


class Areas:
    """Creates, finds, replaces and drops areas within the service's limits."""

    def __init__(
        self,
        settings: ServiceSettings,
        reader: NetworkReader | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.settings, self.reader, self.clock = settings, reader, clock
        self.entries: dict[str, Owned] = {}
        #: Called with the id and junction ids of every area dropped (its metric labels go).
        self.on_drop: Callable[[str, list[str]], None] = lambda _area, _ids: None

    @property
    def areas(self) -> dict[str, Area]:
        return {a: e.area for a, e in self.entries.items()}

    # -- building and registering ------------------------------------------------------

    def build(self, reg: Registration, area_id: str) -> Area | AreaProcess:
        """An area built from ``reg`` (no state changes: safe off the event loop); in a
        worker process of its own with ``area_processes``."""
        if self.settings.area_processes:
            return AreaProcess(
                area_id,
                reg,
                self.settings.model_copy(update={"area_processes": False}),
                self.reader,
            )
        return build_area(reg, area_id, self.settings, self.reader)

    def new_id(self) -> str:
        while True:
            area_id = f"area-{secrets.token_hex(6)}"
            if area_id not in self.entries:
                return area_id

    def add(self, area: Area, reg: Registration, key: str | None = None) -> str:
        """Add a built area (replacing one of the same id when ``key`` is its owner's);
        returns the area's key (a new one unless replacing)."""
        self.sweep()
        if area.id in self.entries:
            if key is None:
                raise ServiceError(409, "area", f"{area.id!r} exists", "area-exists")
            self.check_owner(area.id, key)
        field = "junctions" if reg.junctions is not None else "junction_ids"
        kept = sum(len(e.area.junctions) for a, e in self.entries.items() if a != area.id)
        limit = self.settings.max_junctions
        if kept + len(area.junctions) > limit:
            raise ServiceError(
                422,
                field,
                f"would make {kept + len(area.junctions)} junctions (limit {limit})",
                "limit-exceeded",
            )
        key = key or secrets.token_urlsafe(24)
        self._drop(area.id)
        self.entries[area.id] = Owned(area, reg, _digest(key), self.clock() + self.lease_s)
        return key

    @property
    def lease_s(self) -> float:
        return self.settings.lease_s

    # -- finding, owning, dropping -----------------------------------------------------

    def entry(self, area_id: str) -> Owned:
        self.sweep()
        try:
            return self.entries[area_id]
        except KeyError:
            raise ServiceError(404, "area", f"no area {area_id!r} (create it first)") from None

    def check_owner(self, area_id: str, key: str | None) -> Owned:
        """The area, if ``key`` is its owner's (403 otherwise); renews its lease."""
        entry = self.entry(area_id)
        if key is None or not hmac.compare_digest(_digest(key), entry.key_digest):
            raise ServiceError(403, "x-area-key", f"not the key of area {area_id!r}", "not-owner")
        entry.expires_s = self.clock() + self.lease_s
        return entry

    def touch(self, area: Area) -> None:
        """Renew ``area``'s lease (after a decision that took a while)."""
        entry = self.entries.get(area.id)
        if entry is not None and entry.area is area:
            entry.expires_s = self.clock() + self.lease_s

    def owned(self, area_id: str, key: str | None) -> Area:
        return self.check_owner(area_id, key).area

    def remove(self, area_id: str, key: str | None) -> None:
        self.check_owner(area_id, key)
        self._drop(area_id)

    def _drop(self, area_id: str) -> None:
        entry = self.entries.pop(area_id, None)
        if entry is None:
            return
        entry.area.close()
        self.on_drop(area_id, list(entry.area.junctions))

    def sweep(self) -> list[str]:
        """Drop the areas whose lease ended; their ids."""
        now = self.clock()
        gone = [
            a for a, e in self.entries.items() if e.expires_s <= now and not e.area.turn.locked()
        ]
        for area_id in gone:
            self._drop(area_id)
        return gone

    def junctions(self) -> int:
        return sum(len(e.area.junctions) for e in self.entries.values())

    def tracked_vehicles(self) -> int:
        return sum(len(e.area.vehicles) for e in self.entries.values())

    def failed(self) -> list[str]:
        return sorted(a for a, e in self.entries.items() if e.area.failed)

    def describe(self, area_id: str) -> dict:
        """What ``GET /v1/areas/{id}`` shows (never the key)."""
        e = self.entry(area_id)
        a = e.area
        return {
            "area": a.id,
            "strategy": a.strategy,
            "seed": e.registration.seed,
            "junctions": list(a.junctions),
            "status": "failed" if a.failed else "ok",
            "failure": a.failed,
            "last_time_s": a.last_time_s,
            "tracked_vehicles": len(a.vehicles),
            "lease_left_s": round(max(0.0, e.expires_s - self.clock()), 3),
        }
