"""Any network: junction selection on mixed types, removing signals, a plain grid, and
don't-block-the-box against spillback (real SUMO, netgenerate / netconvert from the wheels)."""

from __future__ import annotations

import subprocess

import pandas as pd
import pytest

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
    summary, _ = simulate(scenario, "strategy=gameplan")
    assert summary.vehicles_departed > 20 and summary.collisions == 0
    assert summary.vehicles_arrived == summary.vehicles_departed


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
