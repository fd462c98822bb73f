"""``--attach``: the full sumo-gui path and an absolute config, one waiting line, a timeout;
over TraCI only stopped vehicles are resumed (no SUMO errors in the log)."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main

pytestmark = pytest.mark.sumo


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_attach_prints_absolute_paths_waits_and_times_out(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    port = _free_port()
    result = CliRunner().invoke(
        main,
        ["run", "merge", "--attach", str(port), "--attach-timeout", "2", "--out", "rel/run"],
        catch_exceptions=False,
    )
    assert result.exit_code == 1, result.output
    lines = result.output.strip().splitlines()
    command = lines[1].split()
    assert Path(command[0]).is_absolute() and command[0].endswith("sumo-gui")
    assert Path(command[2]).is_absolute() and Path(command[2]).is_file()
    assert command[2].endswith("rel/run/attach.sumocfg") and command[-1] == str(port)
    waiting = [ln for ln in lines if ln.startswith("waiting for SUMO")]
    assert len(waiting) == 1, result.output
    assert "Retrying" not in result.output and "Could not connect" not in result.output
    assert f"no SUMO answered on port {port} within 2 s" in lines[-1]


def test_traci_run_resumes_only_stopped_vehicles(simulate):
    """Frequent releases of vehicles still driving up to their hold: over TraCI SUMO would
    log "Failed to resume" for each one resumed before it stopped."""
    summary, out = simulate(
        "intersection",
        "strategy=gameplan",
        "compliance=incentive",
        "incentive.base_rate_per_s=0.5",
        "duration_s=300",
        backend="traci",
    )
    assert summary.control.auctions > 10
    for log in ("sumo.log", "sumo.console.log"):
        text = (out / log).read_text(errors="replace")
        assert "Failed to resume" not in text and "Error" not in text, log
