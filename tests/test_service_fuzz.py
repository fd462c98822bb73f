"""Property-based fuzzing of the decision service from the OpenAPI document it serves
(schemathesis, schema-valid and schema-violating cases, every built-in check): no input
may get a 5xx answer, and answers match the document (statuses, content types, headers,
bodies).

Bounded: a few dozen examples per operation and mode against one real server process.
Cases are pointed at registered areas with their keys: observations and defections at
area ``x``, replacing, resetting and deleting at a scratch area made again whenever a case
deleted it. Positive cases are made to reach the controller, keeping what was drawn but
for what JSON Schema cannot say: observations get an increasing ``time_s`` and unique
vehicle ids; a defection names a vehicle just observed at junction X; a registration gets
an explicit model whose links name its lanes, a strategy that orders turns, and its
cross-field rules met (``wallet_min <= wallet_max``, a window of two steps), keeping its
drawn settings, and the area made then decides a batch. Every such case must be accepted.

Schema-violating cases must be refused; 413 (a body or batch above the service's limits)
counts as a refusal, which schemathesis' default list does not say. A failure of
``test_no_input_gets_a_server_error`` is any failed check, not only a 5xx: its report names
the check (``ST201 Schema-violating request accepted``, ...) and the status (``[413]``)."""

from __future__ import annotations

import itertools
import json

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from schemathesis import GenerationMode

from gameplan_sumo.control import ControlConfig, available_strategies, strategy_factory
from gameplan_sumo.service.app import create_app
from gameplan_sumo.service.process import service_process
from gameplan_sumo.service.schema import ObservationAnswer
from gameplan_sumo.service.warmup import CROSSING, SPEEDS

from .test_service import KEYS, fresh, send, vehicle

EXAMPLES = 25
#: Fewer for replacing: the same Registration schema as creating, and slow to generate.
FEWER = {"PUT": 6}
#: (method, path, mode): negative cases only where there is an input to get wrong.
CASES = [
    (method.upper(), path, mode)
    for path, methods in create_app(token="x" * 16).openapi()["paths"].items()
    for method, spec in methods.items()
    for mode in GenerationMode
    if mode is GenerationMode.POSITIVE
    or spec.get("requestBody")
    or any(p["in"] != "path" for p in spec.get("parameters", ()))
]
#: Strategies an area can run: ``sumo`` orders no turns, the ``oracle`` ablation reads the
#: simulated drivers' valuations (both refused with 422, tested in test_service_bad_input).
#: The package's own turn-order strategies (not those other test modules register in this
#: process: the server, a process of its own, does not know them).
STRATEGIES = [
    s
    for s in available_strategies()
    if s not in ("sumo", "oracle") and strategy_factory(s).__module__.startswith("gameplan_sumo.")
]
TURNS = itertools.count()
#: Operations whose every positive case is made to reach the controller and be accepted.
AIMED = [
    ("POST", "/v1/observations"),
    ("POST", "/v1/defections"),
    ("POST", "/v1/areas"),
    ("PUT", "/v1/areas/{area_id}"),
    ("POST", "/v1/areas/{area_id}/reset"),
    ("DELETE", "/v1/areas/{area_id}"),
]
#: Answers that refuse a schema-violating case: schemathesis' defaults (where a 5xx then
#: fails ``not_a_server_error``)...
REFUSED = ["400", "401", "403", "404", "405", "406", "409", "415", "422", "428", "429", "5xx"]
#: ... and 413, the service's documented answer to a body above ``max_body_bytes`` (refused
#: unread) or a batch above ``max_vehicles_per_batch``, which a list one item past its
#: ``maxItems`` (10,001 vehicles, 100,001 crossings, ...) often is.
REFUSED += ["413"]
CHECKS = {"checks": {"negative_data_rejection": {"expected-statuses": REFUSED}}}
CLOCK = itertools.count(1)
#: (method, path) -> [cases sent, answered 2xx] for positive cases.
ACCEPTED: dict[tuple[str, str], list[int]] = {}


TOKEN = "fuzz-token-0123456789abcdef"


@pytest.fixture(scope="module")
def service_url(tmp_path_factory):
    token_file = tmp_path_factory.mktemp("svc-fuzz") / "token"
    token_file.write_text(TOKEN)
    token_file.chmod(0o600)
    # a loaded machine must not turn a valid case into 503 "past its deadline" (that path
    # has its own test in test_service_areas.py)
    config = token_file.parent / "service.yaml"
    config.write_text("decision_deadline_s: 60\n")
    with service_process("--token-file", str(token_file), "--config", str(config)) as url:
        fresh(url, token=TOKEN)
        fresh(url, area="scratch", token=TOKEN)
        yield url


@pytest.fixture(scope="module")
def served_schema(service_url):
    status, doc = send(service_url, "GET", "/openapi.json", token=TOKEN)
    assert status == 200
    return schemathesis.openapi.from_dict(doc, config=schemathesis.Config.from_dict(CHECKS))


def aim(case, service_url, method, path, mode) -> dict[str, str]:
    """Point the case at a registered area; the headers with its key and the token."""
    scratch = path.startswith("/v1/areas/{area_id}") and method in ("PUT", "POST", "DELETE")
    area = "scratch" if scratch else "x"
    if scratch and send(service_url, "GET", "/v1/areas/scratch", token=TOKEN)[0] == 404:
        fresh(service_url, area="scratch", token=TOKEN)
    if mode is GenerationMode.POSITIVE and case.path_parameters:
        if "area_id" in case.path_parameters:
            case.path_parameters["area_id"] = area
        if "junction_id" in case.path_parameters:
            case.path_parameters["junction_id"] = "X"
    auth = {"X-Area-Key": KEYS[area], "Authorization": f"Bearer {TOKEN}"}
    body = case.body if isinstance(case.body, dict) else None
    if body is not None and mode is GenerationMode.POSITIVE:
        if path in ("/v1/observations", "/v1/defections"):
            body["area"] = area
        if path == "/v1/observations":
            body["time_s"] = float(next(CLOCK))
            seen = set()
            body["vehicles"] = [
                v for v in body.get("vehicles", []) if not (v["id"] in seen or seen.add(v["id"]))
            ][:50]
        if method == "PUT":
            body.pop("area", None)
        if path == "/v1/defections":
            body |= {"junction": "X", "vehicle": "defector", "time_s": observed(service_url)}
        if path in ("/v1/areas", "/v1/areas/{area_id}"):
            buildable(body, area=None if method == "PUT" else f"made{next(TURNS)}")
    return auth


def observed(service_url) -> float:
    """Observe a vehicle ``defector`` on an approach of area x; the time [s]."""
    t = float(next(CLOCK))
    body = {"area": "x", "time_s": t, "vehicles": [vehicle("defector", "N2X_0", 90.0)]}
    status, answer = send(service_url, "POST", "/v1/observations", body, token=TOKEN)
    assert status == 200, answer
    return t


def buildable(body: dict, area: str | None) -> None:
    """Make a drawn registration one the service can build, keeping its drawn settings."""
    for field in ("net_file", "junction_ids", "speed_limit_m_s", "area"):
        body.pop(field, None)
    body |= {"junctions": [CROSSING], "lane_speed_m_s": SPEEDS}
    body["strategy"] = STRATEGIES[next(TURNS) % len(STRATEGIES)]
    if area is not None:
        body["area"] = area
    control, defaults = body.setdefault("control", {}), ControlConfig()
    low = control.get("wallet_min", defaults.wallet_min)
    high = control.get("wallet_max", defaults.wallet_max)
    control["wallet_min"], control["wallet_max"] = min(low, high), max(low, high)
    behavior = body.setdefault("behavior", {})
    two_steps = 2 * body.get("step_length_s", 0.5)
    behavior["window_s"] = max(behavior.get("window_s", 5.0), two_steps)


def decides(service_url, area: str, key: str) -> None:
    """The area just made decides a batch of two vehicles (its drawn settings at work)."""
    two = [vehicle("a", "N2X_0", 70.0), vehicle("b", "W2X_0", 60.0)]
    body = {"area": area, "time_s": 1.0, "complete": True, "vehicles": two}
    headers = {"token": TOKEN, "key": key}
    for t in (1.0, 2.0):
        status, answer = send(
            service_url, "POST", "/v1/observations", {**body, "time_s": t}, **headers
        )
        assert status == 200, answer
        ObservationAnswer.model_validate(answer)


@pytest.mark.parametrize("method,path,mode", CASES, ids=lambda x: getattr(x, "value", x))
def test_no_input_gets_a_server_error(served_schema, service_url, method, path, mode):
    operation = served_schema[path][method]

    @given(case=operation.as_strategy(generation_mode=mode))
    @settings(
        max_examples=FEWER.get(method, EXAMPLES),
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    def fuzz(case):
        auth = aim(case, service_url, method, path, mode)
        response = case.call_and_validate(base_url=service_url, headers=auth)
        if mode is not GenerationMode.POSITIVE:
            return
        tally = ACCEPTED.setdefault((method, path), [0, 0])
        tally[0] += 1
        tally[1] += response.status_code < 300
        creates = method in ("POST", "PUT") and path in ("/v1/areas", "/v1/areas/{area_id}")
        if creates and response.status_code < 300:
            made = response.json()
            decides(service_url, made["area"], made["key"])
            if method == "POST":
                send(
                    service_url, "DELETE", f"/v1/areas/{made['area']}", token=TOKEN, key=made["key"]
                )

    fuzz()


@pytest.mark.parametrize("method,path", AIMED, ids=str)
def test_positive_cases_reached_the_controller_and_were_accepted(method, path):
    sent, accepted = ACCEPTED.get((method, path), [0, 0])
    assert sent >= 5 and accepted == sent, (sent, accepted)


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
    fresh(service_url, token=TOKEN, strategy=strategy)
    t = 0.0
    for vehicles, complete, dt in steps:
        t += dt
        body = {"area": "x", "time_s": t, "complete": complete, "vehicles": vehicles}
        status, answer = send(service_url, "POST", "/v1/observations", body, token=TOKEN)
        assert status == 200, answer
        ObservationAnswer.model_validate(answer)


def test_the_service_still_answers_after_fuzzing(service_url):
    status, health = send(service_url, "GET", "/healthz", token=TOKEN)
    assert status == 200 and health["status"] == "ok"


#: An id of the batch below, as the fuzzer drew it (non-ASCII, one astral character).
DRAWN = "\x99\u00f1\U0008af4b\u00e8"
#: The batch that made ``POST /v1/observations`` negative fail now and then (caught by
#: running that case with 3,000 examples): ``vehicles`` and ``left`` one past their
#: ``maxItems`` (10,001 copies each), 2,170,335 bytes as JSON, above ``max_body_bytes``
#: (2 MiB). The service refused it unread with 413 ``body-too-large``, as it documents.
OVERSIZED_BATCH = {
    "area": DRAWN,
    "left": ["Y\u00ef\u00f0\U0008af4b"] * 10_001,
    "time_s": 1.401298464324817e-45,
    "vehicles": [
        {
            "heading_deg": 0.0,
            "id": DRAWN,
            "lane": DRAWN,
            "lane_pos_m": 0.0,
            "speed_m_s": 0.0,
            "x_m": 0.0,
            "y_m": 0.0,
            "after_next_edge": "",
        }
    ]
    * 10_001,
    "complete": False,
}
#: The same kind under 2 MiB (970,139 bytes; made, not drawn): read, then refused with 413
#: ``batch-too-large`` for its 10,001 vehicles (above ``max_vehicles_per_batch``).
LONG_BATCH = {
    "time_s": 1.0,
    "area": "x",
    "vehicles": [
        {
            "id": "a",
            "x_m": 0,
            "y_m": 0,
            "speed_m_s": 0,
            "heading_deg": 0,
            "lane": "a",
            "lane_pos_m": 0,
        }
    ]
    * 10_001,
}


def labelled_negative(operation, body: dict, too_long: tuple[str, ...]):
    """A case sending ``body``, labelled as the fuzzer labels a schema-violating one (body
    negative: ``maxItems`` broken at each of ``too_long``), so that every check judges it
    as in the fuzz. Schemathesis has no public way to label a case: this uses its internals
    (4.x), and skips, saying so, where a release has moved them."""
    try:
        from schemathesis.core.mutations import Mutation, MutationChannel, OperatorKind
        from schemathesis.core.parameters import ParameterLocation
        from schemathesis.generation.meta import (
            CaseMetadata,
            ComponentInfo,
            FuzzingPhaseData,
            GenerationInfo,
            PhaseInfo,
            TestPhase,
        )

        at = ParameterLocation.BODY
        negative = GenerationMode.NEGATIVE
        mutations = tuple(
            Mutation(
                path=(name,),
                parameter_location=at,
                schema_pointer=f"/properties/{name}",
                channel=MutationChannel.SCHEMA,
                operator=OperatorKind.NEGATE_CONSTRAINTS,
                keywords=("maxItems",),
                parameter=name,
                original_value=None,
                new_value=None,
            )
            for name in too_long
        )
        described = "\n".join(f"- violates `maxItems` at /properties/{name}" for name in too_long)
        phase = FuzzingPhaseData(described, None, at, None, mutations)
        meta = CaseMetadata(
            generation=GenerationInfo(time=0.0, mode=negative),
            components={at: ComponentInfo(mode=negative)},
            phase=PhaseInfo(name=TestPhase.FUZZING, data=phase),
        )
        return operation.Case(body=body, media_type="application/json", _meta=meta)
    except (ImportError, TypeError) as exc:  # pragma: no cover - another schemathesis
        pytest.skip(f"schemathesis {schemathesis.__version__} labels cases otherwise: {exc}")


@pytest.mark.parametrize(
    "body,too_long,code",
    [
        (OVERSIZED_BATCH, ("vehicles", "left"), "body-too-large"),
        (LONG_BATCH, ("vehicles",), "batch-too-large"),
    ],
    ids=["oversized", "long"],
)
def test_an_invalid_batch_above_the_limits_is_refused_with_413(
    served_schema, service_url, body, too_long, code
):
    """The fuzz's flake, replayed: such a batch, sent as the fuzzer sends a schema-violating
    case and judged by every check, gets 413 problem+json naming the limit (no 5xx), which
    counts as a refusal (schemathesis' defaults said "Schema-violating request accepted")."""
    operation = served_schema["/v1/observations"]["POST"]
    case = labelled_negative(operation, body, too_long)
    auth = aim(case, service_url, "POST", "/v1/observations", GenerationMode.NEGATIVE)
    response = case.call_and_validate(base_url=service_url, headers=auth)
    assert response.request.body == json.dumps(body).encode()
    assert response.status_code == 413, response.text
    assert response.headers["content-type"] == ["application/problem+json"]
    assert response.json()["code"] == code
