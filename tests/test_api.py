"""The Python API (``import gameplan_sumo as gs``): cheap to import, run / compare / sweep."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest

import gameplan_sumo as gs
from gameplan_sumo.run import RunSummary

from .conftest import SCENARIOS


def test_import_is_cheap_and_side_effect_free(tmp_path):
    code = (
        "import sys, gameplan_sumo as gs\n"
        "heavy = [m for m in ('libsumo', 'traci', 'pandas', 'gameplan_sumo.api') if m in sys.modules]\n"
        "assert not heavy, heavy\n"
        "assert callable(gs.run) and gs.__version__\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert not list(tmp_path.iterdir()), "importing writes nothing"


def test_the_run_package_stays_reachable():
    import gameplan_sumo.run.loop as loop

    assert loop.__name__ == "gameplan_sumo.run.loop"
    assert gs.run.prepare_run is __import__("gameplan_sumo.run").run.prepare_run


@pytest.mark.sumo
def test_run_returns_summary_and_tables(tmp_path):
    r = gs.run(
        "intersection",
        strategy="gameplan",
        seed=2,
        duration_s=300,
        out=tmp_path / "r",
        **{"demand.veh_per_hour": 400},
    )
    assert isinstance(r.summary, RunSummary) and r.summary.strategy == "gameplan"
    assert r.folder == tmp_path / "r"
    assert len(r.vehicles) == r.summary.vehicles_planned
    assert len(r.auctions) == r.summary.control.auctions > 0
    assert r.summary_row.shape[0] == 1 and r.summary_row["seed"].iloc[0] == 2
    assert {"min_ttc_s", "pet_s"} <= set(r.conflicts.columns)
    # the same inputs (nested dict this time) are read back, not simulated again
    mtime = (r.folder / "summary.json").stat().st_mtime_ns
    again = gs.run(
        "intersection",
        strategy="gameplan",
        seed=2,
        duration_s=300,
        out=tmp_path / "r",
        demand={"veh_per_hour": 400},
    )
    assert again.summary == r.summary
    assert (r.folder / "summary.json").stat().st_mtime_ns == mtime
    with pytest.raises(gs.ScenarioError, match="holds a finished run of other inputs"):
        gs.run("intersection", seed=3, duration_s=300, out=tmp_path / "r")


def test_bad_input_raises_naming_the_key(tmp_path):
    with pytest.raises(gs.ScenarioError, match=r"^.*drivers\.aggressive_share: must be in"):
        gs.run("intersection", out=tmp_path / "x", drivers={"aggressive_share": 2})
    assert not (tmp_path / "x").exists()


@pytest.mark.sumo
def test_compare_and_sweep(tmp_path):
    c = gs.compare("merge", ["sumo", "fifo"], seeds=2, out=tmp_path / "c", duration_s=120)
    assert set(c.table["strategy"]) == {"sumo", "fifo"} and "| metric |" in c.markdown
    assert (tmp_path / "c" / "compare.csv").is_file() and c.warnings
    sweep = tmp_path / "s.yaml"
    sweep.write_text(
        f"schema_version: 1\nbase: {SCENARIOS / 'merge.yaml'}\nset: {{duration_s: 60}}\n"
        "axes: {strategy: [sumo, fifo]}\n"
    )
    table = gs.sweep(sweep, tmp_path / "s", workers=2)
    assert isinstance(table, pd.DataFrame) and (table["status"] == "done").all()
