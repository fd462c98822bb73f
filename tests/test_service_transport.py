"""The service's transport against real servers on 127.0.0.1: TLS with a self-signed
certificate made here (``openssl``), verified by the client, and client certificates when
asked for; the rate limit; private token files. (The Host check, read timeouts and the
connection cap are tested in ``test_service.py``, on its server.)"""

from __future__ import annotations

import shutil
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
from .test_service_areas import threaded_server


def self_signed(folder, name):
    cert, key = folder / f"{name}.pem", folder / f"{name}.key"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
         "-nodes", "-days", "1",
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
