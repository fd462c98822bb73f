"""Calibrate CMetric's indicator scales and weights on calibration seeds (never the evaluation seeds).

0. Overspeed threshold: the ratio speed / limit above which speeding counts, chosen from a
   grid to maximise the mean per-network ROC AUC of the overspeeding indicator alone.
1. Scales: each indicator's 95th percentile among drivers of an all-conservative population
   (flows on the three bundled networks), so 1.0 means "as extreme as the top 5 % of
   normal drivers" (the 99th percentile, then 1.0, where the 95th is zero).
2. Weights: a logistic regression with non-negative weights of "aggressive" on the scaled
   indicators, pooled over the three networks at 33 % aggressive; weights are normalised to
   sum to the number of indicators. Done twice: for ``cmetric`` (every indicator) and for
   ``cmetric-graph`` (the centrality indicators only).

``--objective within-auction`` fits the weights for ranking within an auction instead:
runs under the GamePlan controller (full compliance, the project's default profile and
bid memory deciding the auctions), records each vehicle's raw indicators at the moment its
bid was set (``zone-entry``: the first step inside a control zone; exact, not a proxy),
and minimises a pairwise (conditional) logistic loss over every (aggressive, conservative)
pair of agents of the same auction, log(1 + exp(-(x_a - x_c) . w)), w >= 0, pooled over the
three networks at 33 % aggressive. Scales and the overspeed threshold are the calibrated
defaults (``DEFAULT_SCALES``, ``behavior.overspeed_threshold``), not refitted; weights are
normalised as above. ``--bid-indicators first-activation`` uses the indicators at first
activation joined by vehicle id instead (the proxy). Writes
``docs/results/cmetric_calibration_within_auction.json``; changes no default.

Prints the values to paste into ``gameplan_sumo/behavior/cmetric.py`` and writes them with
how they were made to ``docs/results/cmetric_calibration.json``.

    python tools/calibrate_cmetric.py --seeds 101 102 103 104 105
    python tools/calibrate_cmetric.py --objective within-auction --workers 1
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import minimize

from gameplan_sumo.behavior import INDICATORS, context_for, make_profile
from gameplan_sumo.behavior.bids import BidMemory
from gameplan_sumo.behavior.cmetric import DEFAULT_SCALES, DEFAULT_WEIGHTS, GRAPH_DEFAULT_WEIGHTS
from gameplan_sumo.config import load_scenario
from gameplan_sumo.model.agents import ActiveAgentIndex
from gameplan_sumo.run import prepare_run, run
from gameplan_sumo.run.files import AUCTIONS, VEHICLES
from gameplan_sumo.study.profile_eval import (
    SCORED_UNDER,
    ActivationRecorder,
    _auction_bids,
    roc_auc,
    score_run,
    within_auction_concordance,
)
from gameplan_sumo.sumo.binaries import sumo_version

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ("intersection", "roundabout", "merge")
GRAPH = tuple(k for k in INDICATORS if k != "overspeeding")
THRESHOLDS = (0.8, 0.85, 0.9, 0.95, 1.0)


def scored(job: tuple[str, int, float]) -> pd.DataFrame:
    name, seed, share = job
    # threshold 0: the overspeeding column holds the raw windowed max of speed / limit
    overrides = [
        f"seed={seed}",
        f"drivers.aggressive_share={share}",
        "behavior.overspeed_threshold=0",
    ]
    overrides += [f"behavior.weights.{k}=1" for k in INDICATORS]
    overrides += [f"behavior.scales.{k}=1" for k in INDICATORS]
    return score_run(
        load_scenario(ROOT / "scenarios" / f"{name}.yaml", overrides), ["cmetric+speed"]
    )


def fit_weights(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Non-negative logistic regression (with intercept) of y on the columns of x."""

    def loss(theta: np.ndarray) -> tuple[float, np.ndarray]:
        z = theta[0] + x @ theta[1:]
        p = 1.0 / (1.0 + np.exp(-z))
        eps = 1e-12
        value = -np.mean(y * np.log(p + eps) + (1 - y) * np.log(1 - p + eps))
        grad_z = (p - y) / len(y)
        return value, np.concatenate([[grad_z.sum()], x.T @ grad_z])

    bounds = [(None, None)] + [(0.0, None)] * x.shape[1]
    res = minimize(loss, np.zeros(x.shape[1] + 1), jac=True, bounds=bounds, method="L-BFGS-B")
    return res.x[1:]


PROFILE = "cmetric+speed"
RAW = "raw"  # the same profile at threshold 0, unit weights and scales: raw indicators


class _KeepLast:
    """A profile wrapper that keeps its last scores (for the indicators behind them)."""

    def __init__(self, profile) -> None:
        self.profile, self.last = profile, None

    def update(self, snap, rows=None):
        self.last = self.profile.update(snap, rows)
        return self.last


@dataclasses.dataclass
class BidIndicatorRecorder(ActivationRecorder):
    """ActivationRecorder that also keeps every vehicle's raw indicators at the step its
    zone-entry bid was set (first step inside any control zone, as ``BidMemory``)."""

    at_bid: dict[str, dict[str, float]] = dataclasses.field(default_factory=dict)

    def observe(self, snap) -> None:
        super().observe(snap)
        sc = self.profiles[RAW].last
        zones, kept = self.index, self.at_bid
        for i, (vid, lane) in enumerate(zip(snap.ids, snap.lane, strict=True)):
            if vid in kept or lane not in zones.lanes:
                continue
            if zones.in_zone(lane, snap.lane_pos_m[i]):
                kept[vid] = {k: float(sc.indicators[k][i]) for k in INDICATORS}


def scored_at_auction(
    job: tuple[str, int, float, tuple[str, ...]],
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One run under the GamePlan controller (the scenario's profile, with ``overrides``,
    decides the auctions). Returns (at auction: one row per agent of every auction, with the
    profile's actual bid and the raw indicators at bid time ``bid_<ind>`` and at first
    activation ``act_<ind>``; first activation rows with raw indicators)."""
    name, seed, share, overrides = job
    s = load_scenario(
        ROOT / "scenarios" / f"{name}.yaml",
        [*SCORED_UNDER, f"seed={seed}", f"drivers.aggressive_share={share}", *overrides],
    )
    if s.behavior.bid_memory != "zone-entry":
        raise SystemExit("--objective within-auction records indicators at zone entry")
    prep = prepare_run(s, ssm=False)
    context = context_for(prep.network, s.step_length_s, s.speed_limit_m_s)
    raw_cfg = dataclasses.replace(
        s.behavior,
        overspeed_threshold=0.0,
        weights={k: 1.0 for k in INDICATORS},
        scales={k: 1.0 for k in INDICATORS},
    )
    profiles = {
        PROFILE: make_profile(PROFILE, s.behavior, context),
        RAW: _KeepLast(make_profile(PROFILE, raw_cfg, context)),
    }
    index = ActiveAgentIndex(prep.network.junctions.values(), s.control.zone_length_m)
    memories = {PROFILE: BidMemory(s.behavior.bid_memory, index)}
    recorder = BidIndicatorRecorder(profiles, memories, index, s.behavior.window_s)
    with tempfile.TemporaryDirectory(prefix="gameplan-sumo-calib-") as tmp:
        run(prep, Path(tmp), observers=[recorder])
        truth = pd.read_parquet(
            Path(tmp) / VEHICLES, columns=["vehicle_id", "aggressive", "valuation"]
        )
        auctions = pd.read_parquet(
            Path(tmp) / AUCTIONS, columns=["auction_id", "junction", "time_s", "order"]
        )
    at_bid = pd.DataFrame.from_dict(recorder.at_bid, orient="index").add_prefix("bid_")
    at_bid.index.name = "vehicle_id"
    act = pd.DataFrame(recorder.rows)
    act = act.rename(columns={f"{RAW}_{k}": f"act_{k}" for k in INDICATORS})
    act = act[["vehicle_id", "full_window", *(f"act_{k}" for k in INDICATORS)]]
    at_auction = (
        _auction_bids(auctions, recorder.bids, [PROFILE])
        .merge(truth, on="vehicle_id", how="inner")
        .merge(at_bid.reset_index(), on="vehicle_id", how="left")
        .merge(act, on="vehicle_id", how="left")
    )
    act = act.merge(truth, on="vehicle_id", how="inner")
    for frame in (at_auction, act):
        frame.insert(0, "seed", seed)
        frame.insert(0, "scenario", name)
    return at_auction, act


def auction_pairs(frame: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """Row indices (aggressive, conservative) of every such pair of agents of one auction."""
    agg, con = [], []
    pos = np.arange(len(frame))
    y = frame["aggressive"].to_numpy(bool)
    for _key, rows in frame.groupby(["scenario", "seed", "auction_id"], sort=False).indices.items():
        a, c = pos[rows][y[rows]], pos[rows][~y[rows]]
        if len(a) and len(c):
            aa, cc = np.meshgrid(a, c, indexing="ij")
            agg.append(aa.ravel())
            con.append(cc.ravel())
    if not agg:
        return np.empty(0, dtype=int), np.empty(0, dtype=int)
    return np.concatenate(agg), np.concatenate(con)


def fit_pairwise(d: np.ndarray) -> np.ndarray:
    """Non-negative w minimising mean log(1 + exp(-d @ w)), d = x_aggressive - x_conservative
    per within-auction pair (conditional logistic: the intercept cancels)."""

    def loss(w: np.ndarray) -> tuple[float, np.ndarray]:
        z = d @ w
        value = np.mean(np.logaddexp(0.0, -z))
        grad = -(d.T @ (1.0 / (1.0 + np.exp(z)))) / len(z)
        return value, grad

    res = minimize(
        loss, np.zeros(d.shape[1]), jac=True, bounds=[(0.0, None)] * d.shape[1], method="L-BFGS-B"
    )
    return res.x


def pair_concordance(bids: np.ndarray, agg: np.ndarray, con: np.ndarray) -> float:
    """Share of within-auction (aggressive, conservative) pairs with the aggressive agent
    bidding higher (ties half)."""
    if len(agg) == 0:
        return float("nan")
    diff = bids[agg] - bids[con]
    return float(np.mean((diff > 0) + 0.5 * (diff == 0)))


def bid_metrics(frame: pd.DataFrame, bids: np.ndarray) -> dict[str, dict[str, float]]:
    """Per network: class concordance within auctions (pairs pooled over seeds), the
    project's valuation concordance and ROC AUC of the bids at auction (means over seeds)."""
    out = {}
    frame = frame.assign(_bid=bids)
    for n in SCENARIOS:
        g = frame[frame["scenario"] == n].reset_index(drop=True)
        if g.empty:
            continue
        agg, con = auction_pairs(g)
        per_seed = list(g.groupby("seed"))
        out[n] = {
            "class_concordance": round(pair_concordance(g["_bid"].to_numpy(), agg, con), 4),
            "valuation_concordance": round(
                float(np.mean([within_auction_concordance(s, "_bid") for _k, s in per_seed])), 4
            ),
            "roc_auc_at_auction": round(
                float(
                    np.mean(
                        [
                            roc_auc(s["_bid"].to_numpy(), s["aggressive"].to_numpy(bool))
                            for _k, s in per_seed
                        ]
                    )
                ),
                4,
            ),
            "pairs": int(len(agg)),
            "bids": int(len(g)),
            "auctions": int(g.groupby(["seed", "auction_id"]).ngroups),
        }
    return out


def indicator_matrix(frame: pd.DataFrame, prefix: str, threshold: float) -> np.ndarray:
    """Raw indicators of ``frame`` (columns ``<prefix><ind>``), thresholded and scaled as
    the profile does with the calibrated defaults."""
    x = frame[[f"{prefix}{k}" for k in INDICATORS]].to_numpy(float).copy()
    o = INDICATORS.index("overspeeding")
    x[:, o] = np.maximum(x[:, o] - threshold, 0.0)
    return x / np.array([DEFAULT_SCALES[k] for k in INDICATORS])


def weight_vector(weights: dict[str, float]) -> np.ndarray:
    return np.array([weights.get(k, 0.0) for k in INDICATORS])


def main_within_auction(args: argparse.Namespace) -> int:
    jobs = [(n, s, 0.33, ()) for n in SCENARIOS for s in args.seeds]
    with ProcessPoolExecutor(args.workers) as pool:
        frames = list(pool.map(scored_at_auction, jobs))
    at_auction = pd.concat([a for a, _ in frames], ignore_index=True)
    threshold = load_scenario(ROOT / "scenarios" / "intersection.yaml").behavior.overspeed_threshold
    prefix = "bid_" if args.bid_indicators == "zone-entry" else "act_"
    usable = at_auction[f"{prefix}overspeeding"].notna()
    if prefix == "act_":  # as score_run: only vehicles scored after a full window
        usable &= at_auction["full_window"].fillna(False).astype(bool)
    frame = at_auction[usable].reset_index(drop=True)
    x = indicator_matrix(frame, prefix, threshold)
    x_bid = indicator_matrix(frame.fillna(0.0), "bid_", threshold)  # what the bids are made of
    agg, con = auction_pairs(frame)
    d = x[agg] - x[con]
    weights = {}
    for variant, names in (("cmetric+speed", INDICATORS), ("cmetric-graph", GRAPH)):
        use = np.array([k in names for k in INDICATORS])
        w = np.zeros(len(INDICATORS))
        w[use] = fit_pairwise(d[:, use])
        w = w * use.sum() / w.sum() if w.sum() > 0 else use.astype(float)
        weights[variant] = {k: round(float(v), 4) for k, v in zip(INDICATORS, w, strict=True)}
    sets = {
        "pooled (DEFAULT_WEIGHTS)": DEFAULT_WEIGHTS,
        "within-auction": weights["cmetric+speed"],
        "graph pooled (GRAPH_DEFAULT_WEIGHTS)": GRAPH_DEFAULT_WEIGHTS,
        "graph within-auction": weights["cmetric-graph"],
    }
    # recorded bids vs bids rebuilt from the indicators at zone entry (checks the capture)
    rebuilt = x_bid @ weight_vector(DEFAULT_WEIGHTS)
    actual = frame[f"bid_{PROFILE}"].to_numpy()
    doc = {
        "command": shlex.join(["python", *sys.argv]),
        "sumo_version": sumo_version(),
        "calibration_seeds": args.seeds,
        "objective": "pairwise logistic loss over (aggressive, conservative) agents of one "
        "auction, non-negative weights, pooled networks at 33 % aggressive",
        "runs_under": [*SCORED_UNDER, "project default profile, weights and bid memory"],
        "indicators_at": args.bid_indicators,
        "scales": DEFAULT_SCALES,
        "overspeed_threshold": threshold,
        "agents_at_auction": int(len(at_auction)),
        "agents_used": int(len(frame)),
        "pairs": int(len(agg)),
        "rebuilt_bid_max_abs_error": float(np.max(np.abs(rebuilt - actual)))
        if len(frame)
        else None,
        "DEFAULT_WEIGHTS": weights["cmetric+speed"],
        "GRAPH_DEFAULT_WEIGHTS": weights["cmetric-graph"],
        "in_sample_at_auction": {
            label: bid_metrics(frame, x_bid @ weight_vector(w)) for label, w in sets.items()
        },
    }
    out = ROOT / "docs" / "results" / "cmetric_calibration_within_auction.json"
    if args.bid_indicators != "zone-entry":
        out = out.with_name("cmetric_calibration_within_auction_proxy.json")
    out.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    if args.save_rows:
        at_auction.to_parquet(args.save_rows)
    print(json.dumps(doc, indent=2))
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[101, 102, 103, 104, 105])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--objective",
        choices=("pooled", "within-auction"),
        default="pooled",
        help="pooled: class separation over all vehicles at first activation (the defaults); "
        "within-auction: ranking of aggressive over conservative agents of one auction",
    )
    ap.add_argument(
        "--bid-indicators",
        choices=("zone-entry", "first-activation"),
        default="zone-entry",
        help="within-auction: indicators when the bid was set, or at first activation (proxy)",
    )
    ap.add_argument("--save-rows", type=Path, help="within-auction: write the agent rows here")
    args = ap.parse_args()
    if args.objective == "within-auction":
        return main_within_auction(args)
    cols = [f"cmetric_{k}" for k in INDICATORS]
    with ProcessPoolExecutor(args.workers) as pool:
        normal = pd.concat(pool.map(scored, [(n, s, 0.0) for n in SCENARIOS for s in args.seeds]))
        mixed = pd.concat(pool.map(scored, [(n, s, 0.33) for n in SCENARIOS for s in args.seeds]))

    def per_network_auc(values: np.ndarray, frame: pd.DataFrame) -> dict[str, float]:
        y = frame["aggressive"].to_numpy(bool)
        return {
            n: roc_auc(
                values[(frame["scenario"] == n).to_numpy()], y[(frame["scenario"] == n).to_numpy()]
            )
            for n in SCENARIOS
        }

    raw = mixed["cmetric_overspeeding"].to_numpy()
    by_threshold = {
        t: float(np.mean(list(per_network_auc(np.maximum(raw - t, 0), mixed).values())))
        for t in THRESHOLDS
    }
    threshold = max(by_threshold, key=by_threshold.get)
    for frame in (normal, mixed):
        frame["cmetric_overspeeding"] = np.maximum(frame["cmetric_overspeeding"] - threshold, 0.0)
    scales = {}
    for k, c in zip(INDICATORS, cols, strict=True):
        p95, p99 = np.percentile(normal[c], [95, 99])
        scales[k] = float(p95 if p95 > 0 else p99 if p99 > 0 else 1.0)
    x_all = mixed[cols].to_numpy() / np.array([scales[k] for k in INDICATORS])
    y = mixed["aggressive"].to_numpy(float)
    weights, aucs = {}, {}
    for variant, names in (("cmetric+speed", INDICATORS), ("cmetric-graph", GRAPH)):
        use = np.array([k in names for k in INDICATORS])
        w = np.zeros(len(INDICATORS))
        w[use] = fit_weights(x_all[:, use], y)
        w = w * use.sum() / w.sum() if w.sum() > 0 else use.astype(float)
        weights[variant] = {k: round(float(v), 4) for k, v in zip(INDICATORS, w, strict=True)}
        aucs[variant] = {n: round(a, 4) for n, a in per_network_auc(x_all @ w, mixed).items()}
    scales = {k: round(v, 6) for k, v in scales.items()}
    doc = {
        "command": shlex.join(["python", *sys.argv]),
        "sumo_version": sumo_version(),
        "calibration_seeds": args.seeds,
        "scales_from": "95th percentile among all drivers at 0 % aggressive (flows, bundled scenarios)",
        "weights_from": "non-negative logistic regression at 33 % aggressive, pooled networks",
        "vehicles": {"scales": int(len(normal)), "weights": int(len(mixed))},
        "overspeed_threshold": threshold,
        "mean_auc_by_overspeed_threshold": {str(t): round(a, 4) for t, a in by_threshold.items()},
        "DEFAULT_SCALES": scales,
        "DEFAULT_WEIGHTS": weights["cmetric+speed"],
        "GRAPH_DEFAULT_WEIGHTS": weights["cmetric-graph"],
        "in_sample_auc": aucs,
    }
    out = ROOT / "docs" / "results" / "cmetric_calibration.json"
    out.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(doc, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
