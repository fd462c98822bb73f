"""Property-based fuzzing of the decision service from the OpenAPI document it serves
(schemathesis, schema-valid and schema-violating cases): no input may get a 5xx answer.

Bounded: a few dozen examples per operation and mode against one real server process,
with a registered area so that observations reach the controller, not only the validator."""

from __future__ import annotations

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from schemathesis import GenerationMode
from schemathesis.checks import not_a_server_error

from gameplan_sumo.service.app import create_app
from gameplan_sumo.service.process import service_process
from gameplan_sumo.service.schema import ObservationAnswer

from .test_service import registration, send

EXAMPLES = 25
#: (method, path, mode): negative cases only where there is an input to get wrong.
CASES = [
    (method.upper(), path, mode)
    for path, methods in create_app().openapi()["paths"].items()
    for method, spec in methods.items()
    for mode in GenerationMode
    if mode is GenerationMode.POSITIVE
    or spec.get("requestBody")
    or any(p["in"] != "path" for p in spec.get("parameters", ()))
]


@pytest.fixture(scope="module")
def service_url():
    with service_process() as url:
        assert send(url, "POST", "/v1/junctions", registration())[0] == 201
        yield url


@pytest.fixture(scope="module")
def served_schema(service_url):
    return schemathesis.openapi.from_url(f"{service_url}/openapi.json")


@pytest.mark.parametrize("method,path,mode", CASES, ids=lambda x: getattr(x, "value", x))
def test_no_input_gets_a_server_error(served_schema, service_url, method, path, mode):
    operation = served_schema[path][method]

    @given(case=operation.as_strategy(generation_mode=mode))
    @settings(
        max_examples=EXAMPLES,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    def fuzz(case):
        case.call_and_validate(base_url=service_url, checks=[not_a_server_error])

    fuzz()


LANES = ["N2X_0", "W2X_0", ":X_0_0", ":X_1_0", "elsewhere_0"]
vehicle_states = st.fixed_dictionaries(
    {
        "id": st.sampled_from("abcdefgh"),
        "x_m": st.floats(-100, 100),
        "y_m": st.floats(-100, 100),
        "speed_m_s": st.floats(0, 30),
        "heading_deg": st.floats(0, 359),
        "lane": st.sampled_from(LANES),
        "lane_pos_m": st.floats(0, 120),
        "next_edge": st.sampled_from(["X2S", "X2E", "", "nowhere"]),
    }
)
batches = st.lists(
    st.tuples(
        st.lists(vehicle_states, max_size=8, unique_by=lambda v: v["id"]),
        st.booleans(),
        st.floats(0.1, 30),
    ),
    min_size=1,
    max_size=6,
)


@settings(max_examples=40, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(steps=batches, strategy=st.sampled_from(["gameplan", "fifo", "economic", "random"]))
def test_valid_traffic_always_gets_a_documented_answer(service_url, steps, strategy):
    """Any sequence of schema-valid batches reaches the controller and gets an answer of
    the documented shape (no 5xx, whatever the vehicles do)."""
    assert (
        send(service_url, "POST", "/v1/junctions", registration(replace=True, strategy=strategy))[0]
        == 201
    )
    t = 0.0
    for vehicles, complete, dt in steps:
        t += dt
        body = {"area": "x", "time_s": t, "complete": complete, "vehicles": vehicles}
        status, answer = send(service_url, "POST", "/v1/observations", body)
        assert status == 200, answer
        ObservationAnswer.model_validate(answer)


def test_the_service_still_answers_after_fuzzing(service_url):
    status, health = send(service_url, "GET", "/healthz")
    assert status == 200 and health["status"] == "ok"
