"""The decision service's HTTP API (FastAPI): register junctions, post observations, read
state, health and metrics. Handlers run on the event loop one at a time, so each request
sees and leaves a consistent state; every bad input is a 4xx naming its field."""

from __future__ import annotations

import hashlib
import hmac
import time

from fastapi import FastAPI, Query
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from prometheus_client import CONTENT_TYPE_LATEST
from starlette.exceptions import HTTPException

from .. import __version__
from .building import NetworkReader
from .errors import ServiceError
from .metrics import ServiceMetrics
from .registry import Areas
from .schema import (
    DefectionAnswer,
    DefectionReport,
    ErrorAnswer,
    ObservationAnswer,
    ObservationBatch,
    Registration,
    RegistrationAnswer,
)
from .settings import ServiceSettings

ERRORS = {code: {"model": ErrorAnswer} for code in (401, 403, 404, 409, 413, 422)}
OPEN_PATHS = ("/healthz",)


def _error(status: int, field: str, message: str, more: list[str] | None = None) -> JSONResponse:
    body = {"field": field, "error": f"{field}: {message}", "errors": more or []}
    return JSONResponse(body, status_code=status)


class Guard:
    """ASGI middleware: bearer token, body size limit, and request metrics."""

    def __init__(self, app, settings: ServiceSettings, metrics: ServiceMetrics, token: str | None):
        self.app, self.settings, self.metrics, self.token = app, settings, metrics, token

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        started, status = time.perf_counter(), [500]

        async def send_status(message):
            if message["type"] == "http.response.start":
                status[0] = message["status"]
            await send(message)

        try:
            refusal = self._refusal(scope)
            if refusal is None:
                receive, refusal = await self._buffered(scope, receive)
            if refusal is not None:
                await refusal(scope, receive, send_status)
            else:
                await self.app(scope, receive, send_status)
        finally:
            route = scope.get("route")
            path = getattr(route, "path", "unmatched")
            self.metrics.record(path, status[0], time.perf_counter() - started)

    def _refusal(self, scope) -> JSONResponse | None:
        headers = dict(scope.get("headers") or ())
        if self.token and scope["path"] not in OPEN_PATHS:
            given = headers.get(b"authorization", b"").decode("latin-1")
            if not hmac.compare_digest(given.encode(), f"Bearer {self.token}".encode()):
                return _error(401, "authorization", "a valid bearer token is required")
        length = headers.get(b"content-length")
        if length is not None and (
            not length.isdigit() or int(length) > self.settings.max_body_bytes
        ):
            return _error(413, "body", f"larger than {self.settings.max_body_bytes} bytes")
        return None

    async def _buffered(self, scope, receive):
        """Read the whole body (up to the limit) and replay it to the app."""
        if scope["method"] not in ("POST", "PUT", "PATCH"):
            return receive, None
        chunks, size, limit = [], 0, self.settings.max_body_bytes
        while True:
            message = await receive()
            if message["type"] != "http.request":
                return receive, None
            size += len(message.get("body", b""))
            if size > limit:
                return receive, _error(413, "body", f"larger than {limit} bytes")
            chunks.append(message.get("body", b""))
            if not message.get("more_body"):
                break
        body, sent = b"".join(chunks), [False]

        async def replay():
            if sent[0]:
                return await receive()
            sent[0] = True
            return {"type": "http.request", "body": body, "more_body": False}

        return replay, None


def _field(loc: tuple) -> str:
    parts = [str(p) for p in loc]
    if parts and parts[0] in ("body", "query", "path"):
        parts = parts[1:] if len(parts) > 1 and not parts[1].isdigit() else parts[:1]
    return ".".join(parts) or "body"


def create_app(
    settings: ServiceSettings | None = None,
    reader: NetworkReader | None = None,
    token: str | None = None,
) -> FastAPI:
    """The service app; ``reader`` reads ``.net.xml`` files (None: explicit models only)."""
    settings = settings or ServiceSettings()
    areas = Areas(settings, reader)
    metrics = ServiceMetrics(areas.tracked_vehicles, lambda: len(areas.owner))
    app = FastAPI(
        title="gameplan-sumo decision service",
        version=__version__,
        description="GamePlan junction auctions over observed vehicles (see the README).",
    )
    app.state.areas, app.state.metrics = areas, metrics
    app.add_middleware(Guard, settings=settings, metrics=metrics, token=token)

    @app.exception_handler(ServiceError)
    async def _service_error(_request, exc: ServiceError):
        return _error(exc.status, exc.field, exc.message)

    @app.exception_handler(RequestValidationError)
    async def _invalid(_request, exc: RequestValidationError):
        errors = list(exc.errors())
        messages = [f"{_field(e['loc'])}: {e['msg']}" for e in errors[:20]]
        first = errors[0] if errors else {"loc": ("body",), "msg": "invalid"}
        return _error(422, _field(first["loc"]), first["msg"], messages)

    @app.exception_handler(HTTPException)
    async def _http(_request, exc: HTTPException):
        return _error(exc.status_code, "path", str(exc.detail))

    @app.exception_handler(Exception)
    async def _crash(_request, exc: Exception):
        return _error(500, "server", f"{type(exc).__name__}: {exc}")

    @app.get("/healthz")
    async def healthz() -> dict:
        """Liveness: always answers (no token needed)."""
        return {
            "status": "ok",
            "version": __version__,
            "areas": len(areas.areas),
            "junctions": len(areas.owner),
            "tracked_vehicles": areas.tracked_vehicles(),
        }

    @app.get("/metrics", response_class=Response)
    async def prometheus() -> Response:
        """Prometheus text format."""
        return Response(metrics.text(), media_type=CONTENT_TYPE_LATEST)

    @app.post(
        "/v1/junctions", status_code=201, responses={201: {"model": RegistrationAnswer}, **ERRORS}
    )
    async def register(registration: Registration) -> JSONResponse:
        """Register an area: junctions from a ``.net.xml`` or an explicit model."""
        return JSONResponse(areas.register(registration), status_code=201)

    @app.get("/v1/junctions/{junction_id}", responses=ERRORS)
    async def junction(
        junction_id: str, vehicle: str | None = Query(None, max_length=128)
    ) -> JSONResponse:
        """A junction's state, recent auctions and (``?vehicle=``) a vehicle's profile."""
        area = areas.of_junction(junction_id)
        state = area.junction_state(junction_id)
        if vehicle is not None:
            state["profile"] = area.profile_of(vehicle)
            if state["profile"] is None:
                raise ServiceError(404, "vehicle", f"no profile score for {vehicle!r}")
        return JSONResponse(state)

    @app.delete("/v1/areas/{area_id}", responses=ERRORS)
    async def remove_area(area_id: str) -> dict:
        """Drop an area and its state (its junctions can be registered again)."""
        areas.remove(area_id)
        return {"area": area_id, "removed": True}

    @app.post("/v1/observations", responses={200: {"model": ObservationAnswer}, **ERRORS})
    async def observe(batch: ObservationBatch) -> JSONResponse:
        """One timestamped batch of vehicle states -> turn orders, hold/go, commands."""
        limit = settings.max_vehicles_per_batch
        if len(batch.vehicles) > limit:
            raise ServiceError(413, "vehicles", f"{len(batch.vehicles)} vehicles (limit {limit})")
        area = areas.area(batch.area)
        digest = hashlib.blake2b(batch.model_dump_json().encode(), digest_size=16).hexdigest()
        answer = area.observe(batch, digest)
        if answer["status"] == "applied":
            metrics.observations.inc(len(batch.vehicles))
            for a in answer["auctions"]:
                metrics.auctions.labels(a["junction"]).inc()
        return JSONResponse(answer)

    @app.post("/v1/defections", responses={200: {"model": DefectionAnswer}, **ERRORS})
    async def defection(report: DefectionReport) -> JSONResponse:
        """A vehicle went out of turn: it blocks conflicting movements until it has left."""
        return JSONResponse(areas.area(report.area).defect(report))

    return app
