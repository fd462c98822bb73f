"""Areas as a resource, their owners and their failures, against a real uvicorn server on
127.0.0.1 (in a thread of this process, so that a test can break an area's controller):
only the key's holder may post to, replace, reset or delete an area; an id is refused if
taken; leases end without traffic; a controller that raises marks its area failed (health,
metrics, GET) with nothing of the exception in the answer, the others keep serving, and
the owner resets it; a decision past its deadline is a 503 with Retry-After and the area
stays consistent."""

from __future__ import annotations

import contextlib
import threading
import time

import pytest
import uvicorn

from gameplan_sumo.service.app import create_app
from gameplan_sumo.service.errors import ServiceError
from gameplan_sumo.service.process import free_port
from gameplan_sumo.service.settings import ServiceSettings
from gameplan_sumo.service.warmup import warm_up

from .test_service import CROSSING, call, registration, vehicle

SECRET = "a-secret-the-caller-must-never-see"


@contextlib.contextmanager
def threaded_server(app):
    server = uvicorn.Server(
        uvicorn.Config(app, host="127.0.0.1", port=free_port(), log_level="critical")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started:
        assert time.monotonic() < deadline and thread.is_alive(), "the server did not start"
        time.sleep(0.02)
    try:
        yield f"http://127.0.0.1:{server.config.port}"
    finally:
        server.should_exit = True
        thread.join(10)


#: The deadline of the deadline test [s]; the others have 60 s (a loaded machine must not
#: turn a valid decision into a 503). The server is warmed up as ``serve`` warms up its own.
DEADLINE_S = 0.3


@pytest.fixture(scope="module")
def served():
    settings = ServiceSettings(
        lease_s=1.0, decision_deadline_s=60.0, max_component_vehicles=10, max_radius_m=50.0
    )
    app = create_app(settings)
    warm_up()
    with threaded_server(app) as url:
        yield url, app


def create(url, area, junction="X"):
    status, answer, headers = call(
        url, "POST", "/v1/areas", registration(area=area, junction={**CROSSING, "id": junction})
    )
    assert status == 201, answer
    return answer, headers


def batch(area, t, *vehicles):
    return {"area": area, "time_s": t, "vehicles": list(vehicles) or [vehicle("a", "N2X_0", 70)]}


def test_only_the_owner_may_change_an_area(served):
    url, _ = served
    mine, headers = create(url, "mine", "M")
    assert headers["location"] == "/v1/areas/mine" and len(mine["key"]) >= 24
    key = mine["key"]
    status, error, _ = call(url, "POST", "/v1/areas", registration(area="mine", junction=CROSSING))
    assert (status, error["code"]) == (409, "area-exists")
    foreign = [
        ("POST", "/v1/observations", batch("mine", 1.0)),
        ("POST", "/v1/defections", {"area": "mine", "junction": "M", "vehicle": "a", "time_s": 1}),
        ("PUT", "/v1/areas/mine", registration(area=None, junction={**CROSSING, "id": "M"})),
        ("POST", "/v1/areas/mine/reset", None),
        ("DELETE", "/v1/areas/mine", None),
    ]
    for method, path, body in foreign:
        for other in (None, "not-the-key-" * 3):
            status, error, _ = call(url, method, path, body, key=other)
            assert (status, error["code"], error["field"]) == (403, "not-owner", "x-area-key")
    status, state, _ = call(url, "GET", "/v1/areas/mine")
    assert status == 200 and state["last_time_s"] is None and "key" not in state
    assert call(url, "POST", "/v1/observations", batch("mine", 1.0), key=key)[0] == 200
    status, replaced, _ = call(url, "PUT", "/v1/areas/mine", foreign[2][2], key=key)
    assert status == 200 and replaced["key"] == key
    assert call(url, "GET", "/v1/areas/mine")[1]["last_time_s"] is None  # state dropped
    assert call(url, "DELETE", "/v1/areas/mine", key=key)[0] == 200
    assert call(url, "GET", "/v1/areas/mine")[0] == 404


def test_server_issued_ids_and_the_list(served):
    url, _ = served
    first, _ = create(url, None, "S1")
    second, _ = create(url, None, "S2")
    assert first["area"] != second["area"] and first["area"].startswith("area-")
    listed = {a["area"]: a for a in call(url, "GET", "/v1/areas")[1]["areas"]}
    assert {first["area"], second["area"]} <= set(listed)
    assert listed[first["area"]]["junctions"] == ["S1"]
    for a in (first, second):
        call(url, "DELETE", f"/v1/areas/{a['area']}", key=a["key"])


def test_leases_end_without_traffic_and_traffic_renews_them(served):
    url, _ = served
    idle, _ = create(url, "idle", "I")
    busy, _ = create(url, "busy", "B")
    for k in range(6):  # 1.5 s of traffic to one of them (lease 1 s)
        body = batch("busy", float(k), vehicle("a", "N2X_0", 10.0 + k))
        assert call(url, "POST", "/v1/observations", body, key=busy["key"])[0] == 200
        time.sleep(0.25)
    assert call(url, "GET", "/v1/areas/idle")[0] == 404
    assert call(url, "GET", "/v1/areas/busy")[0] == 200
    status, again, _ = call(url, "POST", "/v1/areas", registration(area="idle", junction=CROSSING))
    assert status == 201  # the junction and the id are free again
    call(url, "DELETE", "/v1/areas/idle", key=again["key"])
    call(url, "DELETE", "/v1/areas/busy", key=busy["key"])
    assert idle["area"] == "idle"


def test_a_failing_controller_marks_its_area_failed_and_its_owner_resets_it(served):
    url, app = served
    bad, _ = create(url, "bad", "F")
    good, _ = create(url, "good", "G")
    controller = app.state.areas.entries["bad"].area.controller

    def explode(_snapshot):
        raise RuntimeError(SECRET)

    controller.decide = explode
    status, error, _ = call(url, "POST", "/v1/observations", batch("bad", 1.0), key=bad["key"])
    assert (status, error["code"]) == (500, "internal")
    assert SECRET not in str(error) and "RuntimeError" not in str(error)
    status, error, _ = call(url, "POST", "/v1/observations", batch("bad", 2.0), key=bad["key"])
    assert (status, error["code"]) == (409, "area-failed")
    assert call(url, "GET", "/v1/areas/bad")[1]["status"] == "failed"
    health = call(url, "GET", "/healthz")[1]
    assert health["status"] == "degraded" and health["failed_areas"] == ["bad"]
    assert "gameplan_areas_failed 1.0" in call(url, "GET", "/metrics")[1]
    assert call(url, "POST", "/v1/observations", batch("good", 1.0), key=good["key"])[0] == 200
    status, _, _ = call(url, "POST", "/v1/areas/bad/reset", key=bad["key"])
    assert status == 200 and call(url, "GET", "/v1/areas/bad")[1]["status"] == "ok"
    assert call(url, "POST", "/v1/observations", batch("bad", 3.0), key=bad["key"])[0] == 200
    assert call(url, "GET", "/healthz")[1]["status"] == "ok"
    for a in (bad, good):
        call(url, "DELETE", f"/v1/areas/{a['area']}", key=a["key"])


@pytest.mark.parametrize("where", ["defection", "answer"])
def test_a_failure_in_a_defection_or_after_deciding_marks_the_area_failed(served, where):
    """The controller raising while noting a defection, or after its decision while the
    answer is made (reading its turn orders), leaves the area failed as a failed decision
    does: 500 with nothing of the exception, 409 area-failed after, shown by GET."""
    url, app = served
    area, _ = create(url, f"late-{where}", f"Z{where}")
    assert (
        call(url, "POST", "/v1/observations", batch(area["area"], 1.0), key=area["key"])[0] == 200
    )
    controller = app.state.areas.entries[area["area"]].area.controller

    def explode(*_args):
        raise RuntimeError(SECRET)

    if where == "defection":
        controller.note_defection = explode
        report = {"area": area["area"], "junction": f"Z{where}", "vehicle": "a", "time_s": 1.0}
        status, error, _ = call(url, "POST", "/v1/defections", report, key=area["key"])
    else:
        controller.turn_order = explode
        body = batch(area["area"], 2.0)
        status, error, _ = call(url, "POST", "/v1/observations", body, key=area["key"])
    assert (status, error["code"]) == (500, "internal") and SECRET not in str(error)
    assert call(url, "GET", f"/v1/areas/{area['area']}")[1]["status"] == "failed"
    body = batch(area["area"], 3.0)
    status, error, _ = call(url, "POST", "/v1/observations", body, key=area["key"])
    assert (status, error["code"]) == (409, "area-failed")
    call(url, "DELETE", f"/v1/areas/{area['area']}", key=area["key"])


def test_a_decision_past_its_deadline_is_503_and_the_area_stays_consistent(served):
    url, app = served
    slow, _ = create(url, "slow", "D")
    quick, _ = create(url, "quick", "Q")
    controller = app.state.areas.entries["slow"].area.controller
    decide, done = controller.decide, threading.Event()

    def slowly(snapshot):
        time.sleep(0.6)
        done.set()
        return decide(snapshot)

    controller.decide = slowly
    decisions = app.state.decisions
    decisions.deadline_s, usual_s = DEADLINE_S, decisions.deadline_s
    try:
        body = batch("slow", 1.0)
        status, error, headers = call(url, "POST", "/v1/observations", body, key=slow["key"])
        assert (status, error["code"]) == (503, "busy") and int(headers["retry-after"]) >= 1
        other = call(url, "POST", "/v1/observations", batch("quick", 1.0), key=quick["key"])
        assert other[0] == 200 and not done.is_set()  # answered while the slow one decides
        done.wait(5)
        time.sleep(0.1)
        status, answer, _ = call(url, "POST", "/v1/observations", body, key=slow["key"])
        assert status == 200 and answer["status"] == "repeated"  # applied once, in full
        assert call(url, "GET", "/v1/areas/slow")[1]["last_time_s"] == 1.0
    finally:
        decisions.deadline_s = usual_s
        for a in (slow, quick):
            call(url, "DELETE", f"/v1/areas/{a['area']}", key=a["key"])


def test_metric_labels_only_for_live_junctions(served):
    url, _ = served
    for k in range(5):
        area, _ = create(url, f"m{k}", f"L{k}")
        two = [vehicle("a", "N2X_0", 70.0), vehicle("b", "W2X_0", 60.0)]
        body = {"area": area["area"], "time_s": 0.0, "vehicles": two}
        assert call(url, "POST", "/v1/observations", body, key=area["key"])[1]["auctions"]
        call(url, "DELETE", f"/v1/areas/{area['area']}", key=area["key"])
    assert "gameplan_auctions_total{" not in call(url, "GET", "/metrics")[1]


def test_errors_name_allowed_methods_and_problem_types(served):
    url, _ = served
    status, error, headers = call(url, "PATCH", "/v1/areas")
    assert status == 405 and set(headers["allow"].split(", ")) == {"GET", "POST"}
    assert error["code"] == "method-not-allowed"
    assert headers["content-type"] == "application/problem+json"
    doc = call(url, "GET", "/openapi.json")[1]
    schemes = doc["components"]["securitySchemes"]
    assert {s["type"] for s in schemes.values()} == {"http", "apiKey"}
    observe = doc["paths"]["/v1/observations"]["post"]["responses"]
    assert {"403", "404", "409", "413", "422", "503"} <= set(observe)
    assert "401" not in observe  # this server has no token
    assert doc["components"]["schemas"]["VehicleObservation"]["properties"]["x_m"]
    assert "application/problem+json" in observe["409"]["content"]


def test_cost_limits_are_refused_up_front(served):
    url, _ = served
    wide = registration(area="wide", strategy="gameplan", behavior={"radius_m": 60.0})
    status, error, _ = call(url, "POST", "/v1/areas", wide)
    assert (status, error["code"], error["field"]) == (422, "limit-exceeded", "behavior.radius_m")
    area, _ = create(url, "dense", "K")
    call(url, "PUT", "/v1/areas/dense", registration(area=None, strategy="gameplan"),
         key=area["key"])  # fmt: skip
    queue = [vehicle(f"q{k}", "W2X_0", 2.0 + 6.0 * k) for k in range(11)]  # one chain of 11
    status, error, _ = call(url, "POST", "/v1/observations", batch("dense", 1.0, *queue),
                            key=area["key"])  # fmt: skip
    assert (status, error["code"], error["field"]) == (422, "limit-exceeded", "vehicles")
    apart = [vehicle(f"q{k}", "W2X_0", 2.0 + 12.0 * k) for k in range(11)]
    status, _, _ = call(url, "POST", "/v1/observations", batch("dense", 1.0, *apart),
                        key=area["key"])  # fmt: skip
    assert status == 200
    call(url, "DELETE", "/v1/areas/dense", key=area["key"])


def test_areas_in_worker_processes_answer_as_in_process_ones(served):
    url, _ = served
    app = create_app(ServiceSettings(area_processes=True))
    with threaded_server(app) as apart:
        answers = {}
        for where in (url, apart):
            area, _ = create(where, "twin", "T")
            steps = [[vehicle("a", "N2X_0", 40.0 + 6 * k), vehicle("b", "W2X_0", 45.0 + 5 * k)]
                     for k in range(6)]  # fmt: skip
            got = []
            for k, vehicles in enumerate(steps):
                status, answer, _ = call(where, "POST", "/v1/observations",
                                         batch("twin", 0.5 * k, *vehicles), key=area["key"])  # fmt: skip
                assert status == 200, answer
                got.append({k: v for k, v in answer.items() if k != "decide_ms"})
            got.append(call(where, "GET", "/v1/areas/twin/junctions/T")[1])
            answers[where] = got
            if where == apart:  # a read that raises in the worker: 500, the worker lives on
                worker = app.state.areas.entries["twin"].area
                with pytest.raises(ServiceError) as refused:
                    worker._call("junction", "T", None, "a surplus argument")
                assert (refused.value.status, refused.value.code) == (500, "internal")
                assert (
                    worker.failed is None
                    and call(apart, "GET", "/v1/areas/twin/junctions/T")[0] == 200
                )
            if where == apart:  # a worker that dies marks its area failed
                app.state.areas.entries["twin"].area.proc.kill()
                app.state.areas.entries["twin"].area.proc.join(5)
                assert call(apart, "GET", "/healthz")[1]["failed_areas"] == ["twin"]
                assert call(apart, "GET", "/v1/areas/twin")[1]["status"] == "failed"
                body = batch("twin", 9.0)
                status, error, _ = call(apart, "POST", "/v1/observations", body, key=area["key"])
                assert (status, error["code"]) == (409, "area-failed")
                assert call(apart, "POST", "/v1/areas/twin/reset", key=area["key"])[0] == 200
                assert call(apart, "POST", "/v1/observations", body, key=area["key"])[0] == 200
            call(where, "DELETE", "/v1/areas/twin", key=area["key"])
        assert answers[url] == answers[apart]
