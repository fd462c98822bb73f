"""The decision service's limits and options (``gameplan-sumo serve --config FILE``)."""

from __future__ import annotations

import json
from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..model.errors import ScenarioError

#: Hard caps of the schema (a config file may lower the limits, never raise them past these).
MAX_BATCH_CAP = 10_000
MAX_JUNCTIONS_CAP = 4_096


class ServiceSettings(BaseModel):
    """Limits of one service process; every one is documented in the README."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)

    #: Largest request body [bytes]; larger ones get 413.
    max_body_bytes: int = Field(2 * 1024 * 1024, ge=1024, le=64 * 1024 * 1024)
    #: Most vehicles in one observation batch.
    max_vehicles_per_batch: int = Field(2_000, ge=1, le=MAX_BATCH_CAP)
    #: Most vehicles tracked by one area (reported and not yet expired).
    max_tracked_per_area: int = Field(5_000, ge=1, le=100_000)
    #: Most junctions registered in this service, over all areas.
    max_junctions: int = Field(256, ge=1, le=MAX_JUNCTIONS_CAP)
    #: A vehicle that has not been reported for this long is forgotten [s].
    vehicle_expiry_s: float = Field(5.0, gt=0, le=3600)
    #: Auctions kept per junction for ``GET /v1/areas/{area}/junctions/{id}``.
    recent_auctions: int = Field(20, ge=0, le=1000)
    #: Folders from which ``net_file`` registrations may read (empty: the server's cwd).
    net_dirs: tuple[str, ...] = ()
    #: An area nobody has used (observations, defections, its owner's calls) for this long
    #: is dropped [s]; each such call renews the lease.
    lease_s: float = Field(600.0, gt=0, le=7 * 86_400)
    #: A decision not done in this time is answered 503 with ``Retry-After`` [s]; it still
    #: finishes and is kept (the same batch again then gets its answer).
    decision_deadline_s: float = Field(2.0, gt=0, le=600)
    #: Each area's controller in a worker process of its own: a heavy area then never
    #: holds up the others (costs a process, ~135 MB and 2 s to start, per area).
    area_processes: bool = False
    #: Threads that run decisions (one area's decisions never run in parallel).
    decision_workers: int = Field(2, ge=1, le=64)
    #: Largest behaviour-profile neighbour radius a registration may ask for [m].
    max_radius_m: float = Field(100.0, gt=0, le=1000)
    #: Most vehicles one batch may put within ``radius_m`` of each other, chained (the
    #: largest group the profile's closeness step must solve at once).
    max_component_vehicles: int = Field(1_000, ge=1, le=MAX_BATCH_CAP)
    #: Requests per second per client address (0: no limit); 429 with ``Retry-After`` past it.
    rate_limit_per_s: float = Field(0.0, ge=0, le=1e6)
    #: Open connections at most (uvicorn ``limit_concurrency``: 503 beyond it).
    max_connections: int = Field(256, ge=1, le=100_000)
    #: A request's headers and body must arrive within this time [s] (else 408, closed).
    read_timeout_s: float = Field(10.0, gt=0, le=600)


def load_settings(path: Path | None) -> ServiceSettings:
    """Read a YAML or JSON settings file (None: the defaults); bad content is a ScenarioError."""
    if path is None:
        return ServiceSettings()
    try:
        text = Path(path).read_text(encoding="utf-8")
        data = json.loads(text) if str(path).endswith(".json") else yaml.safe_load(text)
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise ScenarioError(f"config: cannot read {path}: {exc}") from None
    if isinstance(data, dict) and isinstance(data.get("net_dirs"), list):
        data["net_dirs"] = tuple(data["net_dirs"])
    try:
        return ServiceSettings.model_validate(data or {})
    except ValidationError as exc:
        first = exc.errors()[0]
        field = ".".join(str(p) for p in first["loc"]) or "config"
        raise ScenarioError(f"config: {field}: {first['msg']} ({path})") from None
