"""Golden figures of a tiny fixed-seed run: catches silent changes in demand, drivers or metrics.

If a change is meant to alter behaviour, regenerate with
``python -m tests.test_golden`` and say why in the commit message.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.sumo

GOLDEN = Path(__file__).parent / "data" / "golden_intersection_600s.json"
OVERRIDES = ("duration_s=600", "seed=4")
KEYS = (
    "vehicles_planned",
    "vehicles_aggressive",
    "vehicles_departed",
    "vehicles_arrived",
    "collisions",
    "deadlocks",
    "mean_time_loss_s",
    "p95_time_loss_s",
    "mean_waiting_time_s",
    "crossings_per_junction",
    "sim_end_s",
)


def golden_figures(out: Path) -> dict:
    from gameplan_sumo.runner import prepare_run, run
    from gameplan_sumo.scenario import load_scenario

    root = Path(__file__).resolve().parent.parent
    summary = run(
        prepare_run(load_scenario(root / "scenarios" / "intersection.yaml", OVERRIDES)), out
    )
    return {k: summary[k] for k in KEYS}


def test_golden_intersection(tmp_path):
    assert golden_figures(tmp_path) == json.loads(GOLDEN.read_text())


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        GOLDEN.write_text(json.dumps(golden_figures(Path(tmp)), indent=2, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN}", file=sys.stderr)
