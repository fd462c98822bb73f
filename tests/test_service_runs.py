"""``run --decision-service`` as an operator runs it, against real server processes on
127.0.0.1: two runs at once on one server each give exactly their in-process results (and
delete their areas at the end); a server killed and restarted mid-run leaves the run
finishing with exit 0 and the outage recorded in its summary."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import time

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.service.outage import ServiceOutage
from gameplan_sumo.service.process import ServiceProcess, free_port

from .test_service import send

pytestmark = pytest.mark.sumo
SCENARIO = ("intersection", "--strategy", "gameplan", "--set", "duration_s=300")
IGNORE = ("wall_s", "net_file", *(f.name for f in dataclasses.fields(ServiceOutage)))


def args(out, seed, *extra):
    return ["run", *SCENARIO, "--seed", str(seed), "--out", str(out), "--quiet", *extra]


def summary(out):
    return json.loads((out / "summary.json").read_text())


def local_run(out, seed):
    result = CliRunner().invoke(main, args(out, seed), catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return summary(out)


def remote_run(out, seed, url) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "gameplan_sumo.cli", *args(out, seed, "--decision-service", url)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env)


def finish(proc: subprocess.Popen, timeout_s: float = 240) -> str:
    output, _ = proc.communicate(timeout=timeout_s)
    text = output.decode(errors="replace")
    assert proc.returncode == 0, text
    return text


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    folder = tmp_path_factory.mktemp("svc-runs")
    # on a loaded machine a slow decision must not count as an outage here (a decision past
    # its deadline has its own test in test_service_areas.py)
    (folder / "service.yaml").write_text("decision_deadline_s: 60\n")
    service = ServiceProcess("--config", str(folder / "service.yaml"), log=folder / "service.log")
    service.start()
    yield service
    service.stop()


def test_two_runs_at_once_each_get_their_in_process_results(server, tmp_path):
    seeds = (2, 3)
    runs = [remote_run(tmp_path / f"remote{s}", s, server.url) for s in seeds]
    for proc in runs:
        finish(proc)
    for s in seeds:
        local = local_run(tmp_path / f"local{s}", s)
        remote = summary(tmp_path / f"remote{s}")
        assert local["auctions"] > 20, "the runs must exercise the auctions"
        assert remote["service_outages"] == 0
        assert {k: v for k, v in remote.items() if k not in IGNORE} == {
            k: v for k, v in local.items() if k not in IGNORE
        }
        pd.testing.assert_frame_equal(
            pd.read_parquet(tmp_path / f"remote{s}" / "auctions.parquet"),
            pd.read_parquet(tmp_path / f"local{s}" / "auctions.parquet"),
        )
    assert send(server.url, "GET", "/v1/areas")[1]["areas"] == []  # each deleted its own


def test_a_run_survives_a_server_restart_and_records_the_outage(server, tmp_path):
    proc = remote_run(tmp_path / "run", 5, server.url)
    deadline = time.monotonic() + 120
    while True:  # kill the server once the run is well under way
        assert proc.poll() is None and time.monotonic() < deadline, "the run never got going"
        areas = send(server.url, "GET", "/v1/areas")[1]["areas"]
        if areas and (areas[0]["last_time_s"] or 0) > 40:
            break
        time.sleep(0.05)
    server.kill()
    time.sleep(1.0)
    server.start()
    finish(proc)
    figures = summary(tmp_path / "run")
    assert figures["service_outages"] >= 1 and figures["service_reregistrations"] >= 1
    assert figures["service_outage_s"] > 0.5
    assert figures["vehicles_arrived"] > 0 and figures["auctions"] > 0
    assert send(server.url, "GET", "/v1/areas")[1]["areas"] == []


def test_an_unreachable_service_ends_the_run_with_one_clear_line(tmp_path):
    url = f"http://127.0.0.1:{free_port()}"  # nothing listens there
    result = CliRunner().invoke(
        main, args(tmp_path / "run", 2, "--set", "duration_s=20", "--decision-service", url)
    )
    assert result.exit_code not in (0, None) and "Traceback" not in result.output
    (line,) = [x for x in result.output.splitlines() if x.strip()]
    assert line.startswith(f"error: run failed: decision service {url}: POST /v1/areas:")
    assert (tmp_path / "run" / "error.json").exists()
    assert not (tmp_path / "run" / "summary.json").exists()
