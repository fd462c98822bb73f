"""The user's scenario as it is: own vTypes and depart attributes, every class routed and
checked by its own permissions, bus stops reaching duarouter, a ``.sumocfg`` as a scenario."""

from __future__ import annotations

import math
import subprocess
import xml.etree.ElementTree as ET

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.config import load_scenario
from gameplan_sumo.config.bundled import package_data_dir
from gameplan_sumo.run.files import REPLAY_CONFIG, TRIPINFO
from gameplan_sumo.sumo.binaries import binary
from gameplan_sumo.sumo.networks import build_network

pytestmark = pytest.mark.sumo

ROUTES = """<routes>
  <vType id="lorry12" vClass="truck" length="12" accel="1.0" decel="4" guiShape="truck"/>
  <vType id="citybus" vClass="bus" length="12" guiShape="bus"/>
  <vType id="mycar" length="4.2" accel="2.2"/>
  <vType id="ghost" vClass="ignoring"/>
  <vehicle id="truck" type="lorry12" depart="0" departLane="0" departSpeed="5">
    <route edges="W2C C2E"/>
  </vehicle>
  <vehicle id="bus" type="citybus" depart="1" line="42">
    <route edges="W2C C2E"/>
    <stop busStop="stop1" duration="5"/>
  </vehicle>
  <trip id="car" type="mycar" depart="2" from="S2C" to="C2N"/>
  <trip id="spook" type="ghost" depart="3" from="N2C" to="C2S"/>
</routes>
"""
STOPS = """<additional>
  <busStop id="stop1" lane="W2C_0" startPos="120" endPos="140" lines="42"/>
</additional>
"""


@pytest.fixture
def user_files(tmp_path):
    (tmp_path / "mine.rou.xml").write_text(ROUTES)
    (tmp_path / "stops.add.xml").write_text(STOPS)
    return tmp_path


def _in_sumo(folder, vehicles):
    """Length, class and line of each vehicle as SUMO loaded them (the run's own inputs)."""
    import libsumo

    libsumo.start([binary("sumo"), "-c", str(folder / REPLAY_CONFIG), "--no-step-log"])
    seen = {}
    try:
        while len(seen) < len(vehicles) and libsumo.simulation.getTime() < 30:
            libsumo.simulationStep()
            for v in set(libsumo.vehicle.getIDList()) & set(vehicles) - set(seen):
                seen[v] = (
                    libsumo.vehicle.getLength(v),
                    libsumo.vehicle.getVehicleClass(v),
                    libsumo.vehicle.getLine(v),
                )
    finally:
        libsumo.close()
    return seen


def test_a_truck_and_a_bus_keep_their_own_types(simulate, user_files, scenario_file):
    scenario = scenario_file(
        "schema_version: 1\nnetwork: intersection\njunctions: [C]\nstrategy: gameplan\n"
        "duration_s: 10\ndrain_s: 90\ndemand: {mode: routes, route_files: [mine.rou.xml]}\n"
        "sumo: {options: {additional-files: stops.add.xml}}\n"
    )
    summary, out = simulate(scenario)
    table = pd.read_parquet(out / "vehicles.parquet").set_index("vehicle_id")
    assert table["vclass"].to_dict() == {
        "bus": "bus",
        "car": "passenger",
        "spook": "ignoring",
        "truck": "truck",
    }
    assert table["arrived"].all() and summary.vehicles_arrived == 4
    assert table.loc["bus", "stop_time_s"] >= 5, "the bus served its stop"
    assert table.loc["car", "driver_class"] == "conservative", "a passenger car has a driver"
    assert math.isnan(table.loc["truck", "valuation"]), "the population drives cars only"
    sumo = _in_sumo(out, ["truck", "bus", "car"])
    assert sumo["truck"][:2] == (12.0, "truck")
    assert sumo["bus"] == (12.0, "bus", "42")
    assert sumo["car"][:2] == (4.2, "passenger"), "the driver's style is on the user's type"
    trip = ET.parse(out / TRIPINFO).getroot().find("tripinfo[@id='truck']")
    assert (trip.get("departLane"), float(trip.get("departSpeed"))) == ("W2C_0", 5.0)


def test_a_sumocfg_is_a_scenario(simulate, user_files):
    net = build_network("intersection")
    (user_files / "net.net.xml").write_bytes(net.read_bytes())
    cfg = user_files / "mine.sumocfg"
    cfg.write_text(
        "<configuration><input><net-file value='net.net.xml'/>"
        "<route-files value='mine.rou.xml'/><additional-files value='stops.add.xml'/></input>"
        "<time><begin value='0'/><end value='20'/><step-length value='0.25'/></time>"
        "</configuration>"
    )
    summary, out = simulate(cfg, "drain_s=60")
    assert (summary.step_length_s, summary.duration_s, summary.demand_mode) == (0.25, 20, "routes")
    assert summary.vehicles_arrived == 4
    # in a scenario: its own keys and --set win over the .sumocfg's
    (user_files / "scn.yaml").write_text("network: mine.sumocfg\nstep_length_s: 0.5\n")
    s = load_scenario(user_files / "scn.yaml", ["duration_s=30"])
    assert (s.step_length_s, s.duration_s, s.name) == (0.5, 30, "scn")
    assert s.demand.route_files == [str(user_files / "mine.rou.xml")]


@pytest.fixture(scope="module")
def no_trucks_north(tmp_path_factory):
    """The intersection with C2N closed to trucks and S2C a bus-only road."""
    folder = tmp_path_factory.mktemp("net")
    src = package_data_dir("networks") / "intersection"
    edges = (src / "intersection.edg.xml").read_text()
    edges = edges.replace('id="C2N" from="C" to="N"', 'id="C2N" from="C" to="N" disallow="truck"')
    edges = edges.replace('id="S2C" from="S" to="C"', 'id="S2C" from="S" to="C" allow="bus"')
    (folder / "e.edg.xml").write_text(edges)
    net = folder / "closed.net.xml"
    subprocess.run(
        [
            binary("netconvert"),
            "--node-files",
            str(src / "right_before_left.nod.xml"),
            "--edge-files",
            str(folder / "e.edg.xml"),
            "--no-turnarounds",
            "true",
            "-o",
            str(net),
        ],
        check=True,
        capture_output=True,
    )
    return net


@pytest.mark.parametrize(
    "vehicle",
    [
        '<vehicle id="lorry" type="t" depart="0"><route edges="W2C C2N"/></vehicle>',
        '<trip id="lorry" type="t" depart="0" from="W2C" to="C2N"/>',
        '<flow id="lorry" type="t" begin="0" end="9" number="2" from="W2C" to="C2N"/>',
    ],
)
def test_validate_rejects_a_route_the_class_may_not_use(no_trucks_north, tmp_path, vehicle):
    (tmp_path / "r.rou.xml").write_text(f'<routes><vType id="t" vClass="truck"/>{vehicle}</routes>')
    (tmp_path / "s.yaml").write_text(
        f"network: {no_trucks_north}\ndemand: {{mode: routes, route_files: [r.rou.xml]}}\n"
    )
    result = CliRunner().invoke(main, ["validate", str(tmp_path / "s.yaml")])
    assert result.exit_code == 2, result.output
    assert "vehicle 'lorry' (vClass truck) may not use edge 'C2N'" in result.output


def test_a_bus_and_an_ignoring_vehicle_insert_on_a_bus_road(simulate, no_trucks_north, tmp_path):
    (tmp_path / "r.rou.xml").write_text(
        '<routes><vType id="b" vClass="bus"/><vType id="g" vClass="ignoring"/>'
        '<vehicle id="bus" type="b" depart="0" line="7"><route edges="S2C C2N"/></vehicle>'
        '<trip id="ghost" type="g" depart="1" from="S2C" to="C2E"/>'
        '<trip id="car" depart="2" from="W2C" to="C2E"/></routes>'
    )
    (tmp_path / "s.yaml").write_text(
        f"network: {no_trucks_north}\nduration_s: 5\ndrain_s: 60\n"
        "demand: {mode: routes, route_files: [r.rou.xml]}\n"
    )
    summary, _ = simulate(tmp_path / "s.yaml")
    assert summary.vehicles_departed == summary.vehicles_arrived == 3
    (tmp_path / "r.rou.xml").write_text(
        '<routes><trip id="car" depart="2" from="S2C" to="C2E"/></routes>'
    )
    result = CliRunner().invoke(main, ["validate", str(tmp_path / "s.yaml")])
    assert result.exit_code == 2 and "vehicle 'car' (vClass passenger)" in result.output
