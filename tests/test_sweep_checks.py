"""Sweeps refuse what would race or mislead (repeated axes, values, seeds, runs), check every
combination against its network before running, and stop on Ctrl-C keeping what finished."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.config.sweep_file import load_sweep
from gameplan_sumo.model.errors import ScenarioError

from .conftest import SCENARIOS

HEAD = f"schema_version: 1\nbase: {SCENARIOS / 'intersection.yaml'}\n"


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("axes: {strategy: [fifo]}\naxes: {strategy: [sumo]}\n", "axes: key given twice"),
        ("axes:\n  strategy: [fifo]\n  strategy: [sumo]\n", "strategy: key given twice"),
        ("axes: {strategy: [fifo, sumo, fifo]}\n", "axes.strategy: value 'fifo' given twice"),
        ("seeds: [1, 2, 1]\n", "seeds: seed 1 given twice"),
        ("zip: 5\n", "zip: expected a list, got 5"),
        ("exclude: 3\n", "exclude: expected a list, got 3"),
        (
            "axes: {demand.veh_per_hour: [300, 300.0]}\n",
            "the same run as run demand.veh_per_hour=300 seed 1",
        ),
    ],
)
def test_repeats_are_errors(tmp_path, text, words):
    path = tmp_path / "sweep.yaml"
    path.write_text(HEAD + text)
    with pytest.raises(ScenarioError, match=words.replace("[", r"\[").replace("(", r"\(")):
        load_sweep(path)


@pytest.mark.sumo
def test_a_bad_junction_in_one_block_is_caught_before_anything_runs(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text(
        HEAD + "blocks:\n  - {name: good}\n  - {name: typo, set: {junctions: [Q]}}\nseeds: 2\n"
    )
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["sweep", str(path), "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert "run typo: junctions=[Q] seed 1: junctions:" in result.output
    assert not out.exists()


def _children(pid: int) -> set[int]:
    """Processes whose parent is ``pid`` (from /proc)."""
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.add(int(stat.parent.name))
    return out


@pytest.mark.sumo
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_stops_the_sweep_and_resume_completes_it(tmp_path, stop):
    """A real sweep process gets SIGINT (or SIGTERM, as from ``kill`` or a batch
    scheduler) once two runs finished: it stops within seconds, leaves no worker behind,
    writes runs.parquet with the finished runs, and --resume runs only the rest."""
    path = tmp_path / "sweep.yaml"
    path.write_text(
        HEAD + "set: {duration_s: 600, drain_s: 60}\naxes: {strategy: [sumo, fifo]}\nseeds: 3\n"
    )
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "gameplan_sumo.cli", "sweep", str(path), "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "2"],
        stderr=subprocess.PIPE,
        text=True,
        # a test run started in the background inherits an ignored SIGINT: undo that
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 240
    while time.time() < deadline and len(list(out.glob("runs/*/summary.json"))) < 2:
        time.sleep(0.1)
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    workers = _children(proc.pid)
    interrupted_at = time.time()
    proc.send_signal(stop)
    _, err = proc.communicate(timeout=30)
    assert time.time() - interrupted_at < 15, "the signal must stop the sweep within seconds"
    assert proc.returncode == 130, err
    assert "--resume runs the rest" in err
    alive = lambda: [p for p in workers if Path(f"/proc/{p}").exists()]  # noqa: E731
    deadline = time.time() + 10
    while alive() and time.time() < deadline:
        time.sleep(0.2)  # multiprocessing's resource tracker ends a moment after its parent
    assert workers and not alive(), "no worker (or helper process) may outlive the sweep"
    first = pd.read_parquet(out / "runs.parquet")
    assert 2 <= len(first) < 6 and (first["status"] == "done").all()
    finished = {k: os.stat(out / "runs" / k / "summary.json").st_mtime_ns for k in first["key"]}
    done = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    table = pd.read_parquet(out / "runs.parquet")
    assert len(table) == 6 and (table["status"] == "done").all()
    assert table["key"].is_unique
    for key, mtime in finished.items():
        assert os.stat(out / "runs" / key / "summary.json").st_mtime_ns == mtime, "not redone"
