"""The service's OpenAPI document: FastAPI's, with every error an endpoint can answer
documented as ``application/problem+json`` (the ``Problem`` schema) instead of FastAPI's
validation-error shape, and this server's own cost limits as the bounds of the fields they
limit (a schema-valid request is then one the server takes)."""

from __future__ import annotations

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from pydantic import BaseModel

from .errors import CODES, PROBLEM_JSON
from .schema import Problem
from .settings import ServiceSettings

#: Answered by the front door to any request (Host check, rate limit, connection cap,
#: a failure of the service itself).
COMMON = (421, 429, 500, 503)
#: Answered to any request that needs the bearer token.
AUTHED = (401,)
#: Answered to any request with a body.
WITH_BODY = (408, 413, 422)
#: Further errors per (method, path).
SPECIFIC: dict[tuple[str, str], tuple[int, ...]] = {
    ("post", "/v1/areas"): (403, 409),
    ("get", "/v1/areas/{area_id}"): (404, 422),
    ("put", "/v1/areas/{area_id}"): (403, 404, 409),
    ("post", "/v1/areas/{area_id}/reset"): (403, 404, 409, 422),
    ("delete", "/v1/areas/{area_id}"): (403, 404, 422),
    ("post", "/v1/observations"): (403, 404, 409),
    ("post", "/v1/defections"): (403, 404, 409),
    ("get", "/v1/areas/{area_id}/junctions/{junction_id}"): (404, 422),
}
WHY = {
    401: "No valid bearer token (see WWW-Authenticate)",
    403: "Not the area's owner (X-Area-Key), or a file outside net_dirs",
    404: "No such area, junction or vehicle",
    408: "The body did not arrive within read_timeout_s",
    409: "Conflict: the id is taken, time did not advance, or the area failed",
    413: "Body or batch above the service's limits",
    421: "The Host header names no address of this service",
    422: "Invalid field, or a cost limit exceeded (the field is named); also an area id in"
    " the path that is none (empty, holding an encoded '/', '.' or '..'; field `area_id`)",
    429: "Rate limit (see Retry-After)",
    500: "The service failed (nothing of the failure's text is shown; see its log)",
    503: "A decision past its deadline (busy), or too many connections (crowded); see Retry-After",
}


#: Models of request bodies read by the handler itself (``request_body``), for components.
BODIES: dict[str, type[BaseModel]] = {}


def request_body(model: type[BaseModel]) -> dict:
    """``openapi_extra`` for a handler that reads its own body: it is a ``model``."""
    BODIES[model.__name__] = model
    ref = {"$ref": f"#/components/schemas/{model.__name__}"}
    return {"requestBody": {"required": True, "content": {"application/json": {"schema": ref}}}}


def _problem(status: int) -> dict:
    return {
        "description": WHY[status],
        "content": {PROBLEM_JSON: {"schema": {"$ref": "#/components/schemas/Problem"}}},
    }


def _limits(schemas: dict, settings: ServiceSettings) -> None:
    """State ``settings``' per-request cost limits as the bounds of the fields they limit."""
    radius = schemas["BehaviorSettings"]["properties"]["radius_m"]
    radius["maximum"] = min(radius["maximum"], settings.max_radius_m)
    vehicles = schemas["ObservationBatch"]["properties"]["vehicles"]
    vehicles["maxItems"] = min(vehicles["maxItems"], settings.max_vehicles_per_batch)


def document(app: FastAPI, bearer_required: bool, settings: ServiceSettings) -> dict:
    """The OpenAPI document (built once); ``bearer_required``: the server has a token (else
    no operation asks for one)."""
    if app.openapi_schema:
        return app.openapi_schema
    doc = get_openapi(
        title=app.title, version=app.version, description=app.description, routes=app.routes
    )
    schemas = doc.setdefault("components", {}).setdefault("schemas", {})
    template = "#/components/schemas/{model}"
    for name, model in {"Problem": Problem, **BODIES}.items():
        schema = model.model_json_schema(ref_template=template)
        schemas.update(schema.pop("$defs", {}))
        schemas[name] = schema
    schemas["Problem"]["description"] += " Codes: " + ", ".join(sorted(CODES)) + "."
    for name in ("HTTPValidationError", "ValidationError"):
        schemas.pop(name, None)
    _limits(schemas, settings)
    for path, operations in doc["paths"].items():
        for method, op in operations.items():
            codes = set(COMMON) | set(SPECIFIC.get((method, path), ()))
            if not bearer_required:
                op["security"] = [s for s in op.get("security", []) if "HTTPBearer" not in s]
            elif path != "/healthz":
                codes |= set(AUTHED)
            if "requestBody" in op:
                codes |= set(WITH_BODY)
            if op.get("parameters"):
                codes.add(422)
            responses = op["responses"]
            for status in sorted(codes):
                responses[str(status)] = _problem(status)
    app.openapi_schema = doc
    return doc
