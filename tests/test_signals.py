"""Today's signals as the baseline (real SUMO): a network with nothing to control runs,
``signals: actuated`` and ``allway_stop`` build the networks they name, compare varies the
signals, and the total delay counts vehicles that never got in."""

from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.run.summary import total_delay_veh_h
from gameplan_sumo.sumo.binaries import binary
from gameplan_sumo.sumo.netread import load_network_model, read_sumo_net
from gameplan_sumo.sumo.networks import NETCONVERT_OPTIONS
from gameplan_sumo.sumo.signals import apply_signals, frozen_signals, netconvert_failure

pytestmark = pytest.mark.sumo

ROOT = Path(__file__).resolve().parent.parent
#: A short, light run on the signalized crossing (about 40 vehicles).
SCENARIO = "schema_version: 1\nname: cross-tl\nnetwork: {net}\nduration_s: 120\ndrain_s: 60\n"


@pytest.fixture(scope="module")
def signal_net(tmp_path_factory) -> Path:
    """The bundled 4-way crossing with a traffic light at C (netconvert's static program)."""
    folder = tmp_path_factory.mktemp("signals")
    source = (ROOT / "networks/intersection/right_before_left.nod.xml").read_text()
    nodes = folder / "tl.nod.xml"
    nodes.write_text(source.replace('type="right_before_left"', 'type="traffic_light"'))
    net = folder / "cross_tl.net.xml"
    edges = ROOT / "networks/intersection/intersection.edg.xml"
    cmd = [binary("netconvert"), "--node-files", str(nodes), "--edge-files", str(edges)]
    subprocess.run([*cmd, *NETCONVERT_OPTIONS, "-o", str(net)], check=True, capture_output=True)
    return net


@pytest.fixture
def scenario(signal_net, scenario_file):
    return scenario_file(SCENARIO.format(net=signal_net))


def test_kept_signals_leave_nothing_to_control_and_gameplan_runs(scenario, tmp_path):
    out = tmp_path / "run"
    args = ["run", str(scenario), "--strategy", "gameplan", "--quiet", "--out", str(out)]
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    assert "note: network: cross_tl.net.xml has no junction the controller" in result.output
    assert "gameplan-sumo note:" in (out / "sumo.console.log").read_text()
    summary = pd.read_json(out / "summary.json", typ="series")
    assert list(summary["junctions"]) == [] and summary["auctions"] == 0
    assert summary["vehicles_arrived"] > 20, "SUMO's signals ran the crossing"


def test_actuated_signals_get_sumos_actuated_programs_and_run(signal_net, scenario, simulate):
    converted = apply_signals(signal_net, "actuated")
    assert converted != signal_net
    types = {t.get("type") for t in ET.parse(converted).getroot().iter("tlLogic")}
    assert types == {"actuated"}
    assert {t.get("type") for t in ET.parse(signal_net).getroot().iter("tlLogic")} == {"static"}
    assert apply_signals(signal_net, "actuated") == converted, "cached"
    summary, _ = simulate(scenario, "signals=actuated")
    assert summary.vehicles_arrived > 20 and summary.junctions == []


def test_a_signal_that_never_changes_within_the_run_gets_a_note(
    signal_net, scenario_file, tmp_path
):
    """A game's program (a 10,000 s phase, switched by the player) would lock its approaches
    under `signals: keep`: validate says so and names the way out; netconvert's own static
    programs (phases of seconds) say nothing."""
    assert frozen_signals(signal_net, 180) == {}
    game = tmp_path / "game.net.xml"
    text = signal_net.read_text()
    game.write_text(text.replace('<phase duration="', '<phase duration="1000', 1))
    (tl,) = signalized = frozen_signals(game, 180)
    assert signalized[tl] > 10000
    path = scenario_file(SCENARIO.format(net=game))
    result = CliRunner().invoke(main, ["validate", str(path)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    assert f"signal {tl!r} holds a phase for" in result.output
    assert "signals: actuated" in result.output
    actuated = CliRunner().invoke(main, ["validate", str(path), "--set", "signals=actuated"])
    assert "holds a phase" not in actuated.output


def test_allway_stop_replaces_every_signal_by_stop_signs(signal_net):
    converted = apply_signals(signal_net, "allway_stop")
    assert read_sumo_net(converted).getNode("C").getType() == "allway_stop"
    assert list(load_network_model(converted).junctions) == ["C"], "controllable, as remove"
    assert apply_signals(signal_net, "keep") == signal_net


def test_compare_has_an_arm_per_strategy_and_signals(scenario, tmp_path):
    out = tmp_path / "cmp"
    args = ["compare", str(scenario), "--strategies", "sumo,gameplan", "--seeds", "1"]
    args += ["--signals", "keep,allway_stop", "--set", "duration_s=60", "--workers", "1"]
    result = CliRunner().invoke(main, [*args, "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    arms = [f"{s}, signals {g}" for s in ("sumo", "gameplan") for g in ("keep", "allway_stop")]
    assert "| metric | " + " | ".join(arms) + " |" in result.output
    table = pd.read_csv(out / "compare.csv")
    assert set(table["strategy"]) == set(arms)
    assert {"total_delay_veh_h", "vehicles_arrived"} <= set(table["metric"])
    runs = pd.read_parquet(out / "runs.parquet")
    assert sorted(runs["param.signals"]) == ["allway_stop", "allway_stop", "keep", "keep"]
    again = CliRunner().invoke(main, [*args, "--set", "signals=remove", "--out", str(out)])
    assert again.exit_code == 2 and "--signals varies them" in again.output


def test_total_delay_counts_vehicles_still_out_and_never_in(scenario, simulate):
    # 2000 veh/h per approach for 200 s and no drain: the arms cannot take them all in
    summary, out = simulate(scenario, "duration_s=200", "drain_s=0", "demand.veh_per_hour=2000")
    vehicles = pd.read_parquet(out / "vehicles.parquet")
    never_in = vehicles[~vehicles["departed"]]
    assert len(never_in) > 0 and summary.vehicles_arrived < summary.vehicles_departed
    arrived = vehicles[vehicles["arrived"]]
    arrived_h = (arrived["time_loss_s"] + arrived["depart_delay_s"]).sum() / 3600
    total = summary.trips.total_delay_veh_h
    assert total >= arrived_h
    wait_h = (summary.sim_end_s - never_in["planned_depart_s"]).clip(lower=0).sum() / 3600
    got_in = vehicles[vehicles["departed"]]
    in_h = (got_in["time_loss_s"] + got_in["depart_delay_s"]).sum() / 3600
    assert total == pytest.approx(in_h + wait_h, abs=1e-3) and wait_h > 0


def test_total_delay_of_a_hand_built_run():
    vehicles = pd.DataFrame(
        {
            "planned_depart_s": [0.0, 10.0, 100.0, 400.0],
            "depart_s": [0.0, 30.0, float("nan"), float("nan")],
            "time_loss_s": [36.0, 72.0, float("nan"), float("nan")],
            "depart_delay_s": [0.0, 20.0, float("nan"), float("nan")],
        }
    )
    # 36 s + (72 + 20) s in; 300 s waiting to get in; planned after the end: nothing
    assert total_delay_veh_h(vehicles, sim_end_s=400.0) == round((36 + 92 + 300) / 3600, 4)


def test_netconvert_failures_say_the_exit_code_and_what_was_printed():
    crash = subprocess.CompletedProcess([], -11, "", "")
    assert netconvert_failure(crash) == "netconvert exited with code -11 and printed nothing"
    said = subprocess.CompletedProcess([], 1, "", "Warning: w\n\nError: a\nError: b\nQuitting.\n")
    assert (
        netconvert_failure(said)
        == "netconvert failed (exit code 1): Error: a | Error: b | Quitting."
    )
