"""Any network: junction selection on mixed types, removing signals, a plain grid, and
don't-block-the-box against spillback (real SUMO, netgenerate / netconvert from the wheels)."""

from __future__ import annotations

import subprocess

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.model.errors import ScenarioError
from gameplan_sumo.sumo.binaries import binary
from gameplan_sumo.sumo.netread import load_network_model, read_sumo_net
from gameplan_sumo.sumo.signals import signalized_junctions, without_signals

pytestmark = pytest.mark.sumo


def netgenerate(path, *options):
    cmd = [binary("netgenerate"), "--grid", "--grid.length", "120", "--seed", "1", *options]
    subprocess.run([*cmd, "-o", str(path)], check=True, capture_output=True)
    return path


@pytest.fixture(scope="module")
def mixed_net(tmp_path_factory):
    """A plain 3x3 right_before_left grid (no entry arms, turnarounds on) with a signal at B1."""
    path = tmp_path_factory.mktemp("mixed") / "mixed.net.xml"
    return netgenerate(
        path,
        "--grid.number",
        "3",
        "--default-junction-type",
        "right_before_left",
        "--tls.set",
        "B1",
    )


def test_auto_controls_unsignalized_junctions_with_conflicts_and_says_why_not_the_rest(mixed_net):
    model = load_network_model(mixed_net)
    assert sorted(model.junctions) == ["A1", "B0", "B2", "C1"]
    assert model.skipped_junctions["B1"].startswith("signalized")
    assert all(model.skipped_junctions[c] == "no conflicting movements" for c in ("A0", "C2"))
    with pytest.raises(ScenarioError, match="junctions: 'B1' cannot be controlled: signalized"):
        load_network_model(mixed_net, ["B1"])


def test_a_plain_grid_has_demand_everywhere(mixed_net):
    model = load_network_model(mixed_net)
    assert len(model.source_edges) == len(model.sink_edges) == 24, "no fringe: every edge"
    route = model.route(model.source_edges[0], model.sink_edges[-1])
    assert route and all(b in model.successors[a] for a, b in zip(route, route[1:], strict=False))


def test_removing_a_signal_converts_a_copy_and_puts_the_junction_under_control(mixed_net):
    before = mixed_net.read_bytes()
    converted = without_signals(mixed_net, ["B1"])
    assert converted != mixed_net and mixed_net.read_bytes() == before, "never in place"
    assert signalized_junctions(converted) == []
    node = read_sumo_net(converted).getNode("B1")
    assert node.getType() == "priority"
    assert "B1" in load_network_model(converted).junctions
    assert without_signals(mixed_net, "remove") == converted, "cached, same content"
    assert without_signals(mixed_net, "keep") == mixed_net
    with pytest.raises(ScenarioError, match="signals: 'A1' is not a signalized junction"):
        without_signals(mixed_net, ["A1"])


def test_gameplan_on_a_plain_grid(simulate, mixed_net, scenario_file):
    scenario = scenario_file(
        f"schema_version: 1\nnetwork: {mixed_net}\nduration_s: 300\n"
        "demand: {veh_per_hour: 20}\ndrivers: {aggressive_share: 0.33}\n"
    )
    summary, out = simulate(scenario, "strategy=gameplan")
    assert summary.vehicles_departed > 20 and summary.collisions == 0
    assert summary.vehicles_arrived == summary.vehicles_departed
    table = pd.read_parquet(out / "junctions.parquet").set_index("junction")
    assert set(table.index) == {"A1", "B0", "B2", "C1", "A0", "A2", "B1", "C0", "C2"}
    assert table.loc["A1", "control"] == "controlled: gameplan" and table.loc["A1", "auctions"] > 0
    assert table.loc["B1", "control"].startswith("left to SUMO: signalized")
    assert table.loc[["A1", "B0", "B2", "C1"], "crossings"].sum() > 0
    assert (table["conflicts"] >= 0).all(), "serious SSM conflicts counted per junction"
    assert table.loc["A1", "gridlocks"] == 0 and pd.isna(table.loc["B1", "gridlocks"])
    # the map of the run, coloured by a junction metric and by an edge measure
    for metric in ("mean_wait_s", "timeLoss"):
        result = CliRunner().invoke(main, ["map", str(out), "--metric", metric])
        assert result.exit_code == 0, result.output
        assert (out / f"map_{metric}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = CliRunner().invoke(main, ["map", str(out), "--metric", "speediness"])
    assert bad.exit_code == 2 and "metric: unknown 'speediness'" in bad.output


SPILLBACK = """<routes>
  <vType id="car" sigma="0"/>
  <route id="blocked" edges="W2C C2E"/>
  <vehicle id="blocker0" type="car" route="blocked" depart="0" departLane="0">
    <stop lane="C2E_0" endPos="3" duration="150"/></vehicle>
  <vehicle id="blocker1" type="car" route="blocked" depart="0" departLane="1">
    <stop lane="C2E_1" endPos="3" duration="150"/></vehicle>
  <vehicle id="w1" type="car" depart="12" departLane="0"><route edges="W2C C2E"/></vehicle>
  <vehicle id="n1" type="car" depart="30" departLane="0"><route edges="N2C C2S"/></vehicle>
  <vehicle id="n2" type="car" depart="34" departLane="0"><route edges="N2C C2S"/></vehicle>
  <vehicle id="n3" type="car" depart="38" departLane="0"><route edges="N2C C2S"/></vehicle>
</routes>
"""


@pytest.mark.parametrize(("exit_room_m", "through_by_s"), [(12.5, 75.0), (0.0, None)])
def test_dont_block_the_box_keeps_cross_traffic_moving(
    simulate, tmp_path, exit_room_m, through_by_s
):
    """The exit C2E is blocked by parked cars; w1 wants it, n1-n3 cross its path N->S. Released
    into the blocked exit, w1 would stand in the box (or hold its turn there) and the N->S cars
    would wait for the watchdog; kept back, it lets them through."""
    routes = tmp_path / "spill.rou.xml"
    routes.write_text(SPILLBACK)
    summary, out = simulate(
        "intersection",
        "strategy=gameplan",
        "demand.veh_per_hour=0",
        "duration_s=200",
        "drain_s=100",
        f"control.exit_room_m={exit_room_m}",
        f"sumo.options.route-files=routes.rou.xml,{routes}",
    )
    arrival = pd.read_parquet(out / "vehicles.parquet").set_index("vehicle_id")["arrival_s"]
    last_through = arrival[["n1", "n2", "n3"]].max()
    assert summary.collisions == 0 and arrival.notna().all()
    if through_by_s is not None:
        assert last_through < through_by_s
    else:
        assert last_through > 90.0, "without the guard the crossing traffic waits"


SHORT_NODES = """<nodes>
  <node id="W" x="-300" y="0"/> <node id="P" x="-1" y="0" type="priority"/>
  <node id="J" x="0" y="0" type="right_before_left"/> <node id="E" x="300" y="0"/>
  <node id="N" x="0" y="300"/> <node id="S" x="0" y="-300"/>
</nodes>
"""
SHORT_EDGES = """<edges>
  <edge id="WP" from="W" to="P" numLanes="1" speed="13.9"/>
  <edge id="PJ" from="P" to="J" numLanes="1" speed="13.9"/>
  <edge id="JE" from="J" to="E" numLanes="1" speed="13.9"/>
  <edge id="NJ" from="N" to="J" numLanes="1" speed="13.9"/>
  <edge id="JS" from="J" to="S" numLanes="1" speed="13.9"/>
</edges>
"""


def test_a_short_approach_is_held_on_the_lane_before_it(simulate, tmp_path, scenario_file):
    """J's west approach is 1 m long, too short to stop on: its vehicles are held at the end
    of the lane that feeds it (an earlier edge of their route), so no hold is refused and
    nothing conflicting is released while they come (a refused hold would make the vehicle
    an uncontrolled arrival instead: tests/test_control.py)."""
    (tmp_path / "s.nod.xml").write_text(SHORT_NODES)
    (tmp_path / "s.edg.xml").write_text(SHORT_EDGES)
    net = tmp_path / "short.net.xml"
    cmd = [
        binary("netconvert"),
        "-n",
        str(tmp_path / "s.nod.xml"),
        "-e",
        str(tmp_path / "s.edg.xml"),
    ]
    subprocess.run([*cmd, "-o", str(net)], check=True, capture_output=True)
    model = load_network_model(net)
    assert [(f.lane, f.feeds, f.via_node) for f in model.junctions["J"].feeders] == [
        ("WP_0", "PJ_0", "P")
    ]
    scenario = scenario_file(
        f"schema_version: 1\nnetwork: {net}\nstrategy: gameplan\nduration_s: 600\n"
        "demand: {veh_per_hour: 400}\ndrivers: {aggressive_share: 0.33}\n"
    )
    summary, out = simulate(scenario)
    assert summary.junctions == ["J"]
    assert summary.control.refused_commands == 0 and summary.collisions == 0
    assert summary.vehicles_arrived == summary.vehicles_departed > 80
    table = pd.read_parquet(out / "vehicles.parquet")
    west = table[table["approach"] == "WP"]
    assert (west["stop_time_s"] > 0).any(), "west vehicles were held, on WP"


USER_ROUTES = """<routes>
  <vType id="myCar" length="4.5"/>
  <route id="r1" edges="W2C C2E"/>
  <vehicle id="a" type="myCar" route="r1" depart="3"/>
  <trip id="c" depart="7" from="S2C" to="C2W"/>
  <flow id="f" begin="0" end="120" vehsPerHour="360" from="E2C" to="C2N"/>
</routes>
"""


def test_a_users_route_file_gets_drivers_for_every_vehicle(simulate, tmp_path, scenario_file):
    (tmp_path / "mine.rou.xml").write_text(USER_ROUTES)
    scenario = scenario_file(
        "schema_version: 1\nnetwork: intersection\njunctions: [C]\nstrategy: gameplan\n"
        "duration_s: 120\ndemand: {mode: routes, route_files: [mine.rou.xml]}\n"
        "drivers: {aggressive_share: 0.5}\n"
    )
    summary, out = simulate(scenario)
    table = pd.read_parquet(out / "vehicles.parquet")
    assert sorted(table["vehicle_id"])[:2] == ["a", "c"] and len(table) == 2 + 12
    assert table["valuation"].notna().all() and table["driver_class"].notna().all()
    assert summary.vehicles_arrived == summary.vehicles_departed == 14
    assert summary.control.welfare_efficiency is None or summary.control.welfare_efficiency <= 1
