"""The service's transport against real servers on 127.0.0.1: TLS with a self-signed
certificate made here (``openssl``), verified by the client, and client certificates when
asked for; the Host check on loopback; header and body read timeouts; the connection cap;
the rate limit; private token files."""

from __future__ import annotations

import shutil
import socket
import subprocess
import time

import pytest

from gameplan_sumo.model.errors import ScenarioError
from gameplan_sumo.service.app import create_app
from gameplan_sumo.service.client import ServiceClient, ServiceUnreachable
from gameplan_sumo.service.process import ServiceProcess
from gameplan_sumo.service.server import read_token
from gameplan_sumo.service.settings import ServiceSettings

from .test_service import registration
from .test_service import url as url  # noqa: F401 - the module's server, as a fixture
from .test_service_areas import threaded_server


def self_signed(folder, name):
    cert, key = folder / f"{name}.pem", folder / f"{name}.key"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
         "-keyout", str(key), "-out", str(cert), "-subj", "/CN=127.0.0.1",
         "-addext", "subjectAltName=IP:127.0.0.1"],
        check=True, capture_output=True,
    )  # fmt: skip
    return str(cert), str(key)


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command")
def test_tls_round_trip_verified_both_ways(tmp_path):
    server_cert, server_key = self_signed(tmp_path, "server")
    client_cert, client_key = self_signed(tmp_path, "client")
    service = ServiceProcess(
        "--tls-cert", server_cert, "--tls-key", server_key, "--tls-client-ca", client_cert,
        https=True, ca_file=server_cert,
    )  # fmt: skip
    url = service.start(client_cert=(client_cert, client_key))
    try:
        assert url.startswith("https://")
        client = ServiceClient(url, ca_file=server_cert, client_cert=(client_cert, client_key))
        answer = client.post("/v1/areas", registration(area="tls"))
        assert client.request("GET", "/v1/areas/tls")["junctions"] == ["X"]
        assert client.request("DELETE", "/v1/areas/tls", key=answer["key"])["removed"]
        client.close()
        unverified = ServiceClient(url, client_cert=(client_cert, client_key))  # system CAs
        with pytest.raises(ServiceUnreachable, match="CERTIFICATE_VERIFY_FAILED"):
            unverified.request("GET", "/healthz")
        anonymous = ServiceClient(url, ca_file=server_cert)  # no client certificate
        with pytest.raises(ServiceUnreachable):
            anonymous.request("GET", "/healthz")
    finally:
        service.stop()


def test_a_foreign_host_header_is_refused_on_loopback(url):  # noqa: F811
    port = int(url.rsplit(":", 1)[1])
    for host, status in (("evil.example", 421), (f"127.0.0.1:{port}", 200), ("localhost", 200)):
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            s.sendall(
                f"GET /healthz HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n".encode()
            )
            assert s.recv(64).split()[1] == str(status).encode(), host


def test_slow_headers_and_bodies_are_cut_off(url):  # noqa: F811 - read_timeout_s 1 s
    port = int(url.rsplit(":", 1)[1])
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        started = time.monotonic()
        s.sendall(b"POST /v1/areas HTTP/1.1\r\nHost: 127.0.0.1\r\n")  # never finished
        assert s.recv(1024) == b"" and time.monotonic() - started < 5  # closed
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(
            b"POST /v1/areas HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json"
            b'\r\nContent-Length: 100\r\n\r\n{"area": '
        )
        assert s.recv(64).split()[1] == b"408"


def test_connections_beyond_the_cap_get_503(url):  # noqa: F811 - max_connections 8
    port = int(url.rsplit(":", 1)[1])
    idle = [socket.create_connection(("127.0.0.1", port), timeout=5) for _ in range(8)]
    try:
        time.sleep(0.2)
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
            assert s.recv(64).split()[1] == b"503"
    finally:
        for s in idle:
            s.close()
    time.sleep(0.2)
    client = ServiceClient(url)
    assert client.request("GET", "/healthz")["status"] == "ok"
    client.close()


def test_the_rate_limit_answers_429_with_retry_after():
    app = create_app(ServiceSettings(rate_limit_per_s=5.0))
    with threaded_server(app) as url:
        client = ServiceClient(url)
        statuses = [client.call("GET", "/healthz")[0] for _ in range(12)]
        assert statuses[:5] == [200] * 5 and statuses.count(429) >= 5
        status, problem, headers = client.call("GET", "/v1/areas")
        assert status == 429 and problem["code"] == "rate-limited"
        assert int(headers["retry-after"]) >= 1
        time.sleep(1.2)
        assert client.call("GET", "/healthz")[0] == 200
        client.close()


def test_token_files_must_be_private(tmp_path):
    path = tmp_path / "token"
    path.write_text("s3cret-token-0123456789\n")
    path.chmod(0o644)
    with pytest.raises(ScenarioError, match="chmod 600"):
        read_token(path)
    path.chmod(0o600)
    assert read_token(path) == "s3cret-token-0123456789"
