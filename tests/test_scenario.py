"""Scenario schema: defaults, overrides and every kind of bad input (pure, no SUMO)."""

from __future__ import annotations

import pytest

from gameplan_sumo.config import load_scenario, scenario_from_text
from gameplan_sumo.config.units import parse_speed
from gameplan_sumo.model.errors import ScenarioError

from .conftest import SCENARIOS

MINIMAL = "schema_version: 1\nnetwork: intersection\n"


@pytest.mark.parametrize("name", ["intersection", "roundabout", "merge"])
def test_bundled_scenarios_load(name):
    s = load_scenario(SCENARIOS / f"{name}.yaml")
    assert s.name == name
    assert s.strategy == "sumo"
    assert s.drivers.aggressive_share == pytest.approx(0.33)


def test_defaults_fill_in():
    s = scenario_from_text(MINIMAL)
    assert s.junctions == "auto"
    assert s.step_length_s == 0.5
    assert s.demand.mode == "flow"
    assert s.deadlock_standstill_s == 30.0
    assert s.speed_limit_m_s is None


def test_overrides_reach_nested_fields_and_parse_yaml_values():
    s = scenario_from_text(
        MINIMAL,
        [
            "drivers.aggressive_share=0.5",
            "demand.mode=episode",
            "junctions=[C]",
            "speed_limit=45mph",
            "sumo.options.threads=1",
        ],
    )
    assert s.drivers.aggressive_share == 0.5
    assert s.demand.mode == "episode"
    assert s.deadlock_standstill_s == 10.0
    assert s.junctions == ["C"]
    assert s.speed_limit_m_s == pytest.approx(20.1168)
    assert s.sumo.options == {"threads": 1}


def test_per_approach_flows_as_mapping():
    s = scenario_from_text(MINIMAL + "demand:\n  veh_per_hour: {main_in: 1200, ramp: 400}\n")
    assert s.demand.veh_per_hour == {"main_in": 1200.0, "ramp": 400.0}


@pytest.mark.parametrize(
    ("text", "overrides", "key", "words"),
    [
        (MINIMAL + "colour: red\n", [], "colour", "unknown key"),
        (
            MINIMAL + "drivers:\n  agressive_share: 0.3\n",
            [],
            "drivers.agressive_share",
            "unknown key",
        ),
        (MINIMAL, ["demand.veh_per_hr=3"], "demand.veh_per_hr", "unknown key"),
        (MINIMAL + "seed: one\n", [], "seed", "expected an integer"),
        (MINIMAL + "duration_s: [1]\n", [], "duration_s", "expected a number"),
        (MINIMAL + "demand:\n  veh_per_hour: -5\n", [], "demand.veh_per_hour", ">= 0"),
        (MINIMAL + "demand:\n  veh_per_hour: {N2C: -1}\n", [], "demand.veh_per_hour.N2C", ">= 0"),
        (MINIMAL + "demand:\n  mode: platoon\n", [], "demand.mode", "one of"),
        (MINIMAL + "drivers:\n  aggressive_share: 1.5\n", [], "drivers.aggressive_share", "[0, 1]"),
        (MINIMAL, ["drivers.aggressive_share=-0.1"], "drivers.aggressive_share", "[0, 1]"),
        (MINIMAL + "drivers:\n  aggressive_count: -1\n", [], "drivers.aggressive_count", ">= 0"),
        (
            MINIMAL
            + "demand: {mode: episode, episode_vehicles: 4}\ndrivers: {aggressive_count: 5}\n",
            [],
            "drivers.aggressive_count",
            "only 4 vehicles in one",
        ),
        (MINIMAL + "speed_limit: 45 furlongs\n", [], "speed_limit", "unknown speed unit"),
        (MINIMAL + "speed_limit: -3\n", [], "speed_limit", "> 0"),
        (MINIMAL + "step_length_s: 2\n", [], "step_length_s", "(0, 1]"),
        (MINIMAL + "strategy: telepathy\n", [], "strategy", "unknown strategy"),
        ("network: intersection\nschema_version: 7\n", [], "schema_version", "schema 1"),
        ("schema_version: 1\n", [], "network", "required"),
        (MINIMAL + "junctions: []\n", [], "junctions", "at least one"),
        (MINIMAL + "signals: stop_signs\n", [], "signals", "allway_stop"),
        (
            MINIMAL + "signals: allway_stop\nsignal_removal_type: right_before_left\n",
            [],
            "signal_removal_type",
            "use signals: remove",
        ),
        (MINIMAL + "sumo:\n  options: {--end: 5}\n", [], "sumo.options.--end", "without dashes"),
        (MINIMAL + "demand: 5\n", [], "demand", "expected a section"),
        (MINIMAL, ["behavior.profile=astrology"], "behavior.profile", "unknown profile"),
        (MINIMAL, ["behavior.radius_m=0"], "behavior.radius_m", "> 0"),
        (MINIMAL, ["behavior.window_s=0.5"], "behavior.window_s", "two steps"),
        (MINIMAL, ["behavior.weights.honking=1"], "behavior.weights.honking", "unknown indicator"),
        (MINIMAL, ["behavior.scales.weaving=0"], "behavior.scales.weaving", "> 0"),
        (MINIMAL, ["behavior.weights.weaving=-1"], "behavior.weights.weaving", ">= 0"),
    ],
)
def test_bad_input_names_the_key(text, overrides, key, words):
    with pytest.raises(ScenarioError) as err:
        scenario_from_text(text, overrides)
    message = str(err.value)
    assert message.startswith(f"{key}:"), message
    assert words in message
    assert "\n" not in message


def test_error_points_at_the_line(scenario_file):
    path = scenario_file(MINIMAL + "drivers:\n  aggressive_share: 2\n")
    with pytest.raises(
        ScenarioError, match=r"scn\.yaml: drivers\.aggressive_share: .* \(line 4\)$"
    ):
        load_scenario(path)


def test_broken_yaml_and_missing_file(scenario_file, tmp_path):
    with pytest.raises(ScenarioError, match=r"not valid YAML \(line 2\)"):
        load_scenario(scenario_file("network: x\n  bad: [indent\n"))
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "absent.yaml")


def test_bad_override_syntax():
    with pytest.raises(ScenarioError, match="expected key=value"):
        scenario_from_text(MINIMAL, ["seed"])
    with pytest.raises(ScenarioError, match="not a section"):
        scenario_from_text(MINIMAL, ["network.x=1"])


@pytest.mark.parametrize(
    ("text", "m_s"),
    [(13.9, 13.9), ("45mph", 20.1168), ("50 km/h", 13.8889), ("10", 10.0), ("12.5m/s", 12.5)],
)
def test_parse_speed(text, m_s):
    assert parse_speed(text) == pytest.approx(m_s, rel=1e-4)


def test_an_overridden_key_is_blamed_on_the_override(scenario_file):
    path = scenario_file(MINIMAL + "seed: 3\n")
    with pytest.raises(ScenarioError, match=r"seed: must be >= 0, got -1 \(set by an override\)$"):
        load_scenario(path, ["seed=-1"])
