"""``gameplan-sumo run … --decision-service URL`` against a real server process gives the
in-process controller's results: the same summary (but wall time), vehicles and auctions."""

from __future__ import annotations

import dataclasses
import json

import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.service.outage import ServiceOutage
from gameplan_sumo.service.process import service_process

pytestmark = pytest.mark.sumo
OUTAGE_KEYS = tuple(f.name for f in dataclasses.fields(ServiceOutage))

SCENARIO = ("intersection", "--strategy", "gameplan", "--set", "duration_s=600")
#: case -> (seed, extra overrides): full compliance, and envious drivers who defect often
#: (a high base rate, so that defections surely happen in 10 minutes).
CASES = {
    "full": (3, ()),
    "incentive": (4, ("--set", "compliance=incentive", "--set", "incentive.base_rate_per_s=1")),
}


@pytest.fixture(scope="module")
def service_url():
    with service_process() as url:
        yield url


def _run(out, seed, extra, *service):
    args = ["run", *SCENARIO, *extra, "--seed", str(seed), "--out", str(out), "--quiet", *service]
    result = CliRunner().invoke(main, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize("case", list(CASES))
def test_decision_service_run_equals_the_in_process_run(service_url, tmp_path, case):
    seed, extra = CASES[case]
    local = _run(tmp_path / "local", seed, extra)
    remote = _run(tmp_path / "remote", seed, extra, "--decision-service", service_url)
    assert local["auctions"] > 50, "the scenario must exercise the auctions"
    if case == "incentive":
        assert local["defections"] > 0, "the case must exercise defections"
    assert remote["service_outages"] == 0 and remote["service_steps_without"] == 0
    ignore = ("wall_s", "net_file", *OUTAGE_KEYS)
    assert {k: v for k, v in remote.items() if k not in ignore} == {
        k: v for k, v in local.items() if k not in ignore
    }
    for table in ("vehicles.parquet", "auctions.parquet"):
        pd.testing.assert_frame_equal(
            pd.read_parquet(tmp_path / "remote" / table),
            pd.read_parquet(tmp_path / "local" / table),
        )
