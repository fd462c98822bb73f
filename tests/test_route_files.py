"""Route files of ``demand.mode: routes``: ``sumo:`` paths into the installed SUMO, and the
demand period cut (real SUMO: duarouter)."""

from __future__ import annotations

import pytest

from gameplan_sumo.model.errors import ScenarioError
from gameplan_sumo.sumo.binaries import sumo_home
from gameplan_sumo.sumo.networks import resolve_network
from gameplan_sumo.sumo.routefiles import read_route_files, resolve_route_files

KUEHNE = "sumo:tools/game/kuehne/kuehne.rou.xml"


def test_a_sumo_path_names_a_route_file_shipped_with_sumo(tmp_path):
    (found,) = resolve_route_files([KUEHNE], str(tmp_path))
    assert found == (sumo_home() / "tools/game/kuehne/kuehne.rou.xml").resolve()
    with pytest.raises(ScenarioError, match="no such file"):
        resolve_route_files(["sumo:tools/game/kuehne/nothing.rou.xml"], str(tmp_path))


def test_a_sumo_route_file_counts_by_its_content_in_the_run_key():
    from gameplan_sumo.config import scenario_from_text
    from gameplan_sumo.run.identity import _route_file_digest, file_digest

    text = "schema_version: 1\nnetwork: intersection\ndemand: {mode: routes, route_files: [%s]}\n"
    scenario = scenario_from_text(text % KUEHNE)
    shipped = sumo_home() / "tools/game/kuehne/kuehne.rou.xml"
    assert _route_file_digest(scenario, KUEHNE) == file_digest(shipped)


ALL_DAY = """<routes>
  <flow id="f" begin="0" end="90000" period="10" from="E2C" to="C2N"/>
  <trip id="late" depart="500" from="S2C" to="C2W"/>
</routes>
"""


def test_only_vehicles_departing_within_the_demand_period_are_read(tmp_path):
    (tmp_path / "day.rou.xml").write_text(ALL_DAY)
    files = resolve_route_files(["day.rou.xml"], str(tmp_path))
    trips = read_route_files(files, resolve_network("intersection"), end_s=60.0)
    assert sorted(t.depart_s for t in trips) == [0, 10, 20, 30, 40, 50]
    assert len(read_route_files(files, resolve_network("intersection"), end_s=600.0)) == 61
