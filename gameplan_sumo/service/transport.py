"""Transport settings of ``serve``: uvicorn's HTTP protocol with a header read timeout (a
client that opens a connection and sends headers slowly is cut off) and a connection cap
answered with a problem document, and the TLS options (certificate, key, optional
client-certificate check)."""

from __future__ import annotations

import ssl
from dataclasses import dataclass
from pathlib import Path

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

from ..model.errors import ScenarioError
from .errors import problem


def crowded(cap: int):
    """The answer to a request beyond the connection cap (an ASGI app): 503 ``crowded``
    with ``Retry-After``, closing the connection."""
    return problem(
        503,
        "crowded",
        "connection",
        f"this service serves at most {cap} connections at once",
        headers={"Retry-After": "1", "Connection": "close"},
    )


class TimedHttpProtocol(HttpToolsProtocol):
    """uvicorn's httptools protocol, closing a connection whose request headers have not
    all arrived ``header_timeout_s`` after the connection opened or the request began, and
    answering requests with ``crowded`` while ``max_connections`` connections (or requests
    in flight) are open, as uvicorn's ``limit_concurrency`` counts them."""

    header_timeout_s = 10.0
    max_connections: int | None = None

    def connection_made(self, transport) -> None:  # type: ignore[override]
        self._header_timer = None
        super().connection_made(transport)
        self._service = self.app
        self._arm()

    def _arm(self) -> None:
        if self._header_timer is None:
            self._header_timer = self.loop.call_later(self.header_timeout_s, self._too_slow)

    def _disarm(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
            self._header_timer = None

    def _too_slow(self) -> None:
        self._header_timer = None
        if not self.transport.is_closing():
            self.transport.close()

    def on_message_begin(self) -> None:
        super().on_message_begin()
        self._arm()

    def on_headers_complete(self) -> None:
        self._disarm()
        cap = self.max_connections
        if cap is not None:
            full = len(self.connections) >= cap or len(self.tasks) >= cap
            self.app = crowded(cap) if full else self._service
        super().on_headers_complete()

    def connection_lost(self, exc) -> None:
        self._disarm()
        super().connection_lost(exc)


def timed_protocol(
    header_timeout_s: float, max_connections: int | None = None
) -> type[TimedHttpProtocol]:
    settings = {"header_timeout_s": header_timeout_s, "max_connections": max_connections}
    return type("TimedHttp", (TimedHttpProtocol,), settings)


@dataclass(frozen=True)
class TlsFiles:
    """PEM files: the server's certificate and key; ``client_ca``: clients must present a
    certificate signed by it."""

    cert: Path
    key: Path
    client_ca: Path | None = None

    def check(self) -> None:
        """Raise ScenarioError naming the option if a file is missing or not PEM."""
        for option, path in (("tls-cert", self.cert), ("tls-key", self.key)):
            if not Path(path).is_file():
                raise ScenarioError(f"{option}: {path} is not a file")
        try:
            ssl.create_default_context(ssl.Purpose.CLIENT_AUTH).load_cert_chain(self.cert, self.key)
        except (ssl.SSLError, OSError) as exc:
            raise ScenarioError(
                f"tls-cert: cannot use {self.cert} with {self.key}: {exc}"
            ) from None
        if self.client_ca is not None:
            try:
                ssl.create_default_context(cafile=str(self.client_ca))
            except (ssl.SSLError, OSError) as exc:
                raise ScenarioError(f"tls-client-ca: cannot use {self.client_ca}: {exc}") from None

    def uvicorn_options(self) -> dict:
        out: dict = {"ssl_certfile": str(self.cert), "ssl_keyfile": str(self.key)}
        if self.client_ca is not None:
            out |= {"ssl_ca_certs": str(self.client_ca), "ssl_cert_reqs": ssl.CERT_REQUIRED}
        return out
