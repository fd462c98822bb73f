"""The service's front door (ASGI middleware): Host check, bearer token, rate limit, area
ids in the path, body size and read timeout, and request metrics. Every refusal is a problem
document."""

from __future__ import annotations

import asyncio
import hmac
import time

from .errors import problem
from .ids import path_fault
from .metrics import ServiceMetrics
from .settings import ServiceSettings

OPEN_PATHS = ("/healthz",)
#: Host names a loopback-bound service answers for (a DNS-rebinding page names another).
LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "::1", "[::1]"})


def host_name(header: str) -> str:
    """The name part of a Host header (``[::1]:8080`` -> ``::1``)."""
    if header.startswith("["):
        return header[1 : header.find("]")] if "]" in header else header
    return header.rsplit(":", 1)[0] if header.count(":") == 1 else header


class RateLimit:
    """A token bucket per client address: ``rate`` requests/s, bursts of ``rate`` (min 1)."""

    def __init__(self, rate_per_s: float, clock=time.monotonic, max_clients: int = 10_000):
        self.rate, self.burst, self.clock = rate_per_s, max(1.0, rate_per_s), clock
        self.max_clients = max_clients
        self.buckets: dict[str, tuple[float, float]] = {}  # address -> (tokens, when)

    def wait_s(self, address: str) -> float:
        """0 if the request may go (one token taken); else seconds until it may."""
        now = self.clock()
        tokens, when = self.buckets.get(address, (self.burst, now))
        tokens = min(self.burst, tokens + (now - when) * self.rate)
        if len(self.buckets) >= self.max_clients and address not in self.buckets:
            self.buckets.clear()  # bounded: forget every client's history at once
        if tokens >= 1.0:
            self.buckets[address] = (tokens - 1.0, now)
            return 0.0
        self.buckets[address] = (tokens, now)
        return (1.0 - tokens) / self.rate


class Guard:
    """Refuses what must not reach the app; buffers bodies up to the limit."""

    def __init__(
        self,
        app,
        settings: ServiceSettings,
        metrics: ServiceMetrics,
        token: str | None,
        hosts: frozenset[str] | None = None,
    ):
        self.app, self.settings, self.metrics, self.token = app, settings, metrics, token
        #: Host names accepted (None: any, when bound beyond loopback behind a token).
        self.hosts = hosts
        rate = settings.rate_limit_per_s
        self.rate_limit = RateLimit(rate) if rate > 0 else None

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

    def _refusal(self, scope):
        headers = dict(scope.get("headers") or ())
        if self.hosts is not None:
            host = host_name(headers.get(b"host", b"").decode("latin-1"))
            if host not in self.hosts:
                return problem(421, "bad-host", "host", f"{host!r} is not this service's address")
        if self.rate_limit is not None:
            client = scope.get("client") or ("?", 0)
            wait = self.rate_limit.wait_s(str(client[0]))
            if wait > 0:
                retry = {"Retry-After": str(max(1, round(wait + 0.5)))}
                return problem(429, "rate-limited", "client", "too many requests", headers=retry)
        if self.token and scope["path"] not in OPEN_PATHS:
            given = headers.get(b"authorization", b"")
            if not hmac.compare_digest(given, f"Bearer {self.token}".encode()):
                challenge = {"WWW-Authenticate": 'Bearer realm="gameplan-sumo"'}
                return problem(
                    401,
                    "unauthorized",
                    "authorization",
                    "a valid bearer token is required",
                    headers=challenge,
                )
        bad_path = path_fault(scope.get("raw_path") or scope["path"].encode())
        if bad_path is not None:
            return bad_path.response()
        length = headers.get(b"content-length")
        limit = self.settings.max_body_bytes
        if length is not None and (not length.isdigit() or int(length) > limit):
            return problem(413, "body-too-large", "body", f"larger than {limit} bytes")
        return None

    async def _buffered(self, scope, receive):
        """Read the whole body (up to the limit, within the read timeout) and replay it."""
        if scope["method"] not in ("POST", "PUT", "PATCH"):
            return receive, None
        chunks, size, limit = [], 0, self.settings.max_body_bytes
        deadline = time.monotonic() + self.settings.read_timeout_s
        while True:
            try:
                message = await asyncio.wait_for(receive(), max(0.0, deadline - time.monotonic()))
            except asyncio.TimeoutError:
                return receive, problem(
                    408,
                    "read-timeout",
                    "body",
                    f"not received within {self.settings.read_timeout_s} s",
                )
            if message["type"] != "http.request":
                return receive, None
            size += len(message.get("body", b""))
            if size > limit:
                return receive, problem(413, "body-too-large", "body", f"larger than {limit} bytes")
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
