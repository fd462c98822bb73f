"""profile-eval: scoring at first activation, AUC / Spearman, files (real SUMO for the run)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.study.profile_eval import evaluate, roc_auc, spearman, summarise

from .conftest import SCENARIOS


def test_roc_auc_known_values():
    y = np.array([True, True, False, False])
    assert roc_auc(np.array([0.9, 0.8, 0.1, 0.2]), y) == 1.0
    assert roc_auc(np.array([0.1, 0.2, 0.9, 0.8]), y) == 0.0
    assert roc_auc(np.array([0.5, 0.5, 0.5, 0.5]), y) == 0.5  # ties count half
    assert roc_auc(np.array([0.9, 0.3, 0.5, 0.1]), y) == 0.75
    assert np.isnan(roc_auc(np.array([1.0, 2.0]), np.array([True, True])))
    assert spearman(np.array([1, 2, 3, 4.0]), np.array([10, 20, 30, 40.0])) == pytest.approx(1.0)


def test_summarise_gives_per_seed_values_and_an_interval():
    rows = []
    for seed in (1, 2, 3):
        for k in range(20):
            aggr = k % 2 == 0
            rows.append(
                {
                    "scenario": "x",
                    "network": "n",
                    "seed": seed,
                    "aggressive": aggr,
                    "valuation": 0.8 if aggr else 0.2,
                    "zeta_p": (1.0 if aggr else 0.0) + 0.01 * k,
                }
            )
    result = summarise(pd.DataFrame(rows), ["p"])["x"]["profiles"]["p"]
    assert result["roc_auc"]["per_seed"] == [1.0, 1.0, 1.0]
    assert result["roc_auc"]["mean"] == 1.0 and result["roc_auc"]["ci95"] == 0.0
    assert result["vehicles"] == 60 and result["vehicles_aggressive"] == 30


@pytest.mark.sumo
def test_evaluate_writes_json_scores_and_plot(tmp_path):
    doc = evaluate(
        [SCENARIOS / "merge.yaml"], [1, 2], tmp_path, overrides=["duration_s=240"], workers=2
    )
    result = doc["results"]["merge"]["profiles"]
    assert set(result) == {"cmetric+speed", "cmetric-graph", "speed-ratio", "max-speed-ratio"}
    for r in result.values():
        assert len(r["roc_auc"]["per_seed"]) == 2
        assert 0.0 <= r["roc_auc"]["mean"] <= 1.0
        assert r["vehicles"] > 50
    assert json.loads((tmp_path / "profile_eval.json").read_text()) == json.loads(
        json.dumps(doc, default=str)
    )
    assert (tmp_path / "zeta_by_class.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    scores = pd.read_parquet(tmp_path / "scores.parquet")
    assert scores["full_window"].all() and (scores["observed_s"] >= 5.0).all()
    assert scores.groupby("seed")["vehicle_id"].apply(lambda s: s.is_unique).all(), (
        "one score per vehicle"
    )
    assert {"driver_class", "valuation", "zeta_cmetric+speed", "cmetric+speed_overspeeding"} <= set(
        scores.columns
    )
    for r in result.values():  # the bids as the auctions saw them, under the controller
        at = r["at_auction"]
        assert at["bids"] >= at["auctions"] > 10
        assert 0.0 <= at["roc_auc"]["mean"] <= 1.0
        assert 0.0 <= at["within_auction_concordance"]["mean"] <= 1.0
    bids = pd.read_parquet(tmp_path / "bids.parquet")
    assert {"auction_id", "agents", "vehicle_id", "valuation", "bid_cmetric+speed"} <= set(bids)
    assert doc["measured"]["scored_under"] == ["strategy=gameplan", "compliance=full"]
    assert doc["measured"]["seeds"] == [1, 2] and doc["measured"]["sumo_version"].startswith("1.28")


@pytest.mark.sumo
def test_cli_bad_input_exits_2(tmp_path):
    result = CliRunner().invoke(
        main,
        [
            "profile-eval",
            str(SCENARIOS / "merge.yaml"),
            "--out",
            str(tmp_path / "o"),
            "--set",
            "behavior.profile=tea-leaves",
        ],
    )
    assert result.exit_code == 2
    assert "behavior.profile: unknown profile 'tea-leaves'" in result.output
    assert not (tmp_path / "o").exists()


def test_within_auction_concordance_counts_pairs_ordered_by_valuation():
    from gameplan_sumo.study.profile_eval import within_auction_concordance

    bids = pd.DataFrame(
        {
            "auction_id": [1, 1, 1, 2, 2, 3],
            "valuation": [0.9, 0.5, 0.1, 0.2, 0.8, 0.7],
            "bid": [3.0, 2.0, 2.0, 1.0, 1.0, 9.0],
        }
    )
    # auction 1: (0.9>0.5 ok) (0.9>0.1 ok) (0.5>0.1 tie: half); auction 2: tie: half; 3: alone
    assert within_auction_concordance(bids, "bid") == pytest.approx((1 + 1 + 0.5 + 0.5) / 4)
