"""Reading an observation batch off the event loop, in slices: a batch of thousands of
vehicles is parsed at once (a few ms) and then validated a hundred vehicles at a time, so
that no single step holds the interpreter long while other areas' requests wait."""

from __future__ import annotations

import json
import re

import pydantic_core
from pydantic import TypeAdapter, ValidationError

from .errors import ServiceError
from .schema import ObservationBatch, VehicleObservation
from .settings import MAX_BATCH_CAP

#: Vehicles validated in one step.
SLICE = 100
#: ``"area": "<id>"`` at the top of a body (not inside another string: no backslash before).
_AREA_FIRST = re.compile(rb'^\s*\{\s*"area"\s*:\s*"((?:[^"\\]|\\.){1,512})"')
_VEHICLES = TypeAdapter(list[VehicleObservation])


def _problem(exc: ValidationError, offset: int | None = None) -> ServiceError:
    """The first error (its field as a dotted path) and up to 20 of them."""

    def where(loc: tuple) -> str:
        parts = [str(p) for p in loc]
        if offset is not None:
            parts = ["vehicles", str(int(parts[0]) + offset), *parts[1:]]
        return ".".join(parts) or "body"

    errors = exc.errors()
    messages = [f"{where(e['loc'])}: {e['msg']}" for e in errors[:20]]
    return ServiceError(422, where(errors[0]["loc"]), errors[0]["msg"], "invalid", more=messages)


def area_named(body: bytes) -> str | None:
    """The area a batch names first (``{"area": …``), without reading the rest; None if it
    does not start so (then the whole batch must be read to know). The area's owner check
    goes by it; the area itself then refuses a batch that names another."""
    found = _AREA_FIRST.match(body[:1024])
    if found is None:
        return None
    try:
        return json.loads(b'"' + found.group(1) + b'"')
    except ValueError:
        return None


def parse_batch(body: bytes, max_vehicles: int) -> ObservationBatch:
    """The batch in ``body`` (JSON); ServiceError naming the field if it is not one, and
    413 for more than ``max_vehicles`` vehicles."""
    try:
        data = pydantic_core.from_json(body)
    except ValueError:
        raise ServiceError(422, "body", "not a JSON document") from None
    if not isinstance(data, dict):
        raise ServiceError(422, "body", "must be a JSON object")
    vehicles = data.get("vehicles")
    if isinstance(vehicles, list):
        if len(vehicles) > max_vehicles:
            limit = min(max_vehicles, MAX_BATCH_CAP)
            raise ServiceError(
                413, "vehicles", f"{len(vehicles)} vehicles (limit {limit})", "batch-too-large"
            )
        data = {**data, "vehicles": []}
    try:
        batch = ObservationBatch.model_validate(data)
    except ValidationError as exc:
        raise _problem(exc) from None
    if isinstance(vehicles, list):
        checked: list[VehicleObservation] = []
        for start in range(0, len(vehicles), SLICE):
            try:
                checked += _VEHICLES.validate_python(vehicles[start : start + SLICE])
            except ValidationError as exc:
                raise _problem(exc, start) from None
        batch.vehicles = checked
    return batch
