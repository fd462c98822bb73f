"""The client's transport: JSON over one persistent HTTP or HTTPS connection to the decision
service. Standard library only (``http.client``, ``ssl``). Every failure is a
:class:`ServiceCallError` with one clear line; :class:`ServiceUnreachable` when no answer
came at all (refused, reset, timed out, cut off mid-answer)."""

from __future__ import annotations

import http.client
import json
import os
import ssl
from urllib.parse import urlsplit

#: Environment variable holding the bearer token for a service started with --token-file.
TOKEN_ENV = "GAMEPLAN_SUMO_SERVICE_TOKEN"
#: Environment variable naming a CA bundle (PEM) to verify an ``https://`` service with
#: (default: the system's trusted CAs).
CA_ENV = "GAMEPLAN_SUMO_SERVICE_CA"
#: A kept-alive connection the server had closed: sent once more on a fresh connection.
_STALE = (http.client.RemoteDisconnected, BrokenPipeError, ConnectionResetError)


class ServiceCallError(RuntimeError):
    """The service refused a request (``status``, stable ``code``) or could not be reached."""

    def __init__(self, message: str, status: int | None = None, code: str | None = None):
        super().__init__(message)
        self.status, self.code = status, code


class ServiceUnreachable(ServiceCallError):
    """No answer: connection refused, reset, timed out, or an answer cut off."""


class ServiceClient:
    """One keep-alive connection to the service at ``url`` (``http://`` or ``https://``;
    HTTPS verifies the server's certificate against ``ca_file``, ``$GAMEPLAN_SUMO_SERVICE_CA``
    or the system's CAs; ``client_cert``: (cert, key) PEM files to present)."""

    def __init__(
        self,
        url: str,
        token: str | None = None,
        timeout_s: float = 30.0,
        ca_file: str | None = None,
        client_cert: tuple[str, str] | None = None,
    ) -> None:
        parts = urlsplit(url)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValueError(f"decision service URL must be http(s)://HOST:PORT, got {url!r}")
        self.url = url
        self.host, self.port = parts.hostname, parts.port
        self.prefix = parts.path.rstrip("/")
        self.timeout_s = timeout_s
        self.tls: ssl.SSLContext | None = None
        if parts.scheme == "https":
            self.tls = ssl.create_default_context(cafile=ca_file or os.environ.get(CA_ENV))
            if client_cert is not None:
                self.tls.load_cert_chain(*client_cert)
        token = token if token is not None else os.environ.get(TOKEN_ENV)
        self.headers = {"Content-Type": "application/json"}
        if token:
            self.headers["Authorization"] = f"Bearer {token}"
        self._conn: http.client.HTTPConnection | None = None

    def _connection(self) -> http.client.HTTPConnection:
        if self._conn is None:
            if self.tls is not None:
                self._conn = http.client.HTTPSConnection(
                    self.host, self.port, timeout=self.timeout_s, context=self.tls
                )
            else:
                self._conn = http.client.HTTPConnection(
                    self.host, self.port, timeout=self.timeout_s
                )
        return self._conn

    def call(
        self, method: str, path: str, body: dict | None = None, key: str | None = None
    ) -> tuple[int, dict, dict[str, str]]:
        """(status, decoded JSON, headers); ServiceUnreachable if no whole answer came."""
        data = json.dumps(body).encode() if body is not None else None
        return self.call_raw(method, path, data, key)

    def call_raw(
        self, method: str, path: str, data: bytes | None, key: str | None = None
    ) -> tuple[int, dict, dict[str, str]]:
        """:meth:`call` with the body already encoded."""
        headers = {**self.headers, "X-Area-Key": key} if key else self.headers
        for attempt in (0, 1):
            conn = self._connection()
            try:
                conn.request(method, self.prefix + path, body=data, headers=headers)
                response = conn.getresponse()
                raw = response.read()
                break
            except _STALE as exc:
                self.close()
                if attempt:
                    raise self._unreachable(method, path, exc) from None
            except (OSError, http.client.HTTPException) as exc:
                self.close()
                raise self._unreachable(method, path, exc) from None
        try:
            decoded = json.loads(raw) if raw else {}
        except ValueError:
            decoded = {"detail": raw[:200].decode(errors="replace")}
        return response.status, decoded, {k.lower(): v for k, v in response.getheaders()}

    def _unreachable(self, method: str, path: str, exc: BaseException) -> ServiceUnreachable:
        why = str(exc) or type(exc).__name__
        return ServiceUnreachable(f"decision service {self.url}: {method} {path}: {why}")

    def request(
        self, method: str, path: str, body: dict | None = None, key: str | None = None
    ) -> dict:
        """The decoded answer; ServiceCallError (one line, with the status and code) if the
        service refused."""
        status, answer, _ = self.call(method, path, body, key)
        if status >= 300:
            raise refusal(self.url, method, path, status, answer)
        return answer

    def post(self, path: str, body: dict, key: str | None = None) -> dict:
        return self.request("POST", path, body, key)

    def close(self) -> None:
        if self._conn is not None:
            self._conn.close()
            self._conn = None


def refusal(url: str, method: str, path: str, status: int, answer: dict) -> ServiceCallError:
    code = answer.get("code") if isinstance(answer, dict) else None
    detail = answer.get("detail", answer) if isinstance(answer, dict) else answer
    return ServiceCallError(
        f"decision service {url}: {method} {path}: {status} {code or ''} {detail}".replace(
            "  ", " "
        ),
        status,
        code,
    )
