"""The decision service against a real server process on 127.0.0.1: the API round trip,
repeated and out-of-order observations, expiry, defections, auth and the bind rule, the Host
check, read timeouts and the connection cap.

``fresh`` creates an area anew (deleting the module's earlier one) and keeps its key in
``KEYS``; ``send`` sends it as ``X-Area-Key`` for the area a body or path names."""

from __future__ import annotations

import http.client
import json
import socket
import subprocess
import sys
import time
from urllib.parse import urlsplit

import pytest

from gameplan_sumo.service.client import ServiceClient
from gameplan_sumo.service.process import service_process
from gameplan_sumo.service.warmup import CROSSING, SPEEDS

#: area id -> its key, for the areas these tests created (one server per test module).
KEYS: dict[str, str] = {}


def registration(area="x", junction=CROSSING, **extra):
    return {
        "area": area,
        "strategy": "fifo",
        "junctions": [junction],
        "lane_speed_m_s": SPEEDS,
        **extra,
    }


def vehicle(vid, lane, pos, speed=8.0, nxt=None):
    return {
        "id": vid,
        "x_m": pos,
        "y_m": 0.0 if lane.startswith("W") else 50.0,
        "speed_m_s": speed,
        "heading_deg": 90.0,
        "lane": lane,
        "lane_pos_m": pos,
        "next_edge": nxt or ("X2S" if lane.startswith("N") else "X2E"),
    }


def call(url, method, path, body=None, raw=None, token=None, key=None):
    """(status, JSON answer or text, headers); ``raw`` bytes are sent as they are."""
    parts = urlsplit(url)
    conn = http.client.HTTPConnection(parts.hostname, parts.port, timeout=10)
    headers = {"Content-Type": "application/json"}
    if token:
        headers["Authorization"] = f"Bearer {token}"
    if key:
        headers["X-Area-Key"] = key
    data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
    conn.request(method, path, body=data, headers=headers)
    response = conn.getresponse()
    text = response.read()
    got = {k.lower(): v for k, v in response.getheaders()}
    conn.close()
    try:
        return response.status, json.loads(text), got
    except ValueError:
        return response.status, text.decode(), got


def send(url, method, path, body=None, raw=None, token=None, key=None):
    """(status, JSON answer); the key of the area named by the body or path, if known."""
    if key is None:
        area = body.get("area") if isinstance(body, dict) else None
        if area is None and path.startswith("/v1/areas/"):
            area = path.split("/")[3]
        key = KEYS.get(area)
    return call(url, method, path, body, raw, token, key)[:2]


def fresh(url, area="x", token=None, **extra):
    """Create ``area`` anew (deleting this module's earlier one); the creation's answer."""
    if area in KEYS:
        send(url, "DELETE", f"/v1/areas/{area}", token=token)
        del KEYS[area]
    status, answer = send(url, "POST", "/v1/areas", registration(area=area, **extra), token=token)
    assert status == 201, answer
    KEYS[area] = answer["key"]
    return answer


@pytest.fixture(scope="module")
def url(tmp_path_factory):
    config = tmp_path_factory.mktemp("svc") / "service.yaml"
    config.write_text(
        "max_body_bytes: 65536\nmax_vehicles_per_batch: 50\nmax_junctions: 3\n"
        "vehicle_expiry_s: 1.0\nrecent_auctions: 5\nread_timeout_s: 1.0\nmax_connections: 8\n"
    )
    with service_process("--config", str(config)) as u:
        yield u


def observe(url, t, vehicles, area="x", **extra):
    return send(
        url, "POST", "/v1/observations", {"area": area, "time_s": t, "vehicles": vehicles, **extra}
    )


def test_round_trip_holds_orders_and_releases(url):
    reg = fresh(url)
    assert reg["junctions"] == ["X"] and reg["incoming_lanes"] == 2
    status, answer = observe(url, 0.0, [vehicle("a", "N2X_0", 70.0), vehicle("b", "W2X_0", 60.0)])
    assert status == 200 and answer["status"] == "applied"
    kinds = [(c["kind"], c["vehicle"]) for c in answer["commands"]]
    assert ("hold", "a") in kinds and ("hold", "b") in kinds
    (auction,) = answer["auctions"]
    first, second = auction["order"]
    assert ("release", first) in kinds and ("release", second) not in kinds
    assert answer["junctions"]["X"] == {
        "auction_id": auction["auction_id"],
        "turn_order": [second],
        "held_agents": [second],
    }
    assert answer["vehicles"][first]["decision"] == "go"
    assert answer["vehicles"][second] == {"junction": "X", "decision": "hold"}
    hold = next(c for c in answer["commands"] if c["kind"] == "hold")
    assert hold["pos_m"] == pytest.approx(99.0)  # 1 m before the stop line
    status, state = send(url, "GET", "/v1/areas/x/junctions/X")
    assert status == 200 and state["holding"] == [second] and len(state["recent_auctions"]) == 1
    status, health = send(url, "GET", "/healthz")
    assert health["tracked_vehicles"] == 2
    status, metrics = send(url, "GET", "/metrics")
    assert 'gameplan_auctions_total{area="x",junction="X"} 1.0' in metrics
    assert 'gameplan_requests_total{route="/v1/observations",status="200"}' in metrics


def test_repeated_batch_gets_the_same_answer_and_a_changed_one_is_refused(url):
    fresh(url)
    batch = [vehicle("a", "N2X_0", 70.0), vehicle("b", "W2X_0", 60.0)]
    _, first = observe(url, 1.0, batch)
    status, again = observe(url, 1.0, batch)
    assert status == 200 and again["status"] == "repeated"
    assert {**again, "status": "applied"} == first
    status, error = observe(url, 1.0, batch[:1])
    assert (status, error["code"], error["field"]) == (409, "time-order", "time_s")


def test_silent_vehicles_expire_and_complete_batches_replace(url):
    fresh(url)
    observe(url, 0.0, [vehicle("a", "N2X_0", 10.0), vehicle("b", "W2X_0", 10.0)])
    _, answer = observe(url, 0.5, [vehicle("a", "N2X_0", 14.0)])
    assert answer["tracked_vehicles"] == 2 and answer["expired"] == []
    _, answer = observe(url, 1.5, [vehicle("a", "N2X_0", 18.0)])
    assert answer["expired"] == ["b"] and answer["tracked_vehicles"] == 1
    _, answer = observe(url, 2.0, [vehicle("c", "W2X_0", 5.0)], left=["a"])
    assert answer["tracked_vehicles"] == 1
    _, answer = observe(url, 2.5, [vehicle("d", "W2X_0", 9.0)], complete=True)
    assert answer["tracked_vehicles"] == 1 and list(answer["vehicles"]) == ["d"]


def test_defection_unblocks_the_order_and_is_logged(url):
    fresh(url)
    _, answer = observe(url, 0.0, [vehicle("a", "N2X_0", 70.0), vehicle("b", "W2X_0", 60.0)])
    (waiting,) = answer["junctions"]["X"]["turn_order"]
    report = {"area": "x", "junction": "X", "vehicle": waiting, "link": 1, "time_s": 0.0}
    status, answer = send(url, "POST", "/v1/defections", report)
    assert status == 200 and answer["state"]["held_agents"] == []
    assert [e["how"] for e in answer["entries"]] == ["defected"]


def test_profile_of_a_vehicle_under_gameplan(url):
    fresh(url, strategy="gameplan")
    for k in range(4):  # "a" enters the control zone (50 m) at the last step: scored then
        observe(url, 0.5 * k, [vehicle("a", "N2X_0", 38.0 + 4 * k), vehicle("b", "W2X_0", 5.0)])
    status, state = send(url, "GET", "/v1/areas/x/junctions/X?vehicle=a")
    assert status == 200 and state["profile"]["vehicle"] == "a"
    assert state["profile"]["observed_s"] == pytest.approx(2.0)
    status, error = send(url, "GET", "/v1/areas/x/junctions/X?vehicle=nobody")
    assert status == 404 and error["field"] == "vehicle"
    status, error = send(url, "GET", "/v1/areas/x/junctions/X?vehicle=b")  # 95 m out: no bid,
    assert status == 404 and error["field"] == "vehicle"  # so never scored (lazy profiles)


def test_areas_are_apart_and_can_be_dropped(url):
    fresh(url)
    fresh(url, area="other")  # the same junction ids, in an area of its own
    observe(url, 0.0, [vehicle("a", "N2X_0", 70.0)])
    assert send(url, "GET", "/v1/areas/other/junctions/X")[1]["vehicles"] == []
    assert send(url, "GET", "/v1/areas/x/junctions/X")[1]["vehicles"] == ["a"]
    status, _ = send(url, "DELETE", "/v1/areas/x")
    assert status == 200
    del KEYS["x"]
    status, error = send(url, "GET", "/v1/areas/x/junctions/X")
    assert status == 404 and error["field"] == "area"
    status, error = send(url, "GET", "/v1/areas/other/junctions/Y")
    assert status == 404 and error["field"] == "junction_id"
    send(url, "DELETE", "/v1/areas/other")
    del KEYS["other"]


def test_token_is_required_when_configured(tmp_path):
    token = "s3cret-token-0123456789"
    (tmp_path / "token").write_text(token + "\n")
    (tmp_path / "token").chmod(0o600)
    with service_process("--token-file", str(tmp_path / "token")) as u:
        status, error, headers = call(u, "POST", "/v1/areas", registration())
        assert status == 401 and error["field"] == "authorization"
        assert headers["www-authenticate"].startswith("Bearer")
        assert send(u, "GET", "/healthz")[0] == 200
        assert send(u, "POST", "/v1/areas", registration(), token=token)[0] == 201
        assert send(u, "GET", "/metrics", token="wrong" * 4)[0] == 401


def test_binding_beyond_loopback_needs_a_token():
    cmd = [sys.executable, "-m", "gameplan_sumo.cli", "serve", "--host", "0.0.0.0", "--port", "9"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "token-file" in proc.stderr


def test_a_foreign_host_header_is_refused_on_loopback(url):
    port = int(url.rsplit(":", 1)[1])
    for host, status in (("evil.example", 421), (f"127.0.0.1:{port}", 200), ("localhost", 200)):
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            s.sendall(
                f"GET /healthz HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n".encode()
            )
            assert s.recv(64).split()[1] == str(status).encode(), host


def test_slow_headers_and_bodies_are_cut_off(url):  # read_timeout_s 1 s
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


def test_connections_beyond_the_cap_get_503(url):  # max_connections 8
    port = int(url.rsplit(":", 1)[1])
    idle = [socket.create_connection(("127.0.0.1", port), timeout=5) for _ in range(8)]
    try:
        time.sleep(0.2)
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            s.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            answer = b""
            while chunk := s.recv(4096):  # the server closes the connection after it
                answer += chunk
        head, _, body = answer.partition(b"\r\n\r\n")
        lines = head.decode().lower().splitlines()
        assert lines[0].split()[1] == "503"
        assert {"content-type: application/problem+json", "retry-after: 1"} <= set(lines)
        assert json.loads(body)["code"] == "crowded"
    finally:
        for s in idle:
            s.close()
    time.sleep(0.2)
    client = ServiceClient(url)
    assert client.request("GET", "/healthz")["status"] == "ok"
    client.close()


def test_a_foreign_client_cannot_post_to_replace_or_delete_an_area(url):
    owner = fresh(url, area="owned")
    before = send(url, "GET", "/v1/areas/owned")[1]
    attempts = [
        ("POST", "/v1/observations", {"area": "owned", "time_s": 1.0, "vehicles": []}),
        ("PUT", "/v1/areas/owned", registration(area=None)),
        ("POST", "/v1/areas/owned/reset", None),
        ("DELETE", "/v1/areas/owned", None),
    ]
    for method, path, body in attempts:
        for foreign in ("", "a-stolen-guess-0123456789"):
            status, error, _ = call(url, method, path, body, key=foreign or None)
            assert (status, error["code"]) == (403, "not-owner"), (method, path)
    assert send(url, "GET", "/v1/areas/owned")[1]["last_time_s"] == before["last_time_s"]
    assert call(url, "DELETE", "/v1/areas/owned", key=owner["key"])[0] == 200
    del KEYS["owned"]
