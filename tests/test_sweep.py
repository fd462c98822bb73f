"""Sweeps: expansion, resume, failures recorded, a dead worker retried, Dask = local pool."""

from __future__ import annotations

import json
import shutil
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.config import load_scenario
from gameplan_sumo.config.sweep_file import load_sweep, run_key
from gameplan_sumo.model.errors import ScenarioError
from gameplan_sumo.run.identity import code_digest
from gameplan_sumo.study.pool import local_executor
from gameplan_sumo.study.sweep import run_sweep

from .conftest import SCENARIOS

HEAD = f"schema_version: 1\nbase: {SCENARIOS / 'merge.yaml'}\n"


def sweep_file(tmp_path, text, name="sweep.yaml"):
    path = tmp_path / name
    path.write_text(HEAD + text)
    return path


def test_expansion_product_zip_exclude_and_stable_keys(tmp_path):
    sw = load_sweep(
        sweep_file(
            tmp_path,
            """
axes:
  strategy: [gameplan, fifo, sumo]
  demand.mode: [flow, episode]
  demand.episode_vehicles: [4, 8]
zip: [[demand.mode, demand.episode_vehicles]]
exclude: [{strategy: sumo, demand.mode: episode}]
seeds: [3, 4]
""",
        )
    )
    combos = {
        (r.params["strategy"], r.params["demand.mode"], r.params["demand.episode_vehicles"])
        for r in sw.runs
    }
    assert (
        len(combos) == 5
        and ("sumo", "episode", 8) not in combos
        and ("gameplan", "flow", 4) in combos
    )
    assert len(sw.runs) == 10 and {r.seed for r in sw.runs} == {3, 4}
    assert len({r.key for r in sw.runs}) == 10
    again = load_sweep(sweep_file(tmp_path, "axes: {strategy: [fifo]}\nseeds: [3]\n", "b.yaml"))
    scenario = load_scenario(again.base, ['strategy="fifo"', "seed=3"])
    assert again.runs[0].key == run_key(scenario)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("axes: {strategy: fifo}\n", "axes.strategy: give a non-empty list"),
        (
            "axes: {strategy: [fifo, telepathy]}\n",
            "strategy=telepathy seed 1: .*strategy: unknown strategy",
        ),
        ("axes: {a: [1], b: [1, 2]}\nzip: [[a, b]]\n", "need lists of equal length"),
        ("seeds: 0\n", "seeds: a count >= 1"),
        ("colour: blue\n", "colour: unknown key"),
    ],
)
def test_bad_sweeps_name_the_problem(tmp_path, text, words):
    with pytest.raises(ScenarioError, match=words.replace("(", r"\(").replace("[", r"\[")):
        load_sweep(sweep_file(tmp_path, text))


SMALL = """set: {duration_s: 60, drain_s: 60}
axes:
  strategy: [fifo, sumo]
seeds: 1
"""


@pytest.mark.sumo
def test_resume_reruns_only_what_is_missing(tmp_path):
    sw = load_sweep(sweep_file(tmp_path, SMALL))
    out = tmp_path / "out"
    first = run_sweep(sw, out, local_executor(2))
    assert (first["status"] == "done").all() and len(first) == 2
    kept, lost = (out / "runs" / r.key for r in sw.runs)
    mtime = (kept / "summary.json").stat().st_mtime_ns
    (lost / "summary.json").unlink()  # as if the run had been killed before it finished
    second = run_sweep(sw, out, local_executor(2), resume=True)
    assert (kept / "summary.json").stat().st_mtime_ns == mtime, "a complete run is not redone"
    assert (lost / "summary.json").exists()
    pd.testing.assert_frame_equal(first.drop(columns="wall_s"), second.drop(columns="wall_s"))
    assert len(pd.read_parquet(out / "runs.parquet")) == 2, "nothing duplicated"
    # a fresh clone has the committed runs.parquet but no run folders: nothing is redone
    shutil.rmtree(out / "runs")
    third = run_sweep(sw, out, local_executor(2), resume=True)
    assert not (out / "runs").exists() or not any((out / "runs").iterdir())
    pd.testing.assert_frame_equal(
        second.drop(columns="wall_s"), third.drop(columns="wall_s"), check_dtype=False
    )


@pytest.mark.sumo
def test_resume_runs_again_what_other_code_made_unless_asked_to_keep_it(tmp_path):
    sw = load_sweep(sweep_file(tmp_path, SMALL))
    out = tmp_path / "out"
    first = run_sweep(sw, out, local_executor(2))
    assert set(first["code_digest"]) == {code_digest()}
    old = out / "runs" / sw.runs[0].key / "summary.json"
    summary = json.loads(old.read_text())
    old.write_text(json.dumps({**summary, "code_digest": "made-elsewhere"}))  # an older tree
    notes: list[str] = []
    kept = run_sweep(
        sw, out, local_executor(2), resume=True, keep_other_code=True, on_note=notes.append
    )
    assert notes == ["1 finished runs were made by other code: kept (--keep-other-code)"]
    assert "made-elsewhere" in set(kept["code_digest"])
    notes.clear()
    again = run_sweep(sw, out, local_executor(2), resume=True, on_note=notes.append)
    assert notes == ["1 finished runs were made by other code: run again"]
    assert set(again["code_digest"]) == {code_digest()}, "run again by this code"
    assert json.loads(old.read_text())["code_digest"] == code_digest()


@pytest.mark.sumo
def test_a_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    """SUMO's options are fine, but one run's extra route file names an edge that is not
    there: SUMO fails on loading it, the run is recorded as failed, the other one runs."""
    (tmp_path / "ok.rou.xml").write_text("<routes/>\n")
    (tmp_path / "broken.rou.xml").write_text(
        '<routes><vehicle id="x" depart="0"><route edges="nowhere"/></vehicle></routes>\n'
    )
    ok, broken = tmp_path / "ok.rou.xml", tmp_path / "broken.rou.xml"
    sw = load_sweep(
        sweep_file(
            tmp_path,
            f"""set: {{duration_s: 60, drain_s: 60}}
axes:
  sumo.options.route-files: ["{ok}", "{broken}"]
""",
        )
    )
    result = CliRunner().invoke(
        main, ["sweep", str(tmp_path / "sweep.yaml"), "--out", str(tmp_path / "o")]
    )
    assert result.exit_code == 1
    table = pd.read_parquet(tmp_path / "o" / "runs.parquet")
    assert sorted(table["status"]) == ["done", "failed"]
    bad = table[table["status"] == "failed"].iloc[0]
    assert "SumoStartError" in bad["error"] and "nowhere" in bad["error"]
    assert "error" in json.loads((tmp_path / "o" / "runs" / bad["key"] / "error.json").read_text())
    assert len(sw.runs) == 2


class DiesOnce(ProcessPoolExecutor):
    """A pool whose first task's worker 'dies' (the future fails as a killed worker's does)."""

    died: set[str] = set()

    def submit(self, fn, /, *args, **kwargs):
        spec = args[0]
        if not DiesOnce.died:
            DiesOnce.died.add(spec.key)
            fut: Future = Future()
            fut.set_exception(BrokenProcessPool("a worker was killed"))
            return fut
        return super().submit(fn, *args, **kwargs)


@pytest.mark.sumo
def test_a_run_whose_worker_died_is_retried(tmp_path):
    import multiprocessing

    sw = load_sweep(sweep_file(tmp_path, SMALL))
    factory = lambda: DiesOnce(1, mp_context=multiprocessing.get_context("spawn"))  # noqa: E731
    table = run_sweep(sw, tmp_path / "out", factory)
    assert DiesOnce.died and (table["status"] == "done").all()


@pytest.mark.sumo
@pytest.mark.parametrize(
    "sweep", ["small", pytest.param("smoke", marks=pytest.mark.slow)]
)  # the smoke sweep's 12 runs of 15 minutes: the same mechanism, at length (-m slow)
def test_dask_local_cluster_runs_the_smoke_sweep_like_the_local_pool(tmp_path, sweep):
    distributed = pytest.importorskip("distributed")
    from gameplan_sumo.study.pool import dask_executor

    path = SCENARIOS / "sweeps" / "smoke.yaml" if sweep == "smoke" else None
    sw = load_sweep(path or sweep_file(tmp_path, SMALL))
    local = run_sweep(sw, tmp_path / "local", local_executor(2))
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        dask = run_sweep(sw, tmp_path / "dask", dask_executor(cluster.scheduler_address))
    pd.testing.assert_frame_equal(local.drop(columns="wall_s"), dask.drop(columns="wall_s"))


def test_a_block_may_name_its_own_base_scenario_and_seeds(tmp_path):
    path = tmp_path / "bases.yaml"
    path.write_text(
        "schema_version: 1\n"
        "axes: {strategy: [sumo]}\n"
        "blocks:\n"
        "  - {name: ring, base: roundabout, seeds: 3}\n"
        f"  - {{name: ramp, base: {SCENARIOS / 'merge.yaml'}}}\n"
    )
    sw = load_sweep(path)
    assert {r.block: r.base.rsplit("/", 1)[-1] for r in sw.runs} == {
        "ring": "roundabout.yaml",
        "ramp": "merge.yaml",
    }
    assert [r.seed for r in sw.runs if r.block == "ring"] == [1, 2, 3], "a block's own seeds"
    assert [r.seed for r in sw.runs if r.block == "ramp"] == [1]
    path.write_text("schema_version: 1\nblocks:\n  - {name: a, base: merge}\n  - {name: b}\n")
    with pytest.raises(ScenarioError, match="base: required key is missing"):
        load_sweep(path)


def test_blocks_are_grids_of_their_own(tmp_path):
    sw = load_sweep(
        sweep_file(
            tmp_path,
            """
set: {demand.mode: episode}
axes: {strategy: [gameplan, fifo]}
blocks:
  - {name: share, axes: {drivers.aggressive_share: [0.2, 0.5]}}
  - {name: speed, set: {speed_limit: 45mph}}
seeds: 2
""",
        )
    )
    blocks = [r.block for r in sw.runs]
    assert blocks.count("share") == 2 * 2 * 2 and blocks.count("speed") == 2 * 2
    speed = [r for r in sw.runs if r.block == "speed"]
    assert all(
        r.params["speed_limit"] == "45mph" and r.params["demand.mode"] == "episode" for r in speed
    )
    assert len({r.key for r in sw.runs}) == len(sw.runs)


@pytest.mark.sumo
def test_a_worker_killed_mid_run_is_retried(tmp_path):
    """Really kill a pool worker while it simulates: its run (and the pool's others) go again."""
    import multiprocessing
    import os
    import signal
    import threading
    import time

    sw = load_sweep(
        sweep_file(
            tmp_path,
            """set: {duration_s: 300, drain_s: 60}
axes:
  strategy: [fifo, sumo, random]
seeds: 1
""",
        )
    )
    killed = []

    def kill_one() -> None:
        deadline = time.time() + 60
        while time.time() < deadline and not killed:
            children = multiprocessing.active_children()
            busy = [p for p in children if p.name.startswith("SpawnProcess")]
            if busy and any((tmp_path / "out" / "runs").glob("*/routes.rou.xml")):
                os.kill(busy[0].pid, signal.SIGKILL)
                killed.append(busy[0].pid)
            time.sleep(0.05)

    watcher = threading.Thread(target=kill_one)
    watcher.start()
    table = run_sweep(sw, tmp_path / "out", local_executor(2))
    watcher.join()
    assert killed, "no worker was killed: the test did not test anything"
    assert (table["status"] == "done").all(), (
        table[["status", "error"]] if "error" in table else table
    )
