"""Golden figures of tiny fixed-seed runs: catch silent changes in demand, drivers, the
controller or the metrics.

One run under SUMO's own rules and one per controlled case (holds, auctions, releases,
flowing lanes, defections), with the default model. If a change is meant to alter
behaviour, regenerate with ``python -m tests.test_golden`` and say why in the commit message.

The first studies' human model (envy of hidden valuations, blind defectors, noise-free
styles, bids from the current zeta) survives as ablation settings; with them the runs must
still give the figures recorded before the model changed (``golden_first_model_*``).
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from pathlib import Path

import pandas as pd
import pytest

pytestmark = pytest.mark.sumo

DATA = Path(__file__).parent / "data"
GOLDEN = DATA / "golden_intersection_600s.json"
GOLDEN_CONTROLLED = DATA / "golden_controlled_600s.json"
OVERRIDES = ("duration_s=600", "seed=4")
#: The first studies' model, as ablation settings.
FIRST_MODEL = (
    "incentive.trigger=envy-oracle",
    "incentive.hazard=blind",
    "incentive.base_rate_per_s=0.05",
    "drivers.style_noise=0",
    "drivers.speed_dev=0",
    "behavior.bid_memory=current",
)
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
    "total_delay_veh_h",
    "crossings_per_junction",
    "sim_end_s",
)
CONTROLLED_KEYS = (
    *KEYS,
    "auctions",
    "defections",
    "forced_releases",
    "refused_commands",
    "time_welfare",
    "welfare_efficiency",
)
#: case -> (bundled scenario, overrides): every network, a profile bidder and a money bidder.
CONTROLLED = {
    "intersection-gameplan": ("intersection", ("strategy=gameplan", "compliance=incentive")),
    "intersection-economic": ("intersection", ("strategy=economic", "compliance=incentive")),
    "roundabout-gameplan": ("roundabout", ("strategy=gameplan", "compliance=incentive")),
    "merge-fifo": ("merge", ("strategy=fifo", "compliance=incentive")),
}


def _run(scenario: str, overrides: tuple[str, ...], out: Path):
    from gameplan_sumo.config import load_scenario
    from gameplan_sumo.run import prepare_run, run

    root = Path(__file__).resolve().parent.parent
    path = root / "scenarios" / f"{scenario}.yaml"
    return run(prepare_run(load_scenario(path, (*OVERRIDES, *overrides))), out)


def _digest(frame: pd.DataFrame, columns: list[str]) -> str:
    """A hash of some columns, floats rounded to 6 digits (platform-stable)."""
    rows = frame[columns].to_dict("records")
    text = json.dumps(rows, sort_keys=True, default=lambda x: round(float(x), 6))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def golden_figures(out: Path, model: tuple[str, ...] = ()) -> dict:
    summary = _run("intersection", model, out)
    return {k: summary.to_dict()[k] for k in KEYS}


def controlled_figures(case: str, out: Path, model: tuple[str, ...] = ()) -> dict:
    scenario, overrides = CONTROLLED[case]
    summary = _run(scenario, (*overrides, *model), out)
    figures = {k: summary.to_dict()[k] for k in CONTROLLED_KEYS}
    vehicles = pd.read_parquet(out / "vehicles.parquet")
    auctions = pd.read_parquet(out / "auctions.parquet")
    auctions["bids"] = auctions["bids"].map(lambda b: [round(float(x), 6) for x in b])
    auctions["order"] = auctions["order"].map(list)
    figures["vehicles_digest"] = _digest(
        vehicles, ["vehicle_id", "arrival_s", "time_loss_s", "collisions"]
    )
    figures["auctions_digest"] = _digest(auctions, ["junction", "time_s", "order", "bids"])
    return figures


def test_golden_intersection(tmp_path):
    assert golden_figures(tmp_path) == json.loads(GOLDEN.read_text())


@pytest.mark.parametrize("case", sorted(CONTROLLED))
def test_golden_controlled(case, tmp_path):
    assert controlled_figures(case, tmp_path) == json.loads(GOLDEN_CONTROLLED.read_text())[case]


def test_first_model_reproduces_its_figures(tmp_path):
    first = json.loads((DATA / "golden_first_model_intersection_600s.json").read_text())
    assert golden_figures(tmp_path / "sumo", FIRST_MODEL) == first
    first = json.loads((DATA / "golden_first_model_controlled_600s.json").read_text())
    for case in ("intersection-gameplan", "roundabout-gameplan"):
        assert controlled_figures(case, tmp_path / case, FIRST_MODEL) == first[case], case


def _regenerate_first_model_controlled(tmp: Path) -> Path:
    """The first model's controlled runs move with the controller (not with the human
    model they guard): ``python -m tests.test_golden --first-model`` after a controller
    change that is meant to move them, saying why in the commit message."""
    path = DATA / "golden_first_model_controlled_600s.json"
    cases = json.loads(path.read_text())
    doc = {c: controlled_figures(c, tmp / f"first-{c}", FIRST_MODEL) for c in sorted(cases)}
    path.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
    return path


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        if "--first-model" in sys.argv:
            print(f"wrote {_regenerate_first_model_controlled(Path(tmp))}", file=sys.stderr)
            sys.exit(0)
        GOLDEN.write_text(json.dumps(golden_figures(Path(tmp)), indent=2, sort_keys=True) + "\n")
        doc = {c: controlled_figures(c, Path(tmp) / c) for c in sorted(CONTROLLED)}
        GOLDEN_CONTROLLED.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN} and {GOLDEN_CONTROLLED}", file=sys.stderr)
