"""The real networks shipped in SUMO's wheel (scenarios/real/): they load, and the signals
what-if converts a network netconvert chokes on (real SUMO: netconvert)."""

from __future__ import annotations

import pytest

from gameplan_sumo.config import load_scenario
from gameplan_sumo.sumo.netread import read_sumo_net
from gameplan_sumo.sumo.networks import resolve_network
from gameplan_sumo.sumo.signals import signalized_junctions, without_signals

from .conftest import SCENARIOS

REAL = sorted((SCENARIOS / "real").glob("*.yaml"))


@pytest.mark.parametrize("path", REAL, ids=[p.stem for p in REAL])
def test_the_real_network_scenarios_load(path):
    s = load_scenario(path)
    assert s.network.startswith("sumo:tools/game/") and s.junctions == "auto"


def test_removing_every_signal_of_a_net_with_game_programs():
    """bs3d's one signal has four loaded programs; netconvert 1.28 dies silently patching
    its node type unless the loaded programs are discarded (no signal is left to need one)."""
    net = resolve_network("sumo:tools/game/bs3d/bs.net.xml")
    assert len(signalized_junctions(net)) == 1
    converted = without_signals(net, "remove")
    assert converted != net and signalized_junctions(converted) == []
    assert len(read_sumo_net(converted).getNodes()) == len(read_sumo_net(net).getNodes())


def test_removing_every_signal_of_a_net_netconvert_cannot_patch():
    """fkk_in's signal 335525545 (17 programs, a pedestrian crossing) makes netconvert 1.28
    die patching its node type even without the loaded programs: converted through plain XML."""
    net = resolve_network("sumo:tools/game/fkk_in/ingolstadt.net.xml.gz")
    assert signalized_junctions(net) == ["335525545", "gneJ21"]
    converted = without_signals(net, "remove")
    assert signalized_junctions(converted) == []
    before, after = read_sumo_net(net), read_sumo_net(converted)
    assert {n.getID() for n in after.getNodes()} == {n.getID() for n in before.getNodes()}
    assert after.getNode("335525545").getType() == "priority"
    assert len(after.getEdges()) == len(before.getEdges())
