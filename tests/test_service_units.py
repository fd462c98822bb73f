"""The service's pure parts, in process: the JSON shapes round-trip the package's own
objects exactly, the client refuses a run whose random stream it cannot reproduce, the
settings file is checked, and the service imports nothing of the run, the study, the
simulated drivers or SUMO."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys

import numpy as np
import pytest
from pydantic import ValidationError

from gameplan_sumo.behavior import BehaviorConfig
from gameplan_sumo.config import load_scenario
from gameplan_sumo.config.checks import check_values
from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.events import AuctionHeld, JunctionEntry, VehicleReleased
from gameplan_sumo.model.commands import HoldAtStopLine, Release, SetSpeed, SetSpeedMode, SpeedMode
from gameplan_sumo.model.errors import ScenarioError
from gameplan_sumo.model.ranges import RANGES
from gameplan_sumo.model.seeds import SeedPlan
from gameplan_sumo.service import wire
from gameplan_sumo.service.remote import ServiceControllerFactory
from gameplan_sumo.service.schema import Registration
from gameplan_sumo.service.sections import CHOICES
from gameplan_sumo.service.server import is_loopback
from gameplan_sumo.service.settings import load_settings

from .conftest import make_snapshot


def test_commands_round_trip():
    commands = [
        HoldAtStopLine("v", "W2C", 1, 0.1 + 0.2),
        Release("v"),
        SetSpeed("v", -1.0),
        SetSpeedMode("v", SpeedMode.released()),
    ]
    assert [wire.command_from_json(wire.command_to_json(c)) for c in commands] == commands


def test_events_round_trip():
    auction = AuctionHeld(
        3, "C", 1.5, "gameplan", True, ("a", "b"), (0.3, 0.1), (1.0, 0.5), (0.1, 0.0), ()
    )
    assert wire.auction_from_json(wire.event_to_json(auction)) == auction
    release = VehicleReleased(3, "C", "a", 2.0, False)
    assert wire.release_from_json(wire.event_to_json(release)) == release
    entry = JunctionEntry("C", "a", "released", 2.0, 1.0)
    assert wire.entry_from_json(wire.event_to_json(entry)) == entry


def test_snapshot_floats_survive_json_exactly():
    import json

    snap = make_snapshot(0.5, [("a", "W2C_0", 1 / 3, np.pi), ("b", "N2C_1", 2**-40, 0.0)])
    records = json.loads(json.dumps(wire.snapshot_to_vehicles(snap)))
    assert [r["lane_pos_m"] for r in records] == snap.lane_pos_m.tolist()
    assert [r["speed_m_s"] for r in records] == snap.speed_m_s.tolist()


def test_client_refuses_a_stream_it_cannot_reproduce():
    class Context:
        rng = SeedPlan(7).rng("control")

    with pytest.raises(ValueError, match="control stream"):
        ServiceControllerFactory("http://127.0.0.1:1", seed=8)("gameplan", Context())
    assert ServiceControllerFactory("http://127.0.0.1:1", seed=7)("sumo", Context()) is None


def test_settings_file_is_checked(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("max_vehicles_per_batch: 10\nnet_dirs: [/tmp]\n")
    assert load_settings(path).max_vehicles_per_batch == 10
    path.write_text("max_vehicles_per_batch: 0\n")
    with pytest.raises(ScenarioError, match="max_vehicles_per_batch"):
        load_settings(path)
    path.write_text("colour: red\n")
    with pytest.raises(ScenarioError, match="colour"):
        load_settings(path)


def test_loopback_addresses():
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("example.org")


def test_service_imports_no_run_study_drivers_or_sumo():
    code = (
        "import sys\n"
        "import gameplan_sumo.service.app, gameplan_sumo.service.client\n"
        "bad = ('gameplan_sumo.run', 'gameplan_sumo.study', 'gameplan_sumo.drivers',\n"
        "       'gameplan_sumo.sumo', 'libsumo', 'traci', 'sumolib')\n"
        "loaded = sorted(m for m in sys.modules if m.startswith(bad))\n"
        "assert not loaded, loaded\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


BASE = load_scenario("intersection")


def _numeric(config_class) -> list[str]:
    defaults = config_class()
    return [
        f.name
        for f in dataclasses.fields(config_class)
        if isinstance(getattr(defaults, f.name), int | float | dict)
        and not isinstance(getattr(defaults, f.name), bool)
    ]


SECTIONS = {"control": ControlConfig, "behavior": BehaviorConfig}


def test_every_numeric_setting_has_one_range():
    for section, config_class in SECTIONS.items():
        assert sorted(_numeric(config_class)) == sorted(RANGES[section]), section


@pytest.mark.parametrize(
    "section,name", [(s, n) for s, ranges in RANGES.items() for n in ranges], ids=str
)
def test_service_and_scenario_checks_refuse_the_same_values(section, name):
    """Just below the lower bound (or above the upper one): refused by the scenario checks
    and by the service's schema alike, naming the same key."""
    bounds = RANGES[section][name]
    low = bounds.get("gt", bounds.get("ge"))
    for bad in (low - 1 if "ge" in bounds else low, bounds["le"] * 2 + 1):
        value = {"weaving": float(bad)} if name in ("weights", "scales") else bad
        if isinstance(getattr(SECTIONS[section](), name), int):
            value = int(bad)
        key = f"{section}.{name}" + (".weaving" if isinstance(value, dict) else "")
        with pytest.raises(ScenarioError, match=re.escape(key)):
            check_values(dataclasses.replace(BASE, **{section: _with(section, name, value)}))
        with pytest.raises(ValidationError) as refused:
            Registration.model_validate({section: {name: value}})
        assert ".".join(map(str, refused.value.errors()[0]["loc"])) == key


@pytest.mark.parametrize("section,name", [(s, n) for s, c in CHOICES.items() for n in c], ids=str)
def test_service_and_scenario_checks_take_the_same_choices(section, name):
    """A text setting with choices (profile, bid memory): every choice the scenario checks
    take is taken by the service's schema, and a value neither takes is refused by both,
    naming the same key."""
    key = f"{section}.{name}"
    for good in CHOICES[section][name]():
        check_values(dataclasses.replace(BASE, **{section: _with(section, name, good)}))
        Registration.model_validate({section: {name: good}})
    with pytest.raises(ScenarioError, match=re.escape(key)):
        check_values(dataclasses.replace(BASE, **{section: _with(section, name, "nope")}))
    with pytest.raises(ValidationError) as refused:
        Registration.model_validate({section: {name: "nope"}})
    assert ".".join(map(str, refused.value.errors()[0]["loc"])) == key


def test_the_seed_has_the_scenario_checks_range():
    """Found by the fuzzer: a seed bound of 2**63 - 1 is served as a float, and a seed
    drawn at it (9223372036854776000) was refused."""
    from gameplan_sumo.config.checks import MAX_SEED
    from gameplan_sumo.service import schema

    assert schema.MAX_SEED == MAX_SEED
    Registration.model_validate({"seed": MAX_SEED})
    with pytest.raises(ValidationError, match="seed"):
        Registration.model_validate({"seed": MAX_SEED + 1})


def test_the_served_document_bounds_fields_by_the_servers_limits():
    """A schema-valid request is one this server takes: its cost limits are the bounds."""
    from gameplan_sumo.service.app import create_app
    from gameplan_sumo.service.settings import ServiceSettings

    limits = ServiceSettings(max_radius_m=40.0, max_vehicles_per_batch=300)
    schemas = create_app(limits).openapi()["components"]["schemas"]
    assert schemas["BehaviorSettings"]["properties"]["radius_m"]["maximum"] == 40.0
    assert schemas["ObservationBatch"]["properties"]["vehicles"]["maxItems"] == 300


def _with(section, name, value):
    return dataclasses.replace(getattr(BASE, section), **{name: value})


def test_openapi_describes_every_field_and_the_security_schemes():
    from gameplan_sumo.service.app import create_app

    doc = create_app(token="t" * 16).openapi()
    bare = [
        f"{name}.{field}"
        for name, schema in doc["components"]["schemas"].items()
        for field, spec in schema.get("properties", {}).items()
        if not spec.get("description")
    ]
    assert bare == []
    raw = re.findall(r'"(?:ge|gt|le|lt)": ', json.dumps(doc))  # pydantic's names, no JSON Schema
    assert raw == []
    schemes = doc["components"]["securitySchemes"]
    assert schemes["HTTPBearer"]["scheme"] == "bearer" and schemes["APIKeyHeader"]["in"] == "header"
    observe = doc["paths"]["/v1/observations"]["post"]
    assert {"HTTPBearer": []} in observe["security"] and "401" in observe["responses"]


def test_the_area_a_batch_names_first_is_read_without_the_rest():
    from gameplan_sumo.service.parsing import area_named

    assert area_named(b'{"area": "x\\"y", "time_s": 1}') == 'x"y'
    assert area_named(b'{"time_s": 1, "area": "x"}') is None  # then the whole batch is read
    assert area_named(b'{"vehicles": [{"area": "victim"}], "area": "x"}') is None


def test_an_area_refuses_a_batch_naming_another():
    from gameplan_sumo.service.building import build_area
    from gameplan_sumo.service.errors import ServiceError
    from gameplan_sumo.service.settings import ServiceSettings

    from .test_service import registration

    area = build_area(Registration.model_validate(registration()), "x", ServiceSettings(), None)
    body = b'{"area": "x", "time_s": 1, "vehicles": [], "area": "other"}'  # the last one counts
    with pytest.raises(ServiceError) as refused:
        area.observe_body(body, 10)
    assert (refused.value.status, refused.value.field) == (422, "area")
