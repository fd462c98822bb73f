"""Paths (issue 22): a scenario name is one safe folder name, file errors name the path
(exit 2), a taken port is a one-line error, YAML's ``.inf`` is passed and shown as such."""

from __future__ import annotations

import os
import socket
import subprocess
import sys

import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.config.loading import load_scenario
from gameplan_sumo.config.sweep_file import RunSpec, describe, yaml_text
from gameplan_sumo.model.errors import ScenarioError

from .conftest import ROOT


def invoke(*args: object):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.mark.parametrize(
    "name", ["../../x", "/abs/x", "a" * 300, ".hidden", "a\\b", "", "x\ny", "c:x"]
)
def test_unsafe_scenario_names_are_refused(tmp_path, name):
    with pytest.raises(ScenarioError, match=r"name: .* one folder under results/"):
        load_scenario("intersection", [f"name={name!r}" if name else "name=''"])


def test_an_unsafe_name_stops_a_run_before_anything_is_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = invoke("run", "intersection", "--set", "name=../../escape")
    assert result.exit_code == 2 and "name: '../../escape' contains '/'" in result.output
    assert not list(tmp_path.iterdir()) and not (tmp_path.parent.parent / "escape").exists()


def test_safe_names_pass():
    assert load_scenario("intersection", ["name=my crossing-2.v1"]).name == "my crossing-2.v1"


def test_a_folder_as_network_names_it(tmp_path):
    folder = tmp_path / "city.net.xml"
    folder.mkdir()
    result = invoke("validate", "intersection", "--set", f"network={folder}")
    assert result.exit_code == 2
    assert f"network: {folder} is a folder, not a file" in result.output


def test_inf_reads_back_as_inf_and_is_shown_as_yaml_spells_it():
    assert yaml_text(float("inf")) == ".inf" and yaml_text({"a": float("-inf")}) == '{"a": -.inf}'
    spec = RunSpec("k", "intersection", {"drain_s": float("inf")}, 1)
    with pytest.raises(ScenarioError, match=r"drain_s: must be a finite number, got inf"):
        load_scenario("intersection", spec.overrides())
    assert describe({"drain_s": float("inf"), "demand.veh_per_hour": {"N": 1}}) == (
        "drain_s=.inf, demand.veh_per_hour={N: 1}"
    )


def test_serve_on_a_taken_port_is_one_line_exit_2():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = subprocess.run(
            [sys.executable, "-m", "gameplan_sumo.cli", "serve", "--port", str(port)],
            capture_output=True,
            text=True,
            timeout=60,
            env={**os.environ, "PYTHONPATH": str(ROOT)},
        )
    assert proc.returncode == 2
    assert proc.stderr == (
        f"error: --port {port}: 127.0.0.1:{port} is in use (another server runs there?); "
        "give another --port or --host\n"
    )
