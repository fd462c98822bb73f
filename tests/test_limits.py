"""Limits that bound a run's memory (issue 22): a run plans at most MAX_PLANNED_VEHICLES,
refused before anything is planned; ``validate`` of the largest accepted run stays within
seconds and a few hundred MB (measured in a fresh process: a bound, not a benchmark)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

from gameplan_sumo.config.checks import MAX_PLANNED_VEHICLES
from gameplan_sumo.config.loading import load_scenario
from gameplan_sumo.model.errors import ScenarioError

from .conftest import ROOT

WEEK_S = 7 * 86400

# runs `gameplan-sumo validate ARGS` as its only child and prints its peak memory
MEASURE = """
import json, resource, subprocess, sys, time
start = time.monotonic()
p = subprocess.run([sys.executable, "-m", "gameplan_sumo.cli", "validate", *sys.argv[1:]],
                   capture_output=True, text=True)
print(json.dumps({"rc": p.returncode, "out": p.stdout, "err": p.stderr,
                  "s": time.monotonic() - start,
                  "mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}))
"""


def validate(*args: str) -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-c", MEASURE, *args], capture_output=True, text=True, env=env, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_a_week_at_the_highest_flow_is_refused_before_planning():
    start = time.monotonic()
    r = validate(
        "intersection", "--set", f"duration_s={WEEK_S}", "--set", "demand.veh_per_hour=20000"
    )
    assert r["rc"] == 2, r
    assert r["err"].startswith("error: demand.veh_per_hour:") and "at most 50,000" in r["err"]
    assert time.monotonic() - start < 30


@pytest.mark.sumo
def test_validate_of_the_largest_accepted_run_is_bounded():
    assert validate("intersection")["rc"] == 0  # the network built into the cache first
    # 4 approaches for a week, just under the bound
    rate = 0.998 * MAX_PLANNED_VEHICLES / (4 * WEEK_S / 3600)
    r = validate(
        "intersection", "--set", f"duration_s={WEEK_S}", "--set", f"demand.veh_per_hour={rate:.4f}"
    )
    assert r["rc"] == 0, r["err"]
    planned = int(r["out"].split(" vehicles planned")[0].rsplit(" ", 1)[-1])
    assert 0.95 * MAX_PLANNED_VEHICLES < planned < 1.05 * MAX_PLANNED_VEHICLES
    assert r["s"] < 10, f"validate took {r['s']:.1f} s"
    assert r["mb"] < 500, f"validate peaked at {r['mb']:.0f} MB"


def test_episodes_beyond_the_bound_are_a_schema_error():
    with pytest.raises(ScenarioError, match=r"^.*demand\.episode_count: 60 episodes of 1000"):
        load_scenario(
            "intersection",
            [
                "demand.mode=episode",
                "demand.episode_vehicles=1000",
                "demand.episode_count=60",
                "demand.episode_interval_s=10",
            ],
        )
