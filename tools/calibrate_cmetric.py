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

Prints the values to paste into ``gameplan_sumo/behavior/cmetric.py`` and writes them with
how they were made to ``docs/results/cmetric_calibration.json``.

    python tools/calibrate_cmetric.py --seeds 101 102 103 104 105
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import minimize

from gameplan_sumo.behavior import INDICATORS
from gameplan_sumo.config import load_scenario
from gameplan_sumo.study.profile_eval import roc_auc, score_run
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[101, 102, 103, 104, 105])
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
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
