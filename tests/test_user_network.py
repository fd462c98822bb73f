"""A network the project did not bundle: a netgenerate grid, every junction controlled."""

from __future__ import annotations

import subprocess

import pytest

from gameplan_sumo.sumo.binaries import binary

pytestmark = pytest.mark.sumo


@pytest.fixture(scope="module")
def grid_net(tmp_path_factory):
    path = tmp_path_factory.mktemp("grid") / "grid.net.xml"
    subprocess.run(
        [
            binary("netgenerate"),
            "--grid",
            "--grid.number",
            "3",
            "--grid.length",
            "120",
            "--grid.attach-length",
            "100",
            "--default-junction-type",
            "right_before_left",
            "--no-turnarounds",
            "true",
            "--seed",
            "1",
            "-o",
            str(path),
        ],
        check=True,
        capture_output=True,
    )
    return path


def test_gameplan_controls_every_junction_of_a_grid(simulate, grid_net, scenario_file):
    scenario = scenario_file(
        f"schema_version: 1\nnetwork: {grid_net}\nduration_s: 300\n"
        "demand: {veh_per_hour: 60}\ndrivers: {aggressive_share: 0.33}\n"
    )
    summary, _ = simulate(scenario, "strategy=gameplan")
    assert len(summary.junctions) == 9, "auto: every node with two or more incoming edges"
    assert summary.collisions == 0 and summary.deadlocks_unresolved == 0
    assert summary.vehicles_arrived == summary.vehicles_departed > 50
    assert summary.control.auctions > 50
