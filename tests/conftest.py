"""Shared fixtures. Networks are built into a per-session cache, never the user's."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

_CACHE = tempfile.mkdtemp(prefix="gameplan-sumo-test-cache-")
os.environ["GAMEPLAN_SUMO_CACHE"] = _CACHE

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"


@pytest.fixture
def scenario_file(tmp_path: Path):
    """Write a scenario YAML (text) into tmp_path and return its path."""

    def write(text: str, name: str = "scn.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write


@pytest.fixture
def simulate(tmp_path: Path):
    """Run a scenario (path or bundled name) with overrides in real SUMO; return (summary, folder)."""
    from gameplan_sumo.config import load_scenario
    from gameplan_sumo.run import prepare_run, run

    counter = iter(range(1000))

    def go(scenario: str | Path, *overrides: str, backend: str = "libsumo", **kwargs):
        path = scenario if isinstance(scenario, Path) else SCENARIOS / f"{scenario}.yaml"
        prep = prepare_run(load_scenario(path, overrides))
        out = tmp_path / f"run{next(counter)}"
        return run(prep, out, backend=backend, **kwargs), out

    return go


def make_snapshot(t, vehicles, next_edge=None):
    """A Snapshot from (id, lane, lane_pos, speed) tuples; positions and headings zero;
    ``next_edge(lane)`` gives each vehicle's next route edge when given (a fifth element of a
    tuple, its own next edge, takes precedence)."""
    from gameplan_sumo.model.snapshot import Snapshot

    if not vehicles:
        return Snapshot.empty(t)
    ids, lanes, pos, speed = zip(*(v[:4] for v in vehicles), strict=True)
    n = len(ids)
    nxt = ()
    if next_edge or any(len(v) > 4 for v in vehicles):
        nxt = tuple(
            v[4] if len(v) > 4 else (next_edge(v[1]) if next_edge else "") for v in vehicles
        )
    zeros = np.zeros(n)
    return Snapshot(
        t, ids, zeros, zeros, np.array(speed, float), zeros, lanes, np.array(pos, float), nxt
    )
