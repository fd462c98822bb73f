"""Bundled networks build with the real netconvert and have the junctions scenarios name."""

from __future__ import annotations

import pytest

from gameplan_sumo.model.errors import ScenarioError
from gameplan_sumo.sumo.netread import load_network_model
from gameplan_sumo.sumo.networks import BUNDLED, build_network, cache_dir

pytestmark = pytest.mark.sumo

EXPECTED = {
    # name: (junction ids, incoming lanes per junction, routes)
    "intersection": ({"C"}, 8, 12),
    "intersection_allway_stop": ({"C"}, 8, 12),
    "intersection_priority": ({"C"}, 8, 12),
    # signalized: left to SUMO (signals: remove / allway_stop hand it to the controller)
    "intersection_signal": (set(), 8, 12),
    "roundabout": ({"RN", "RW", "RS", "RE"}, 2, 16),
    "merge": ({"Z"}, 3, 2),
    # ring A-B-C-D: every arm reaches the four exits round the ring (no U-turns)
    "ring-block": ({"A", "B", "C", "D"}, 2, 16),
    # 10 x 10 grid: 40 entries, each reaching every one of the 40 exits (its own included,
    # around a block)
    "city-grid": ({f"{c}{r}" for c in "ABCDEFGHIJ" for r in range(10)}, 4, 1600),
    "city-grid-20": ({f"{c}{r}" for c in "ABCDEFGHIJKLMNOPQRST" for r in range(20)}, 4, 6400),
}


@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_network_builds_with_internal_links(name):
    net = build_network(name)
    assert net.exists() and cache_dir() in net.parents
    text = net.read_text()
    assert 'function="internal"' in text, "internal links must stay on (junction collisions)"
    junctions, lanes, routes = EXPECTED[name]
    model = load_network_model(net)
    assert set(model.junctions) == junctions
    assert all(len(j.incoming_lanes) == lanes for j in model.junctions.values())
    assert sum(len(model.routes_from(s)) for s in model.source_edges) == routes


def test_node_types_of_the_variants():
    types = {
        name: load_network_model(build_network(name)).junctions["C"].node_type
        for name in ("intersection", "intersection_allway_stop", "intersection_priority")
    }
    assert types == {
        "intersection": "right_before_left",
        "intersection_allway_stop": "allway_stop",
        "intersection_priority": "priority",
    }
    assert load_network_model(build_network("merge")).junctions["Z"].node_type == "zipper"


def test_cache_is_reused():
    first = build_network("merge")
    mtime = first.stat().st_mtime_ns
    assert build_network("merge") == first
    assert first.stat().st_mtime_ns == mtime


def test_build_into_a_user_folder(tmp_path):
    path = build_network("roundabout", tmp_path / "nets")
    assert path == tmp_path / "nets" / "roundabout.net.xml" and path.exists()
    assert "<roundabout " in path.read_text()
    assert not list((tmp_path / "nets").glob(".build-*")), "no temporary build folder left behind"


def test_unknown_network_and_missing_junction():
    with pytest.raises(ScenarioError, match="unknown bundled network 'mystery'"):
        build_network("mystery")
    with pytest.raises(ScenarioError, match="junctions: network merge.net.xml has no junction 'C'"):
        load_network_model(build_network("merge"), ["C"])


def test_corrupt_network_file(tmp_path):
    bad = tmp_path / "broken.net.xml"
    bad.write_text("<net><edge id='a'")
    with pytest.raises(ScenarioError, match="network: cannot read"):
        load_network_model(bad)
