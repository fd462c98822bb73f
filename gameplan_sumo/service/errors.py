"""The service's one error, and how every error reaches a caller: an RFC 9457 problem
document (``application/problem+json``) with a stable ``code``, the ``field`` (or resource)
at fault, and a ``detail`` written by the service, never an exception's text."""

from __future__ import annotations

from starlette.responses import JSONResponse

PROBLEM_JSON = "application/problem+json"
#: Where the codes are documented (the ``type`` of every problem is this plus ``#code``).
PROBLEM_BASE = "https://gameplan-sumo.invalid/problems"

#: Stable error codes -> their title. A client branches on ``code``, never on ``detail``.
CODES: dict[str, str] = {
    "invalid": "A field is missing, malformed or out of range",
    "limit-exceeded": "The request would exceed one of the service's cost limits",
    "body-too-large": "The request body is larger than max_body_bytes",
    "batch-too-large": "The batch has more vehicles than max_vehicles_per_batch",
    "unauthorized": "A valid bearer token is required",
    "not-owner": "Only the area's owner (its area key) may do this",
    "forbidden": "The server may not read that file",
    "not-found": "No such resource",
    "area-exists": "An area of that id exists",
    "time-order": "The batch is not later than the area's last one",
    "area-failed": "The area's controller failed; its owner may reset it",
    "method-not-allowed": "The resource does not accept that method",
    "bad-host": "The Host header names no address this service answers for",
    "rate-limited": "Too many requests; retry later",
    "read-timeout": "The request did not arrive within read_timeout_s",
    "busy": "The decision did not finish within its deadline; retry later",
    "crowded": "More connections than max_connections are open; retry later",
    "internal": "The service failed (see its log)",
}
_DEFAULT_CODE = {
    401: "unauthorized",
    403: "forbidden",
    404: "not-found",
    405: "method-not-allowed",
    409: "area-exists",
    413: "body-too-large",
    422: "invalid",
    429: "rate-limited",
    503: "busy",
    500: "internal",
}


class ServiceError(Exception):
    """Bad input, a conflict or a refusal; raised before any state changes."""

    def __init__(
        self,
        status: int,
        field: str,
        message: str,
        code: str | None = None,
        headers: dict[str, str] | None = None,
        more: list[str] | None = None,
    ) -> None:
        super().__init__(f"{field}: {message}")
        self.more = more or []
        self.status, self.field, self.message = status, field, message
        self.code = code or _DEFAULT_CODE.get(status, "invalid")
        if self.code not in CODES:  # pragma: no cover - a new code needs a title
            raise ValueError(f"unknown error code {self.code!r}")
        self.headers = headers or {}

    def response(self) -> JSONResponse:
        return problem(
            self.status, self.code, self.field, self.message, self.more, headers=self.headers
        )


def problem(
    status: int,
    code: str,
    field: str,
    detail: str,
    errors: list[str] | None = None,
    headers: dict[str, str] | None = None,
) -> JSONResponse:
    """An RFC 9457 problem document; ``field`` and ``errors`` are extension members."""
    body = {
        "type": f"{PROBLEM_BASE}#{code}",
        "title": CODES[code],
        "status": status,
        "code": code,
        "field": field,
        "detail": f"{field}: {detail}",
        "errors": errors or [],
    }
    return JSONResponse(body, status_code=status, headers=headers, media_type=PROBLEM_JSON)
