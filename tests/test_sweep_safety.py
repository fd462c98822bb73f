"""Nothing lost (issue 22): a table of mixed value forms is written and read, a results
folder belongs to one sweep, repeated interrupts still leave runs.parquet, a dry run
counts and checks without running. Real ``gameplan-sumo`` processes where the defect was
in the command."""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.study.runs_table import CorruptResult, normalise, read_runs, write_runs

from .conftest import ROOT

MIXED = """schema_version: 1
name: mixed
base: intersection
set: {duration_s: 90, drain_s: 60}
axes:
  strategy: [sumo]
  speed_limit: [50km/h, 13.9]
  demand.veh_per_hour: [300, {N2C: 900}]
seeds: 1
"""


ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
# holds a folder's sweep lock until killed
HOLD = """
import sys, time
from pathlib import Path
from gameplan_sumo.study.sweep_guard import folder_lock
with folder_lock(Path(sys.argv[1])):
    print("held", flush=True)
    time.sleep(120)
"""


def cli(*args: object, timeout: float = 300, **kwargs) -> subprocess.CompletedProcess:
    env = ENV
    return subprocess.run(
        [sys.executable, "-m", "gameplan_sumo.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        **kwargs,
    )


def test_mixed_value_forms_become_text_with_a_typed_twin(tmp_path):
    table = pd.DataFrame(
        {
            "key": ["a", "b", "c"],
            "param.speed_limit": ["50km/h", 13.9, 12],
            "param.demand.veh_per_hour": [300, '{"N2C": 100}', 200.5],
            "param.strategy": ["sumo", "fifo", "sumo"],
            "param.duration_s": [60, 60.0, 90],
            "mean_time_loss_s": [1.0, None, 2.0],
        }
    )
    out = read_runs(write_runs(tmp_path / "runs.parquet", table))
    assert list(out["param.speed_limit"]) == ["50km/h", "13.9", "12"]
    assert out["value.speed_limit"].round(3).tolist() == [13.889, 13.9, 12.0]
    assert list(out["param.demand.veh_per_hour"]) == ["300", '{"N2C": 100}', "200.5"]
    assert out["value.demand.veh_per_hour"].isna().tolist() == [False, True, False]
    assert out["param.duration_s"].dtype.kind == "f" and "value.strategy" not in out
    # normalising again (a resumed sweep: rows read back beside new ones) gives the same
    again = normalise(pd.concat([out, table.iloc[:1]], ignore_index=True))
    assert list(again["param.speed_limit"]) == ["50km/h", "13.9", "12", "50km/h"]
    assert list(again.columns).count("value.speed_limit") == 1


def test_a_corrupt_table_is_reported_as_such(tmp_path):
    bad = tmp_path / "runs.parquet"
    bad.write_bytes(b"PAR1 this is not a table")
    with pytest.raises(CorruptResult, match=r"runs\.parquet: not a readable parquet table"):
        read_runs(bad)


@pytest.mark.sumo
def test_mixed_axis_sweep_writes_its_table_resumes_and_reports(tmp_path):
    sweep = tmp_path / "mixed.yaml"
    sweep.write_text(MIXED, encoding="utf-8")
    out = tmp_path / "out"
    first = cli("sweep", sweep, "--out", out, "--workers", "2")
    assert first.returncode == 0, first.stderr
    runs = pd.read_parquet(out / "runs.parquet")
    assert len(runs) == 4 and set(runs["status"]) == {"done"}
    assert sorted(set(runs["param.speed_limit"])) == ["13.9", "50km/h"]
    summaries = sorted(out.glob("runs/*/summary.json"))
    stamps = [p.stat().st_mtime_ns for p in summaries]
    again = cli("sweep", sweep, "--out", out, "--resume")
    assert again.returncode == 0, again.stderr
    assert [p.stat().st_mtime_ns for p in summaries] == stamps, "nothing simulated again"
    report = cli("report", out)
    assert report.returncode == 0, report.stderr
    assert (out / "report" / "summary.csv").is_file()

    # a second sweep into the folder: refused, naming it; the first table stays as it was
    table = (out / "runs.parquet").read_bytes()
    other = tmp_path / "other.yaml"
    other.write_text(MIXED.replace("name: mixed", "name: other"), encoding="utf-8")
    for args in ((other,), (other, "--resume"), (sweep,)):  # in-process: the same command
        refused = CliRunner().invoke(main, ["sweep", *map(str, args), "--out", str(out)])
        assert refused.exit_code == 2, refused.output
        assert f"error: {out}: holds" in refused.output
    assert (out / "runs.parquet").read_bytes() == table
    # while a sweep holds the folder (another process), even --resume of it is refused
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True, env=ENV
    )
    assert holder.stdout.readline().strip() == "held"
    busy = CliRunner().invoke(main, ["sweep", str(sweep), "--out", str(out), "--resume"])
    holder.kill()
    holder.wait()
    holder.stdout.close()
    assert busy.exit_code == 2 and "running in this folder" in busy.output
    # a corrupt run summary is run again by --resume; a corrupt table is one line in report
    (summaries[0]).write_text("{not json", encoding="utf-8")
    fixed = cli("sweep", sweep, "--out", out, "--resume")
    assert fixed.returncode == 0, fixed.stderr
    assert summaries[0].stat().st_mtime_ns != stamps[0]
    (out / "runs.parquet").write_bytes(b"garbage")
    broken = cli("report", out)
    assert broken.returncode == 1
    assert broken.stderr.strip().count("\n") == 0 and "not a readable parquet" in broken.stderr


@pytest.mark.sumo
def test_repeated_interrupts_still_leave_the_table(tmp_path):
    sweep = tmp_path / "long.yaml"
    sweep.write_text(
        "schema_version: 1\nname: long\nbase: intersection\n"
        "set: {duration_s: 900, strategy: sumo}\nseeds: 6\n",
        encoding="utf-8",
    )
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "gameplan_sumo.cli", "sweep", sweep, "--out", out, "--workers", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    deadline = time.monotonic() + 240
    while not list(out.glob("runs/*/summary.json")) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert list(out.glob("runs/*/summary.json")), "a first run finishes"
    for sig in (signal.SIGINT, signal.SIGINT, signal.SIGTERM, signal.SIGINT):
        proc.send_signal(sig)
        time.sleep(0.05)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    runs = pd.read_parquet(out / "runs.parquet")
    assert (runs["status"] == "done").sum() >= 1
    assert "--resume runs the rest" in stderr


def test_dry_run_of_ten_thousand_combinations(tmp_path):
    shares = [round(k / 100, 2) for k in range(100)]
    rates = list(range(100, 200))
    sweep = tmp_path / "big.yaml"
    sweep.write_text(
        "schema_version: 1\nname: big\nbase: intersection\n"
        f"axes:\n  drivers.aggressive_share: {shares}\n  demand.veh_per_hour: {rates}\n",
        encoding="utf-8",
    )
    # the work it does, as CPU time of the child processes: a bound, not a benchmark, and
    # one a loaded machine's wall clock cannot break
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    result = cli("sweep", sweep, "--dry-run", timeout=300)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    assert result.returncode == 0, result.stderr
    assert "10000 runs" in result.stdout and "nothing was run" in result.stdout
    assert cpu_s < 30, f"dry run took {cpu_s:.1f} s of CPU"
    assert not (tmp_path / "results").exists()


def test_dry_run_still_finds_a_bad_combination(tmp_path):
    sweep = tmp_path / "bad.yaml"
    sweep.write_text(
        "schema_version: 1\nname: bad\nbase: intersection\n"
        "axes:\n  demand.veh_per_hour: [300, {N2C: 100}, {nowhere: 100}]\n",
        encoding="utf-8",
    )
    result = cli("sweep", sweep, "--dry-run")
    assert result.returncode == 2
    assert "demand.veh_per_hour.nowhere: not an approach" in result.stderr


def test_ctrl_c_while_checking_is_an_orderly_stop(tmp_path):
    shares = [round(k / 100, 2) for k in range(100)]
    rates = list(range(100, 200))
    sweep = tmp_path / "big.yaml"
    sweep.write_text(
        "schema_version: 1\nname: big\nbase: intersection\n"
        f"axes:\n  drivers.aggressive_share: {shares}\n  demand.veh_per_hour: {rates}\n"
        "seeds: 5\n",  # 50,000 runs: checking them takes far longer than the wait below
        encoding="utf-8",
    )
    proc = subprocess.Popen(
        [sys.executable, "-m", "gameplan_sumo.cli", "sweep", sweep, "--out", tmp_path / "o"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    time.sleep(6)  # started, and expanding or checking the runs
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert stderr.strip().endswith("interrupted while checking the sweep; nothing was run")
    assert not (tmp_path / "o").exists()


def test_a_corrupt_run_summary_is_one_line_in_report(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text('{"strategy": "sumo", ', encoding="utf-8")
    result = CliRunner().invoke(main, ["report", str(run)])
    assert result.exit_code == 1
    assert result.output.startswith(f"error: {run / 'summary.json'}: not a readable summary")
    assert result.output.count("\n") == 1
