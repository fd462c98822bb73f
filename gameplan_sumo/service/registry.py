"""All areas of one service process, and which area owns each junction (ids are unique
across the service, so one roadside client can never steer another's junction)."""

from __future__ import annotations

from .building import NetworkReader, build_controller, network_of
from .errors import ServiceError
from .schema import Registration
from .settings import ServiceSettings
from .state import Area


class Areas:
    """Registers, finds and drops areas within the service's limits."""

    def __init__(self, settings: ServiceSettings, reader: NetworkReader | None = None) -> None:
        self.settings = settings
        self.reader = reader
        self.areas: dict[str, Area] = {}
        self.owner: dict[str, str] = {}  # junction id -> area id

    def register(self, reg: Registration) -> dict:
        """Build and add an area; nothing changes unless every check passes."""
        network, profile_context = network_of(reg, self.reader, self.settings.net_dirs)
        ids = list(network.junctions)
        area_id = reg.area or ids[0]
        if area_id in self.areas and not reg.replace:
            raise ServiceError(409, "area", f"{area_id!r} exists (set replace: true to reset it)")
        field = "junctions" if reg.junctions is not None else "junction_ids"
        for k, jid in enumerate(ids):
            holder = self.owner.get(jid)
            if holder is not None and holder != area_id:
                raise ServiceError(409, f"{field}.{k}", f"junction {jid!r} is in area {holder!r}")
        kept = sum(1 for a in self.owner.values() if a != area_id)
        if kept + len(ids) > self.settings.max_junctions:
            raise ServiceError(
                422,
                field,
                f"would make {kept + len(ids)} junctions (limit {self.settings.max_junctions})",
            )
        controller = build_controller(reg, network, profile_context)
        self.remove(area_id, missing_ok=True)
        self.areas[area_id] = Area(
            area_id, reg.strategy, controller, network.junctions, self.settings
        )
        self.owner.update(dict.fromkeys(ids, area_id))
        return {
            "area": area_id,
            "strategy": reg.strategy,
            "seed": reg.seed,
            "junctions": ids,
            "incoming_lanes": sum(len(j.incoming_lanes) for j in network.junctions.values()),
        }

    def remove(self, area_id: str, missing_ok: bool = False) -> None:
        if area_id not in self.areas:
            if missing_ok:
                return
            raise ServiceError(404, "area", f"no area {area_id!r}")
        del self.areas[area_id]
        self.owner = {j: a for j, a in self.owner.items() if a != area_id}

    def area(self, area_id: str) -> Area:
        try:
            return self.areas[area_id]
        except KeyError:
            raise ServiceError(404, "area", f"no area {area_id!r} (register it first)") from None

    def of_junction(self, jid: str) -> Area:
        try:
            return self.areas[self.owner[jid]]
        except KeyError:
            raise ServiceError(404, "junction_id", f"no junction {jid!r} is registered") from None

    def tracked_vehicles(self) -> int:
        return sum(len(a.vehicles) for a in self.areas.values())
