"""Reading an observation batch off the event loop, in slices: a batch of thousands of
vehicles is parsed at once (a few ms) and then validated a hundred vehicles at a time, so
that no single step holds the interpreter long while other areas' requests wait."""

from __future__ import annotations

import json
import re

import pydantic_core
from pydantic import TypeAdapter, ValidationError

from .errors import ServiceError
from .ids import SURROGATE, area_id_fault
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


def _shown(text: str) -> str:
    """``text`` quoted, its surrogates as JSON escapes (``\\ud800``: a raw one could not be
    sent back as UTF-8)."""
    text = text if len(text) <= 60 else text[:60] + "..."
    return '"' + "".join(f"\\u{ord(c):04x}" if SURROGATE.match(c) else c for c in text) + '"'


def _surrogate(data: object) -> tuple[str, str] | None:
    """(dotted path, what) of the first string or key in ``data`` holding an unpaired
    surrogate (JSON's ``\\ud800`` escapes decode to one; a pair decodes to one character)."""
    stack: list[tuple[str, object]] = [("", data)]
    while stack:
        path, item = stack.pop()
        if isinstance(item, str) and SURROGATE.search(item):
            return path or "body", f"the string {_shown(item)}"
        if isinstance(item, dict):
            for key in item:
                if SURROGATE.search(key):
                    return path or "body", f"the object key {_shown(key)}"
            children = [(f"{path}.{k}" if path else k, v) for k, v in item.items()]
        elif isinstance(item, list):
            children = [(f"{path}.{k}" if path else str(k), v) for k, v in enumerate(item)]
        else:
            continue
        stack += reversed(children)
    return None


def json_fault(body: bytes) -> ServiceError | None:
    """422 saying why ``body`` is no JSON document (None if it is one): not UTF-8 (the byte
    and its offset), not JSON (what and where), or a key or string with an unpaired UTF-16
    surrogate (its field), which JSON may escape but which is no Unicode text."""
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        byte = body[exc.start]
        return ServiceError(
            422, "body", f"not valid UTF-8: byte 0x{byte:02x} at offset {exc.start}"
        )
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        where = f"line {exc.lineno} column {exc.colno}"
        return ServiceError(422, "body", f"not a JSON document: {exc.msg} at {where}")
    except RecursionError:
        return ServiceError(422, "body", "nested too deeply")
    found = _surrogate(data)
    if found is not None:
        field, what = found
        return ServiceError(
            422, field, f"{what} holds an unpaired UTF-16 surrogate (not Unicode text)"
        )
    try:
        pydantic_core.from_json(body)
    except ValueError as exc:
        return ServiceError(422, "body", f"not a JSON document: {exc}")
    return None


def area_named(body: bytes) -> str | None:
    """The area a batch names first (``{"area": …``), without reading the rest; None if it
    does not start so (then the whole batch must be read to know). The area's owner check
    goes by it; the area itself then refuses a batch that names another."""
    found = _AREA_FIRST.match(body[:1024])
    if found is None:
        return None
    try:
        name = json.loads(b'"' + found.group(1) + b'"')
    except ValueError:
        return None
    return name if area_id_fault(name) is None else None  # else read it all: 422 naming it


def parse_batch(body: bytes, max_vehicles: int) -> ObservationBatch:
    """The batch in ``body`` (JSON); ServiceError naming the field if it is not one, and
    413 for more than ``max_vehicles`` vehicles."""
    try:
        data = pydantic_core.from_json(body)
    except ValueError:
        raise json_fault(body) or ServiceError(422, "body", "not a JSON document") from None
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
