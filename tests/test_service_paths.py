"""Ids in paths and bodies the service must not misread, against a real server process on
127.0.0.1: an area segment that is no area id (empty, holding an encoded ``/``, ``.`` or
``..``) gets 422 naming ``area_id`` and is never routed (nor redirected) to another
resource; genuine 405s keep ``Allow``; odd but valid ids round-trip through ``Location``;
a body that is no JSON text says what is wrong with it (not UTF-8, not JSON, an unpaired
surrogate in a key or a string) and where."""

from __future__ import annotations

import json
from urllib.parse import unquote_to_bytes

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gameplan_sumo.service.process import service_process

from .test_service import CROSSING, KEYS, call, fresh, registration, send, vehicle


@pytest.fixture(scope="module")
def url():
    with service_process() as u:
        fresh(u)
        ok = {"area": "x", "time_s": 10.0, "vehicles": [vehicle("a", "N2X_0", 70.0)]}
        assert send(u, "POST", "/v1/observations", ok)[0] == 200
        yield u


def state(url):
    """What a refused request must leave as it was (area x's junction, and the health)."""
    return send(url, "GET", "/v1/areas/x/junctions/X")[1], send(url, "GET", "/healthz")[1]


#: (method, path as sent, what the detail names, the operation whose 422 is documented).
#: Before: the first got 405 (not among PUT's statuses), the empty and the trailing-slash
#: ids a 307 to another resource, and the ``%2F`` reset and junction paths reached area x.
BAD_PATHS = [
    ("PUT", "/v1/areas/x%2Freset", "'x/reset'", "/v1/areas/{area_id}"),
    ("PUT", "/v1/areas/", "empty", "/v1/areas/{area_id}"),
    ("PUT", "/v1/areas/x%2F", "'x/'", "/v1/areas/{area_id}"),
    ("POST", "/v1/areas/x%2Freset", "'x/reset'", "/v1/areas/{area_id}/reset"),
    ("GET", "/v1/areas/x%2Fjunctions%2FX", "'x/junctions/X'", "/v1/areas/{area_id}"),
    ("GET", "/v1/areas/", "empty", "/v1/areas/{area_id}"),
    ("DELETE", "/v1/areas/x%2f", "'x/'", "/v1/areas/{area_id}"),
    ("DELETE", "/v1/areas/%2E%2E", "'..'", "/v1/areas/{area_id}"),
    ("GET", "/v1/areas/./junctions/X", "'.'", "/v1/areas/{area_id}/junctions/{junction_id}"),
]


@pytest.mark.parametrize("method,path,named,operation", BAD_PATHS)
def test_an_area_segment_that_is_no_area_id_is_refused_naming_it(
    url, method, path, named, operation
):
    before = state(url)
    body = registration(area=None) if method in ("PUT", "POST") else None
    status, answer, headers = call(url, method, path, body, key=KEYS["x"])
    assert (status, answer["code"], answer["field"]) == (422, "invalid", "area_id"), answer
    assert named in answer["detail"] and "location" not in headers
    assert headers["content-type"] == "application/problem+json"
    assert state(url) == before  # area x was not reset, replaced or deleted
    doc = send(url, "GET", "/openapi.json")[1]
    declared = doc["paths"][operation][method.lower()]
    assert "422" in declared["responses"]
    area_id = next(p for p in declared["parameters"] if p["name"] == "area_id")
    assert "pattern" in area_id["schema"]  # the rule is in the document too


def test_genuine_405s_keep_allow_and_a_trailing_slash_is_no_redirect(url):
    status, answer, headers = call(url, "POST", "/v1/areas/x", registration(area=None))
    assert (status, answer["code"]) == (405, "method-not-allowed")
    assert set(headers["allow"].split(", ")) == {"DELETE", "GET", "PUT"}
    status, _, headers = call(url, "PUT", "/v1/areas/x/reset", key=KEYS["x"])
    assert (status, headers["allow"]) == (405, "POST")
    status, answer, headers = call(url, "PUT", "/v1/areas/x/", registration(area=None))
    assert status == 404 and "location" not in headers, answer


#: Pieces of an area segment as sent (percent escapes and raw characters alike).
PIECES = ["x", "y", "%2F", "%2f", "/", ".", "%2E", "%2e", "%", "%25", "%3F", "%20", "%C3%A9",
          "%00", "%1F", "%FF", "reset", "junctions", "X", "-", "~"]  # fmt: skip
TAILS = ["", "/reset", "/junctions/X", "/junctions/", "/", "/junctions/X/more", "/x/reset"]


def is_area_id(segment: str) -> bool:
    """The rule, said again here: 1-128 printable characters, no '/', not '.' or '..'."""
    text = unquote_to_bytes(segment).decode("utf-8", "replace")
    printable = all(ord(c) >= 0x20 for c in text)
    return 0 < len(text) <= 128 and printable and "/" not in text and text not in (".", "..")


@settings(max_examples=150, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(
    method=st.sampled_from(["GET", "PUT", "POST", "DELETE", "PATCH"]),
    pieces=st.lists(st.sampled_from(PIECES), max_size=5),
    tail=st.sampled_from(TAILS),
)
def test_no_area_path_is_misrouted_redirected_or_a_server_error(url, method, pieces, tail):
    path = "/v1/areas/" + "".join(pieces) + tail
    segment = path[len("/v1/areas/") :].split("/", 1)[0]
    assume(unquote_to_bytes(segment) != b"x")  # area x's own paths may change it
    before = state(url)
    body = registration(area=None) if method in ("PUT", "POST", "PATCH") else None
    status, answer, headers = call(url, method, path, body, key=KEYS["x"])
    assert 400 <= status < 500 and "location" not in headers, (path, status, answer)
    assert headers["content-type"] == "application/problem+json"
    if not is_area_id(segment):
        assert (status, answer["field"]) == (422, "area_id"), (path, answer)
    if status == 405:
        assert headers["allow"], path
    assert state(url) == before, path


@pytest.mark.parametrize("area", ["a/b", "/", ".", "..", "", "x" * 129])
def test_an_area_id_in_a_body_follows_the_same_rule(url, area):
    before = state(url)
    status, answer = send(url, "POST", "/v1/areas", registration(area=area))
    assert (status, answer["field"]) == (422, "area"), answer
    assert "no area id" in answer["detail"] or "empty" in answer["detail"]
    batch = {"area": area, "time_s": 11.0, "vehicles": []}
    status, answer = send(url, "POST", "/v1/observations", batch, key=KEYS["x"])
    assert (status, answer["field"]) == (422, "area"), answer  # not 404 "no such area"
    assert state(url) == before


def test_odd_valid_ids_round_trip_through_location_and_paths(url):
    odd = "a?b #c%.."
    junction = {**CROSSING, "id": "J/1"}  # SUMO allows '/' in a junction id
    status, answer, headers = call(
        url, "POST", "/v1/areas", registration(area=odd, junction=junction)
    )
    assert status == 201, answer
    location = headers["location"]
    assert location == "/v1/areas/a%3Fb%20%23c%25.."
    status, shown, _ = call(url, "GET", location)
    assert (status, shown["area"], shown["junctions"]) == (200, odd, ["J/1"])
    status, shown, _ = call(url, "GET", f"{location}/junctions/J%2F1")
    assert status == 200 and (shown["id"], shown["area"]) == ("J/1", odd), shown
    assert call(url, "DELETE", location, key=answer["key"])[0] == 200
    assert call(url, "GET", location)[0] == 404


SURROGATE = "unpaired UTF-16 surrogate (not Unicode text)"
#: (method, path, body as sent, field, what the detail says). Before: the observation
#: bodies got "not a JSON document", the others "Input should be a valid string".
BAD_JSON = [
    ("POST", "/v1/observations", rb'{"area": "x", "time_s": 11, "vehicles": [], "\ud800": 1}',
     "body", 'the object key "\\ud800" holds an ' + SURROGATE),
    ("POST", "/v1/observations", rb'{"\udc00x": 1, "area": "x"}',
     "body", 'the object key "\\udc00x" holds an ' + SURROGATE),
    ("POST", "/v1/observations", rb'{"area": "x", "time_s": 11, "vehicles": [{"id\ud83d": 1}]}',
     "vehicles.0", 'the object key "id\\ud83d" holds an ' + SURROGATE),
    ("POST", "/v1/observations", rb'{"area": "x", "time_s": 11, "vehicles": [{"id": "a\udfff"}]}',
     "vehicles.0.id", 'the string "a\\udfff" holds an ' + SURROGATE),
    ("POST", "/v1/observations", b'{"area": "x", "time_s": 11, "left": ["\xff"]}',
     "body", "not valid UTF-8: byte 0xff at offset 38"),
    ("POST", "/v1/observations", b'{"area": "x", "time_s": 11,}',
     "body", "not a JSON document: Expecting property name enclosed in double quotes at line 1 column 28"),
    ("POST", "/v1/areas", rb'{"area": "y", "\ud800": 1}',
     "body", 'the object key "\\ud800" holds an ' + SURROGATE),
    ("POST", "/v1/areas", json.dumps(registration(area="\udc00")).encode(),  # was: a 500
     "area", "holds an " + SURROGATE),
    ("PUT", "/v1/areas/x", rb'{"junctions": [{"\ud800": 1}]}',
     "junctions.0", 'the object key "\\ud800" holds an ' + SURROGATE),
    ("POST", "/v1/defections", b'{"area": "x", "\xc3": 1}', "body", "not valid UTF-8: byte 0xc3 at offset 15"),
    ("POST", "/v1/defections", b'{"area": "x" "junction": "X"}',
     "body", "not a JSON document: Expecting ',' delimiter at line 1 column 14"),
]  # fmt: skip
# (a JSON text may escape a lone surrogate, but it is no Unicode text: no parser of the
# service accepts one, and the answer must not echo it raw, which UTF-8 cannot encode)


@pytest.mark.parametrize("method,path,raw,field,detail", BAD_JSON)
def test_a_body_that_is_no_json_text_says_what_is_wrong_and_where(
    url, method, path, raw, field, detail
):
    before = state(url)
    status, answer, headers = call(url, method, path, raw=raw, key=KEYS["x"])
    assert (status, answer["code"], answer["field"]) == (422, "invalid", field), answer
    assert answer["detail"] == f"{field}: {detail}"
    assert headers["content-type"] == "application/problem+json"
    assert state(url) == before
