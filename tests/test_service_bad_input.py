"""Every bad input the issue lists gets a 4xx naming its field, changes no state, and the
service keeps serving (real server process on 127.0.0.1)."""

from __future__ import annotations

import copy
import json

import pytest

from gameplan_sumo.service.errors import CODES
from gameplan_sumo.service.process import service_process

from .test_service import CROSSING, KEYS, call, fresh, registration, send, vehicle


@pytest.fixture(scope="module")
def url(tmp_path_factory):
    folder = tmp_path_factory.mktemp("svc-bad")
    (folder / "nets").mkdir()
    config = folder / "service.yaml"
    config.write_text(
        "max_body_bytes: 65536\nmax_vehicles_per_batch: 50\nmax_junctions: 2\n"
        f"net_dirs: [{folder / 'nets'}]\n"
    )
    with service_process("--config", str(config)) as u:
        fresh(u)
        ok = {"area": "x", "time_s": 10.0, "vehicles": [vehicle("a", "N2X_0", 70.0)]}
        assert send(u, "POST", "/v1/observations", ok)[0] == 200
        yield u


def state(url):
    """Everything a bad request must leave as it was."""
    return send(url, "GET", "/v1/areas/x/junctions/X")[1], send(url, "GET", "/healthz")[1]


def batch(t=11.0, **vehicle_fields):
    v = {**vehicle("b", "W2X_0", 60.0), **vehicle_fields}
    return {"area": "x", "time_s": t, "vehicles": [vehicle("a", "N2X_0", 72.0), v]}


def with_extra_field():
    body = batch()
    body["vehicles"][1]["colour"] = "red"
    return body


def twice():
    body = batch()
    body["vehicles"][1]["id"] = "a"
    return body


def junction(**changes):
    j = copy.deepcopy(CROSSING)
    j.update(changes)
    return j


def bad_link():
    j = junction(id="Y")
    j["links"][0]["from_lane"] = "S2X_0"
    return j


OBSERVATIONS = {
    "malformed JSON": (b'{"area": "x", "time_s": 11, "vehicles": [', 422, "body"),
    "not an object": (b"[1, 2, 3]", 422, "body"),
    "unknown field": (with_extra_field(), 422, "vehicles.1.colour"),
    "NaN": (json.dumps(batch(speed_m_s=float("nan"))).encode(), 422, "vehicles.1.speed_m_s"),
    "Infinity": (json.dumps(batch(x_m=float("inf"))).encode(), 422, "vehicles.1.x_m"),
    "negative speed": (batch(speed_m_s=-1.0), 422, "vehicles.1.speed_m_s"),
    "heading out of range": (batch(heading_deg=720.0), 422, "vehicles.1.heading_deg"),
    "string for a number": (batch(lane_pos_m="60"), 422, "vehicles.1.lane_pos_m"),
    "missing field": ({"area": "x", "time_s": 11.0}, 422, "vehicles"),
    "empty id": (batch(id=""), 422, "vehicles.1.id"),
    "duplicate vehicle": (twice(), 422, "vehicles.1.id"),
    "unknown area": ({**batch(), "area": "nowhere"}, 404, "area"),
    "time going backwards": (batch(t=9.5), 409, "time_s"),
    "same time, other batch": (batch(t=10.0), 409, "time_s"),
    "negative time": (batch(t=-1.0), 422, "time_s"),
    "oversize batch": (
        {**batch(), "vehicles": [vehicle(f"v{k}", "W2X_0", 1.0) for k in range(51)]},
        413,
        "vehicles",
    ),
    "oversize body": ({**batch(), "left": ["x" * 100] * 700}, 413, "body"),
}

REGISTRATIONS = {
    "unknown strategy": (
        registration(area="y", junction=junction(id="Y"), strategy="nope"),
        422,
        "strategy",
    ),
    "no controller": (
        registration(area="y", junction=junction(id="Y"), strategy="sumo"),
        422,
        "strategy",
    ),
    "the oracle ablation (it reads the simulated drivers' valuations)": (
        registration(area="y", junction=junction(id="Y"), strategy="oracle"),
        422,
        "strategy",
    ),
    "unknown bid memory (a scenario refuses it too)": (
        registration(area="y", junction=junction(id="Y"), behavior={"bid_memory": "zzz"}),
        422,
        "behavior.bid_memory",
    ),
    "unknown profile": (
        registration(area="y", junction=junction(id="Y"), behavior={"profile": "cmetric"}),
        422,
        "behavior.profile",
    ),
    "link from no incoming lane": (
        registration(area="y", junction=bad_link()),
        422,
        "junctions.0.links.0.from_lane",
    ),
    "conflict of unknown links": (
        registration(area="y", junction=junction(id="Y", conflicts=[[0, 7]])),
        422,
        "junctions.0.conflicts.0",
    ),
    "lane id without index": (
        registration(
            area="y", junction=junction(id="Y", incoming_lanes=[{"id": "north", "length_m": 50.0}])
        ),
        422,
        "junctions.0.incoming_lanes.0.id",
    ),
    "zero lane length": (
        registration(
            area="y", junction=junction(id="Y", incoming_lanes=[{"id": "N2X_0", "length_m": 0.0}])
        ),
        422,
        "junctions.0.incoming_lanes.0.length_m",
    ),
    "setting out of range": (
        registration(area="y", junction=junction(id="Y"), control={"zone_length_m": -5.0}),
        422,
        "control.zone_length_m",
    ),
    "unknown setting": (
        registration(area="y", junction=junction(id="Y"), control={"zone": 5.0}),
        422,
        "control.zone",
    ),
    "area exists": (registration(area="x", junction=junction(id="Y")), 409, "area"),
    "too many junctions": (
        {**registration(area="y"), "junctions": [junction(id=f"Y{k}") for k in range(2)]},
        422,
        "junctions",
    ),
    "both sources": (
        {**registration(area="y", junction=junction(id="Y")), "net_file": "a.net.xml"},
        422,
        "net_file",
    ),
    "net file outside net_dirs": (
        {"area": "y", "net_file": "/etc/passwd", "junction_ids": ["C"]},
        403,
        "net_file",
    ),
    "net file with a NUL character (found by the fuzzer)": (
        {"area": "y", "net_file": "a\u0000.net.xml", "junction_ids": ["C"]},
        422,
        "net_file",
    ),
}


@pytest.mark.parametrize("case", list(OBSERVATIONS))
def test_bad_observation_is_refused_without_state_change(url, case):
    body, status, field = OBSERVATIONS[case]
    before = state(url)
    raw = body if isinstance(body, bytes) else json.dumps(body).encode()
    got, answer, headers = call(url, "POST", "/v1/observations", raw=raw, key=KEYS["x"])
    assert (got, answer["field"]) == (status, field), answer
    assert field in answer["detail"] and answer["code"] in CODES and answer["status"] == got
    assert headers["content-type"] == "application/problem+json"
    assert state(url) == before


@pytest.mark.parametrize("case", list(REGISTRATIONS))
def test_bad_registration_is_refused_without_state_change(url, case):
    body, status, field = REGISTRATIONS[case]
    before = state(url)
    got, answer = send(url, "POST", "/v1/areas", body)
    assert (got, answer["field"]) == (status, field), answer
    assert state(url) == before


def test_other_bad_requests(url):
    before = state(url)
    assert send(url, "GET", "/v1/areas/x/junctions/nope")[1]["field"] == "junction_id"
    assert send(url, "GET", "/v1/nothing-here")[0] == 404
    assert send(url, "DELETE", "/v1/areas/nope")[0] == 404
    report = {"area": "x", "junction": "Q", "vehicle": "a", "time_s": 10.0}
    assert send(url, "POST", "/v1/defections", report)[1]["field"] == "junction"
    report = {"area": "x", "junction": "X", "vehicle": "a", "time_s": 9.0}
    assert send(url, "POST", "/v1/defections", report)[1]["field"] == "time_s"
    assert state(url) == before
    ok = {"area": "x", "time_s": 11.0, "vehicles": [vehicle("a", "N2X_0", 72.0)]}
    assert send(url, "POST", "/v1/observations", ok)[0] == 200  # still serving


@pytest.mark.sumo
def test_registration_from_a_net_file(url, tmp_path_factory):
    from gameplan_sumo.sumo.networks import build_network

    nets = next(p for p in tmp_path_factory.getbasetemp().glob("svc-bad*/nets"))
    net = build_network("intersection", nets)
    status, answer = send(
        url, "POST", "/v1/areas", {"area": "net", "net_file": str(net), "junction_ids": ["Z"]}
    )
    assert status == 422 and answer["field"] == "net_file" and "'Z'" in answer["detail"]
    status, answer = send(
        url, "POST", "/v1/areas", {"area": "net", "net_file": str(net), "junction_ids": ["C"]}
    )
    assert status == 201 and answer["junctions"] == ["C"] and answer["incoming_lanes"] == 8
    assert send(url, "DELETE", "/v1/areas/net", key=answer["key"])[0] == 200
