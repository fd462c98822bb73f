"""``gameplan-sumo verify``: a tiny study made in the test reproduces (exit 0), a tampered
figure is reported (exit 1), bad input exits 2 before anything runs (real SUMO)."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.config.sweep_file import RunSpec
from gameplan_sumo.study.verify import (
    RunCheck,
    compare_rows,
    platforms_apart,
    read_recorded,
    resolve_base,
    sample,
)

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def test_sample_spreads_over_configurations():
    specs = [RunSpec(f"k{c}{s}", "b", {"strategy": c}, s) for c in "xyz" for s in (1, 2, 3)]
    assert [s.key for s in sample(specs, 4)] == ["kx1", "ky1", "kz1", "kx2"]
    assert sample(specs, None) == specs
    many = [RunSpec(f"k{c}{s}", "b", {"strategy": c}, s) for c in "abcdefghij" for s in (1, 2)]
    picked = [s.key for s in sample(many, 3)]
    assert len(set(picked)) == 3 and all(k.endswith("1") for k in picked), "first seeds"
    assert picked != ["ka1", "kb1", "kc1"], "drawn over the study, not its first ones"
    assert picked == [s.key for s in sample(many, 3)], "the same each time"


def test_compare_rows_skips_inputs_and_identities_and_sees_a_changed_figure():
    old = {"key": "a", "param.strategy": "fifo", "wall_s": 1.0, "collisions": 2, "x": float("nan")}
    assert compare_rows(old, {**old, "wall_s": 9.0}) == ([], 2)
    assert compare_rows(old, {**old, "collisions": 3}) == ([("collisions", 2, 3)], 2)
    moved = {**old, "net_file": "/cache/a/net.xml"}
    assert compare_rows(moved, {**moved, "net_file": "net.xml"})[0] == []


def test_a_differing_rerun_names_both_platforms_only_when_they_differ():
    here = {"platform": "Linux x86_64, glibc 2.36, Xeon, Python 3.11.2"}
    assert platforms_apart(here, dict(here)) == ""
    there = {"platform": "Linux x86_64, glibc 2.31, EPYC, Python 3.11.2"}
    assert "glibc 2.31" in platforms_apart(there, here) and "glibc 2.36" in platforms_apart(
        there, here
    )
    assert "not recorded" in platforms_apart({"platform": float("nan")}, here), "an older table"
    assert compare_rows(there, here) == ([], 0), "an identity, not a figure"
    check = RunCheck(
        RunSpec("k", "b", {}, 1), (("x", 1, 2),), compared=1, platforms=platforms_apart(there, here)
    )
    assert "glibc 2.31" in check.describe()


def test_recorded_commit_and_command_and_a_moved_base(tmp_path):
    (tmp_path / "README.md").write_text(
        "Made with (commit abc1234, in a work tree):\n\n"
        "    PYTHONPATH=/tmp/x gameplan-sumo sweep s.yaml --out here\n"
    )
    rec = read_recorded(tmp_path)
    assert rec.commit == "abc1234"
    assert rec.commands == ("PYTHONPATH=/tmp/x gameplan-sumo sweep s.yaml --out here",)
    gone = "/tmp/gone-tree/scenarios/intersection.yaml"
    assert resolve_base(gone, [SCENARIOS.parent]) == str(SCENARIOS / "intersection.yaml")
    assert resolve_base("intersection", []) == "intersection"


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """A two-run sweep (SUMO's rules and FIFO, 60 s) made as a study is made."""
    from gameplan_sumo.study.pool import local_executor
    from gameplan_sumo.study.sweep import load_checked_sweep, run_sweep

    root = tmp_path_factory.mktemp("study")
    sweep = root / "tiny.yaml"
    sweep.write_text(
        textwrap.dedent(
            f"""\
            schema_version: 1
            name: tiny
            base: {SCENARIOS / "intersection.yaml"}
            set: {{duration_s: 60, drain_s: 60, compliance: incentive,
                  drivers.aggressive_share: 0.33}}
            axes: {{strategy: [sumo, fifo]}}
            seeds: 1
            """
        )
    )
    out = root / "tiny"
    run_sweep(load_checked_sweep(sweep), out, local_executor(1))
    (out / "README.md").write_text("Made with (commit 0123abc):\n\n    gameplan-sumo sweep x\n")
    shutil.rmtree(out / "runs")  # per-run folders are never committed
    return out


@pytest.mark.sumo
def test_verify_passes_then_reports_a_tampered_figure(study, tmp_path):
    runner = CliRunner()
    ok = runner.invoke(main, ["verify", str(study)])
    assert ok.exit_code == 0, ok.output
    assert "made at commit 0123abc" in ok.output and "0 of 2 re-runs differ" in ok.output
    tampered = tmp_path / "tampered"
    shutil.copytree(study, tampered)
    runs = pd.read_parquet(tampered / "runs.parquet")
    runs.loc[runs["param.strategy"] == "fifo", "vehicles_arrived"] += 1
    runs.to_parquet(tampered / "runs.parquet")
    bad = runner.invoke(main, ["verify", str(tampered), "--sample", "2"])
    assert bad.exit_code == 1, bad.output
    lines = [ln for ln in bad.output.splitlines() if ln.startswith("DIFFERS")]
    assert len(lines) == 1 and "strategy=fifo" in lines[0] and "vehicles_arrived" in lines[0]


def test_verify_bad_input_exits_2(tmp_path):
    runner = CliRunner()
    for args in (
        [str(tmp_path / "none")],
        [str(tmp_path)],  # no sweep.json
        [str(tmp_path), "--sample", "0"],
    ):
        result = runner.invoke(main, ["verify", *args])
        assert result.exit_code == 2, (args, result.output)
    assert "sweep.json: missing" in runner.invoke(main, ["verify", str(tmp_path)]).output
