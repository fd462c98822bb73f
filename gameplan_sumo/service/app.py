"""The decision service's HTTP API (FastAPI): areas as a resource (created, read, listed,
replaced, reset and deleted by their owner), observations and defections, junction state,
health and metrics. Decisions run on worker threads (``decisions``), one at a time per
area, so each request sees and leaves a consistent area; every refusal is a problem
document naming its field (``errors``)."""

from __future__ import annotations

import asyncio
import contextlib
import logging
from urllib.parse import quote

from fastapi import APIRouter, FastAPI, Path, Query, Request, Security
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from fastapi.security import APIKeyHeader, HTTPBearer
from prometheus_client import CONTENT_TYPE_LATEST
from starlette.exceptions import HTTPException
from starlette.routing import Match

from .. import __version__
from .building import NetworkReader
from .decisions import Decisions
from .errors import ServiceError, problem
from .guard import Guard
from .ids import AREA_ID_MAX, AREA_ID_PATTERN, Id
from .metrics import ServiceMetrics
from .openapi import document, request_body
from .parsing import area_named, json_fault, parse_batch
from .registry import Areas
from .schema import (
    AreaList,
    AreaState,
    DefectionAnswer,
    DefectionReport,
    ObservationAnswer,
    ObservationBatch,
    Registration,
    RegistrationAnswer,
)
from .settings import ServiceSettings

log = logging.getLogger("gameplan_sumo.service")
bearer = HTTPBearer(
    auto_error=False,
    description="The token of `serve --token-file` (needed by every path but /healthz).",
)
area_key = APIKeyHeader(
    name="X-Area-Key",
    auto_error=False,
    description="The key returned when the area was created: only its owner may change it.",
)
#: Observation bodies whose area is not named first are read on the event loop up to this
#: size (tens of vehicles, well under a millisecond); larger ones on a reader thread [bytes].
INLINE_BODY_BYTES = 16 * 1024
AreaPath = Path(
    description="The area's id (no '/', not '.' or '..').",
    min_length=1,
    max_length=AREA_ID_MAX,
    pattern=AREA_ID_PATTERN,
)
VehicleQuery = Query(None, description="Add this vehicle's latest behaviour score.")


def _field(loc: tuple) -> str:
    parts = [str(p) for p in loc]
    if parts and parts[0] in ("body", "query", "path", "header"):
        parts = parts[1:] if len(parts) > 1 and not parts[1].isdigit() else parts[:1]
    return ".".join(parts) or "body"


def create_app(
    settings: ServiceSettings | None = None,
    reader: NetworkReader | None = None,
    token: str | None = None,
    hosts: frozenset[str] | None = None,
) -> FastAPI:
    """The service app; ``reader`` reads ``.net.xml`` files (None: explicit models only);
    ``hosts``: the Host names it answers for (None: any)."""
    settings = settings or ServiceSettings()
    areas = Areas(settings, reader)
    metrics = ServiceMetrics(areas.tracked_vehicles, areas.junctions, lambda: len(areas.failed()))
    areas.on_drop = metrics.forget_area
    decisions = Decisions(settings.decision_workers, settings.decision_deadline_s)

    @contextlib.asynccontextmanager
    async def lifespan(_app):
        yield
        decisions.close()

    app = FastAPI(
        title="gameplan-sumo decision service",
        version=__version__,
        description="GamePlan junction auctions over observed vehicles (docs/service.md).",
        lifespan=lifespan,
        redirect_slashes=False,  # no answer names another resource than the one asked
    )
    app.state.areas, app.state.metrics, app.state.decisions = areas, metrics, decisions
    app.add_middleware(Guard, settings=settings, metrics=metrics, token=token, hosts=hosts)
    app.openapi = lambda: document(app, token is not None, settings)  # type: ignore[method-assign]

    @app.exception_handler(ServiceError)
    async def _service_error(_request, exc: ServiceError):
        return exc.response()

    @app.exception_handler(RequestValidationError)
    async def _invalid(request, exc: RequestValidationError):
        errors = list(exc.errors())
        if any(e["type"] in ("json_invalid", "string_unicode") for e in errors):
            fault = json_fault(await request.body())  # say what is wrong, and where
            if fault is not None:
                return fault.response()
        messages = [f"{_field(e['loc'])}: {e['msg']}" for e in errors[:20]]
        first = errors[0] if errors else {"loc": ("body",), "msg": "invalid"}
        return problem(422, "invalid", _field(first["loc"]), first["msg"], messages)

    @app.exception_handler(HTTPException)
    async def _http(request, exc: HTTPException):
        if exc.status_code == 400:  # FastAPI's "error parsing the body" (not UTF-8, …)
            fault = json_fault(await request.body())
            return (fault or ServiceError(422, "body", "not a JSON document")).response()
        code = {405: "method-not-allowed", 404: "not-found"}.get(exc.status_code, "invalid")
        headers = exc.headers
        if exc.status_code == 405:  # every method of the path (Starlette names one route's)
            methods = set()
            for route in (*app.router.routes, *v1.routes):
                if hasattr(route, "path") and route.matches(request.scope)[0] is not Match.NONE:
                    methods |= getattr(route, "methods", None) or set()
            headers = {"Allow": ", ".join(sorted(methods - {"HEAD"}))}
        return problem(exc.status_code, code, "path", str(exc.detail), headers=headers)

    @app.exception_handler(Exception)
    async def _crash(request, exc: Exception):
        log.error("%s %s failed", request.method, request.url.path, exc_info=exc)
        return problem(500, "internal", "server", "the service failed (see its log)")

    @app.get("/healthz")
    async def healthz() -> dict:
        """Liveness (no token needed): ``degraded`` while an area is marked failed."""
        failed = areas.failed()
        return {
            "status": "degraded" if failed else "ok",
            "version": __version__,
            "areas": len(areas.entries),
            "failed_areas": failed,
            "junctions": areas.junctions(),
            "tracked_vehicles": areas.tracked_vehicles(),
        }

    v1 = APIRouter(dependencies=[Security(bearer)])

    @v1.get("/metrics", response_class=Response)
    async def prometheus() -> Response:
        """Prometheus text format."""
        return Response(metrics.text(), media_type=CONTENT_TYPE_LATEST)

    async def build(reg: Registration, area_id: str):
        loop = asyncio.get_running_loop()
        return await loop.run_in_executor(decisions.pool, areas.build, reg, area_id)

    def created(area, reg: Registration, key: str | None, status: int) -> JSONResponse:
        """Add the built ``area`` (closing it if refused) and answer with its key."""
        try:
            key = areas.add(area, reg, key)
        except BaseException:
            area.close()  # an area in a worker process: end the worker
            raise
        body = {
            "area": area.id,
            "key": key,
            "lease_s": settings.lease_s,
            "strategy": reg.strategy,
            "seed": reg.seed,
            "junctions": list(area.junctions),
            "incoming_lanes": sum(len(j.incoming_lanes) for j in area.junctions.values()),
        }
        headers = {"Location": f"/v1/areas/{quote(area.id, safe='')}"}
        return JSONResponse(body, status_code=status, headers=headers)

    @v1.post("/v1/areas", status_code=201, responses={201: {"model": RegistrationAnswer}})
    async def create_area(registration: Registration) -> JSONResponse:
        """Create an area: junctions from a ``.net.xml`` or an explicit model. Its id is
        ``area`` (refused with 409 if taken) or issued by the server; the answer's ``key``
        makes its holder the area's owner."""
        area_id = registration.area or areas.new_id()
        if area_id in areas.entries:
            raise ServiceError(409, "area", f"{area_id!r} exists", "area-exists")
        area = await build(registration, area_id)
        return created(area, registration, None, 201)

    @v1.get("/v1/areas", responses={200: {"model": AreaList}})
    async def list_areas() -> dict:
        """Every live area (ids, junctions, status, lease)."""
        areas.sweep()
        return {"areas": [areas.describe(a) for a in sorted(areas.entries)]}

    @v1.get("/v1/areas/{area_id}", responses={200: {"model": AreaState}})
    async def get_area(area_id: str = AreaPath) -> dict:
        """One area: junctions, ``status`` (``ok``/``failed``), clock, lease left."""
        return areas.describe(area_id)

    @v1.put("/v1/areas/{area_id}", responses={200: {"model": RegistrationAnswer}})
    async def replace_area(
        registration: Registration, area_id: str = AreaPath, key: str | None = Security(area_key)
    ) -> JSONResponse:
        """Replace the owner's area with a new registration (its state is dropped)."""
        if registration.area not in (None, area_id):
            raise ServiceError(422, "area", f"must be {area_id!r} or left out (the path's id)")
        areas.check_owner(area_id, key)
        area = await build(registration, area_id)
        return created(area, registration, key, 200)

    @v1.post("/v1/areas/{area_id}/reset", responses={200: {"model": RegistrationAnswer}})
    async def reset_area(
        area_id: str = AreaPath, key: str | None = Security(area_key)
    ) -> JSONResponse:
        """Rebuild the owner's area from its registration (after a failure, or to start over)."""
        registration = areas.check_owner(area_id, key).registration
        area = await build(registration, area_id)
        return created(area, registration, key, 200)

    @v1.delete("/v1/areas/{area_id}")
    async def remove_area(area_id: str = AreaPath, key: str | None = Security(area_key)) -> dict:
        """Drop the owner's area and its state (its junctions can be registered again)."""
        areas.remove(area_id, key)
        return {"area": area_id, "removed": True}

    @v1.get("/v1/areas/{area_id}/junctions/{junction_id:path}")  # ids may hold a '/'
    async def junction(
        area_id: str = AreaPath,
        junction_id: str = Path(description="A junction of the area.", max_length=128),
        vehicle: Id | None = VehicleQuery,
    ) -> JSONResponse:
        """A junction's state, recent auctions and (``?vehicle=``) a vehicle's profile."""
        area = areas.entry(area_id).area
        return JSONResponse(
            await decisions.read(area, lambda: area.read_junction(junction_id, vehicle))
        )

    @v1.post(
        "/v1/observations",
        responses={200: {"model": ObservationAnswer}},
        openapi_extra=request_body(ObservationBatch),
    )
    async def observe(request: Request, key: str | None = Security(area_key)) -> JSONResponse:
        """One timestamped batch of vehicle states -> turn orders, hold/go, commands."""
        body = await request.body()
        limit = settings.max_vehicles_per_batch
        area_id = area_named(body)
        if area_id is None:  # not where expected: read it all (big ones off the loop)
            loop = asyncio.get_running_loop()
            if len(body) <= INLINE_BODY_BYTES:
                area_id = parse_batch(body, limit).area
            else:
                area_id = (
                    await loop.run_in_executor(decisions.readers, parse_batch, body, limit)
                ).area
        area = areas.owned(area_id, key)
        answer, received = await decisions.run(area, lambda: area.observe_body(body, limit))
        areas.touch(area)
        live = areas.entries.get(area.id)
        if answer["status"] == "applied" and live is not None and live.area is area:
            metrics.observations.inc(received)
            for a in answer["auctions"]:
                metrics.auctions.labels(area.id, a["junction"]).inc()
        return JSONResponse(answer)

    @v1.post("/v1/defections", responses={200: {"model": DefectionAnswer}})
    async def defection(
        report: DefectionReport, key: str | None = Security(area_key)
    ) -> JSONResponse:
        """A vehicle went out of turn: it blocks conflicting movements until it has left."""
        area = areas.owned(report.area, key)
        return JSONResponse(await decisions.run(area, lambda: area.defect(report)))

    app.include_router(v1)
    return app
