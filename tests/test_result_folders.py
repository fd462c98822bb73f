"""Result folders that never collide, go stale or mislead: content-hashed names, no silent
overwrite, content-keyed sweep resume, self-contained folders whose replay config writes
its own outputs, trajectories for fcdReplay.py."""

from __future__ import annotations

import json
import subprocess
import xml.etree.ElementTree as ET

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.sumo.binaries import binary

pytestmark = pytest.mark.sumo

SHORT = ("--set", "duration_s=120", "--set", "drain_s=60")


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_default_folders_differ_by_content_and_are_never_overwritten(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    flow = invoke("run", "intersection", *SHORT, "--quiet", "--no-ssm")
    episode = invoke(
        "run", "intersection", *SHORT, "--set", "demand.mode=episode", "--quiet", "--no-ssm"
    )
    assert flow.exit_code == 0 and episode.exit_code == 0, flow.output + episode.output
    folders = sorted((tmp_path / "results" / "intersection").iterdir())
    assert len(folders) == 2 and all(f.name.startswith("sumo-seed1-") for f in folders)
    again = invoke("run", "intersection", *SHORT, "--quiet", "--no-ssm")
    assert again.exit_code == 2 and "pass --force to overwrite it" in again.output
    assert len(again.output.strip().splitlines()) == 1
    forced = invoke("run", "intersection", *SHORT, "--quiet", "--no-ssm", "--force")
    assert forced.exit_code == 0, forced.output


def test_the_folder_is_self_contained_and_its_replay_writes_its_own_outputs(tmp_path):
    out = tmp_path / "run"
    result = invoke("run", "intersection", "--strategy", "gameplan", *SHORT, "--out", out, "--fcd")
    assert result.exit_code == 0, result.output
    assert "auctions" in result.output and "ttc_conflicts_per_1000_veh" in result.output
    config = ET.parse(out / "replay-native-rules.sumocfg").getroot()
    values = {el.tag: el.get("value") for el in config.iter() if el.get("value")}
    assert values["net-file"] == "intersection.net.xml" and (out / "intersection.net.xml").exists()
    assert values["tripinfo-output"] == "native-rules.tripinfo.xml"
    assert "fcd-output" not in values
    before = {f: (out / f).read_bytes() for f in ("tripinfo.xml", "statistics.xml", "ssm.xml")}
    moved = tmp_path / "handed-to-a-colleague"
    out.rename(moved)  # nothing points back into the cache or the old folder
    proc = subprocess.run(
        [binary("sumo"), "-c", "replay-native-rules.sumocfg"],
        cwd=moved,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert (moved / "native-rules.tripinfo.xml").exists()
    assert {f: (moved / f).read_bytes() for f in before} == before, "the run's outputs stay"
    fcd = ET.parse(moved / "fcd.xml").getroot()
    assert fcd.find("timestep/vehicle") is not None
    watch = ET.parse(moved / "watch-fcd.sumocfg").getroot()
    assert watch.find(".//route-files") is None, "fcdReplay draws on the network alone"
    shown = invoke("watch", moved, "--print-only")
    assert shown.exit_code == 0 and "fcdReplay.py -k watch-fcd.sumocfg -f fcd.xml" in shown.output


def test_watch_without_trajectories_says_how(tmp_path):
    out = tmp_path / "run"
    assert invoke("run", "merge", *SHORT, "--out", out, "--quiet").exit_code == 0
    result = invoke("watch", out)
    assert result.exit_code == 2 and "--fcd" in result.output


def test_resume_reruns_what_an_edited_base_file_changed(tmp_path):
    """The issue's case: veh_per_hour edited inside the base file, then --resume."""
    base = tmp_path / "base.yaml"
    text = "schema_version: 1\nnetwork: intersection\nduration_s: 120\ndrain_s: 60\n"
    base.write_text(text + "demand: {veh_per_hour: 300}\n")
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("schema_version: 1\nbase: base.yaml\naxes: {strategy: [sumo]}\nseeds: 1\n")
    out = tmp_path / "out"
    assert invoke("sweep", sweep, "--out", out, "--workers", 1).exit_code == 0
    first = pd.read_parquet(out / "runs.parquet")
    base.write_text(text + "demand: {veh_per_hour: 900}\n")
    assert invoke("sweep", sweep, "--out", out, "--workers", 1, "--resume").exit_code == 0
    second = pd.read_parquet(out / "runs.parquet")
    assert first["key"].iloc[0] != second["key"].iloc[0]
    assert second["vehicles_planned"].iloc[0] > 2 * first["vehicles_planned"].iloc[0]
    summary = json.loads((out / "runs" / second["key"].iloc[0] / "summary.json").read_text())
    assert summary["vehicles_planned"] == second["vehicles_planned"].iloc[0]


def test_the_digest_follows_the_content_of_route_files(tmp_path, scenario_file):
    from gameplan_sumo.config import load_scenario
    from gameplan_sumo.run.identity import scenario_digest

    routes = tmp_path / "mine.rou.xml"
    routes.write_text(
        '<routes><vehicle id="a" depart="0"><route edges="W2C C2E"/></vehicle></routes>'
    )
    path = scenario_file(
        "schema_version: 1\nnetwork: intersection\n"
        "demand: {mode: routes, route_files: [mine.rou.xml]}\n"
    )
    before = scenario_digest(load_scenario(path))
    routes.write_text(routes.read_text().replace('depart="0"', 'depart="5"'))
    assert scenario_digest(load_scenario(path)) != before
