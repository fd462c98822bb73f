"""The gameplan-sumo command: bad input exits 2 with one line and writes nothing."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.sumo.networks import BUNDLED

from .conftest import SCENARIOS

pytestmark = pytest.mark.sumo


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.mark.parametrize("name", ["intersection", "roundabout", "merge"])
def test_validate_bundled_scenarios(name):
    result = invoke("validate", SCENARIOS / f"{name}.yaml")
    assert result.exit_code == 0, result.output
    assert result.output.startswith(f"ok: {name}")


def test_bundled_scenario_by_name_and_show():
    result = invoke("show", "merge", "--set", "seed=9")
    assert result.exit_code == 0
    assert json.loads(result.output)["seed"] == 9


def test_run_writes_results(tmp_path):
    out = tmp_path / "res"
    result = invoke(
        "run",
        SCENARIOS / "merge.yaml",
        "--seed",
        3,
        "--set",
        "duration_s=120",
        "--out",
        out,
        "--quiet",
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 3 and summary["strategy"] == "sumo"
    assert result.output.strip().endswith("summary.json")


def _bad(tmp_path, *args):
    out = tmp_path / "never"
    result = invoke("run", *args, "--out", out)
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.output
    assert not out.exists(), "bad input must not write anything"
    return lines[0]


def test_bad_key_exits_2_before_anything_runs(tmp_path):
    line = _bad(tmp_path, SCENARIOS / "intersection.yaml", "--set", "drivers.aggressive_share=3")
    assert "drivers.aggressive_share" in line


def test_missing_network_file(tmp_path, scenario_file):
    path = scenario_file("schema_version: 1\nnetwork: nowhere/city.net.xml\n")
    assert "network: 'nowhere/city.net.xml' is neither" in _bad(tmp_path, path)


def test_corrupt_network_file(tmp_path, scenario_file):
    (tmp_path / "bad.net.xml").write_text("<net><edge")
    path = scenario_file("schema_version: 1\nnetwork: bad.net.xml\n")
    assert "network: cannot read" in _bad(tmp_path, path)


def test_network_without_the_named_junction(tmp_path):
    line = _bad(tmp_path, SCENARIOS / "merge.yaml", "--set", "junctions=[C]")
    assert "junctions: network merge.net.xml has no junction 'C'" in line


def test_flow_on_an_edge_that_is_no_approach(tmp_path):
    line = _bad(tmp_path, SCENARIOS / "merge.yaml", "--set", "demand.veh_per_hour.main_out=100")
    assert "demand.veh_per_hour.main_out: not an approach" in line


def test_bad_sumo_option_is_a_clear_message(tmp_path):
    line = _bad(tmp_path, SCENARIOS / "merge.yaml", "--set", "sumo.options.no-such-option=1")
    assert line.startswith("error: sumo.options.no-such-option: SUMO rejects")


def test_user_network_path_relative_to_the_scenario(tmp_path, scenario_file):
    result = invoke("networks", "build", "merge", "--out", tmp_path / "nets")
    assert result.exit_code == 0
    path = scenario_file("schema_version: 1\nnetwork: nets/merge.net.xml\nduration_s: 60\n")
    result = invoke("validate", path)
    assert result.exit_code == 0, result.output
    assert "junctions Z" in result.output


def test_networks_list_and_build_all(tmp_path):
    assert "roundabout" in invoke("networks", "list").output
    result = invoke("networks", "build", "--out", tmp_path)
    assert result.exit_code == 0
    assert len(list(tmp_path.glob("*.net.xml"))) == len(BUNDLED)
