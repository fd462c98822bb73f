"""How well do behaviour profiles recover the hidden driving styles? (``gameplan-sumo profile-eval``)

Each run is observed by every registered profile at once, on the same trajectories. A
vehicle is scored at the moment the auction would use its zeta: the first step it is an
active agent (lead vehicle inside the control zone) at any observed junction, provided it
has been watched for a full window by then. Scores are compared with the ground truth
written by the run (``vehicles.parquet``): ROC AUC of aggressive vs conservative, and
Spearman's rho of zeta with the hidden valuation, per seed; then mean and 95 % t-interval
across seeds.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from ..behavior import BehaviorProfile, available_profiles, context_for, make_profile
from ..behavior.bids import BidMemory
from ..behavior.cmetric import DEFAULT_SCALES, DEFAULT_WEIGHTS, GRAPH_DEFAULT_WEIGHTS
from ..config.loading import load_scenario
from ..config.schema import Scenario
from ..model.agents import ActiveAgentIndex
from ..model.snapshot import Snapshot
from ..run import PreparedRun, prepare_run, run
from ..run.files import AUCTIONS, VEHICLES, write_atomic, write_json, write_parquet
from ..sumo.binaries import sumo_version
from .pool import local_executor
from .stats import mean_ci


@dataclass
class ActivationRecorder:
    """Observer: updates every profile each step, records zeta at first activation, and
    the bid each profile would give (through the scenario's bid memory) to every active
    agent at every step, for joining with the auctions after the run."""

    profiles: dict[str, BehaviorProfile]
    memories: dict[str, BidMemory]
    index: ActiveAgentIndex
    window_s: float
    rows: list[dict] = field(default_factory=list)
    #: (junction, time [s], vehicle) -> bid per profile, for every active agent.
    bids: dict[tuple[str, float, str], dict[str, float]] = field(default_factory=dict)
    _done: set[str] = field(default_factory=set)

    @classmethod
    def for_run(cls, prep: PreparedRun, profile_names: Sequence[str]) -> ActivationRecorder:
        s = prep.scenario
        context = context_for(prep.network, s.step_length_s, s.speed_limit_m_s)
        profiles = {name: make_profile(name, s.behavior, context) for name in profile_names}
        index = ActiveAgentIndex(prep.network.junctions.values(), s.control.zone_length_m)
        memories = {name: BidMemory(s.behavior.bid_memory, index) for name in profile_names}
        return cls(profiles, memories, index, s.behavior.window_s)

    def observe(self, snap: Snapshot) -> None:
        scores = {name: p.update(snap) for name, p in self.profiles.items()}
        for name, memory in self.memories.items():
            memory.update(snap, scores[name])
        observed = next(iter(scores.values())).observed_s
        for jid, leads in self.index.leads(snap).items():
            for i in leads:
                vid = snap.ids[i]
                self.bids[(jid, snap.time_s, vid)] = {
                    name: memory.bid(vid) for name, memory in self.memories.items()
                }
                if vid in self._done:
                    continue
                self._done.add(vid)
                row = {
                    "vehicle_id": vid,
                    "junction": jid,
                    "time_s": snap.time_s,
                    "observed_s": float(observed[i]),
                    "full_window": bool(observed[i] >= self.window_s - 1e-9),
                }
                for name, sc in scores.items():
                    row[f"zeta_{name}"] = float(sc.zeta[i])
                    for ind, values in sc.indicators.items():
                        row[f"{name}_{ind}"] = float(values[i])
                self.rows.append(row)


#: Profiles are scored where they are used: under the GamePlan controller, with full
#: compliance, so that held vehicles stand at stop lines as in the auction studies.
SCORED_UNDER = ("strategy=gameplan", "compliance=full")


def score_run(
    scenario: Scenario, profile_names: Sequence[str], keep_dir: Path | None = None
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Run ``scenario`` once. Returns (first activation: one row per vehicle scored after a
    full window; at auction: one row per agent of every auction, with each profile's bid),
    both with the ground truth (class, valuation) joined for evaluation."""
    prep = prepare_run(scenario, ssm=False)  # conflicts play no part in profile scores
    recorder = ActivationRecorder.for_run(prep, profile_names)
    with tempfile.TemporaryDirectory(prefix="gameplan-sumo-profile-") as tmp:
        out = keep_dir or Path(tmp)
        run(prep, out, observers=[recorder])
        truth = pd.read_parquet(
            out / VEHICLES,
            columns=["vehicle_id", "driver_class", "aggressive", "valuation"],
        )
        auctions = (
            pd.read_parquet(out / AUCTIONS, columns=["auction_id", "junction", "time_s", "order"])
            if (out / AUCTIONS).is_file()
            else pd.DataFrame(columns=["auction_id", "junction", "time_s", "order"])
        )
    scored = pd.DataFrame(recorder.rows)
    if not scored.empty:
        scored = scored[scored["full_window"]].merge(truth, on="vehicle_id", how="inner")
    at_auction = _auction_bids(auctions, recorder.bids, profile_names).merge(
        truth, on="vehicle_id", how="inner"
    )
    for frame in (scored, at_auction):
        frame.insert(0, "seed", scenario.seed)
        frame.insert(0, "network", scenario.network)
        frame.insert(0, "scenario", scenario.name)
    return scored, at_auction


def _auction_bids(
    auctions: pd.DataFrame,
    bids: dict[tuple[str, float, str], dict[str, float]],
    profile_names: Sequence[str],
) -> pd.DataFrame:
    """One row per agent of every auction: the bid each profile gave it at that moment."""
    rows = []
    for a in auctions.itertuples(index=False):
        for vid in a.order:
            seen = bids.get((a.junction, a.time_s, vid))
            if seen is None:
                continue
            row = {"auction_id": a.auction_id, "agents": len(a.order), "vehicle_id": vid}
            rows.append(row | {f"bid_{p}": seen[p] for p in profile_names})
    columns = ["auction_id", "agents", "vehicle_id", *(f"bid_{p}" for p in profile_names)]
    return pd.DataFrame(rows, columns=columns)


def roc_auc(scores: np.ndarray, positive: np.ndarray) -> float:
    """Probability that a random positive scores above a random negative (ties count half)."""
    pos, neg = scores[positive], scores[~positive]
    if len(pos) == 0 or len(neg) == 0:
        return math.nan
    return float(
        stats.mannwhitneyu(pos, neg, alternative="two-sided").statistic / (len(pos) * len(neg))
    )


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    if len(a) < 3 or np.all(a == a[0]) or np.all(b == b[0]):
        return math.nan
    return float(stats.spearmanr(a, b).statistic)


def within_auction_concordance(bids: pd.DataFrame, column: str) -> float:
    """Over every pair of agents of one auction whose valuations differ: the share the bids
    order as the valuations do (a tie in bids counts half). 1 = every auction ordered by v."""
    agree = pairs = 0.0
    for _auction, g in bids.groupby("auction_id", sort=False):
        if len(g) < 2:
            continue
        b, v = g[column].to_numpy(), g["valuation"].to_numpy()
        db, dv = np.subtract.outer(b, b), np.subtract.outer(v, v)
        upper = np.triu(np.ones_like(db, dtype=bool), 1) & (dv != 0)
        pairs += upper.sum()
        agree += (np.sign(db[upper]) == np.sign(dv[upper])).sum() + 0.5 * (db[upper] == 0).sum()
    return agree / pairs if pairs else math.nan


def _figure(values: list[float]) -> dict[str, Any]:
    mean, ci = mean_ci(values)
    return {"mean": _r(mean), "ci95": _r(ci), "per_seed": [_r(v) for v in values]}


def _ranking(group: pd.DataFrame, column: str) -> tuple[list[float], list[float]]:
    aucs, rhos = [], []
    for _seed, g in group.groupby("seed"):
        aucs.append(roc_auc(g[column].to_numpy(), g["aggressive"].to_numpy(bool)))
        rhos.append(spearman(g[column].to_numpy(), g["valuation"].to_numpy()))
    return aucs, rhos


def summarise(
    scored: pd.DataFrame, profile_names: Sequence[str], at_auction: pd.DataFrame | None = None
) -> dict[str, dict[str, Any]]:
    """Per scenario and profile: AUC and Spearman per seed at first activation, mean and
    95 % CI across seeds; with ``at_auction`` also the same of the bids at every auction,
    the within-auction concordance with the valuations, and the share of zero bids."""
    results: dict[str, dict[str, Any]] = {}
    for name, group in scored.groupby("scenario", sort=False):
        bids = at_auction[at_auction["scenario"] == name] if at_auction is not None else None
        per_profile = {}
        for profile in profile_names:
            aucs, rhos = _ranking(group, f"zeta_{profile}")
            per_profile[profile] = {
                "roc_auc": _figure(aucs),
                "spearman_valuation": _figure(rhos),
                "vehicles": int(len(group)),
                "vehicles_aggressive": int(group["aggressive"].sum()),
            }
            if bids is not None and len(bids):
                col = f"bid_{profile}"
                b_aucs, b_rhos = _ranking(bids, col)
                concordance = [within_auction_concordance(g, col) for _s, g in bids.groupby("seed")]
                zero = bids[col] == 0
                per_profile[profile]["at_auction"] = {
                    "roc_auc": _figure(b_aucs),
                    "spearman_valuation": _figure(b_rhos),
                    "within_auction_concordance": _figure(concordance),
                    "zero_bid_share_aggressive": _r(float(zero[bids["aggressive"]].mean())),
                    "zero_bid_share_conservative": _r(float(zero[~bids["aggressive"]].mean())),
                    "bids": int(len(bids)),
                    "auctions": int(bids.groupby(["seed", "auction_id"]).ngroups),
                }
        results[str(name)] = {"network": str(group["network"].iloc[0]), "profiles": per_profile}
    return results


def _r(x: float) -> float | None:
    return None if x is None or math.isnan(x) else round(float(x), 4)


def _score_job(
    path: str, overrides: Sequence[str], seed: int, profiles: Sequence[str]
) -> tuple[pd.DataFrame, pd.DataFrame]:
    return score_run(load_scenario(path, [*SCORED_UNDER, *overrides, f"seed={seed}"]), profiles)


def evaluate(
    scenario_paths: Sequence[Path],
    seeds: Sequence[int],
    out_dir: Path,
    overrides: Sequence[str] = (),
    profiles: Sequence[str] | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    command: str = "",
) -> dict[str, Any]:
    """Score every (scenario, seed) and write ``profile_eval.json``, ``scores.parquet``,
    ``bids.parquet`` and ``zeta_by_class.png`` into ``out_dir``; returns the JSON document.
    Runs are made under ``SCORED_UNDER`` (the GamePlan controller, full compliance) unless
    ``overrides`` say otherwise."""
    profiles = list(profiles or available_profiles())
    # fail early on bad input
    scenarios = [load_scenario(p, [*SCORED_UNDER, *overrides]) for p in scenario_paths]
    for scn in scenarios:
        prepare_run(scn)
    jobs = [(str(p), tuple(overrides), seed) for p in scenario_paths for seed in seeds]
    frames = []
    workers = workers or min(len(jobs), os.cpu_count() or 1)
    with local_executor(workers)() as pool:
        futures = [pool.submit(_score_job, p, o, s, profiles) for p, o, s in jobs]
        for done, fut in enumerate(as_completed(futures), 1):
            frames.append(fut.result())
            if progress:
                progress(done, len(jobs))
    scored = pd.concat([f for f, _ in frames], ignore_index=True).sort_values(
        ["scenario", "seed", "time_s", "vehicle_id"]
    )
    at_auction = pd.concat([b for _, b in frames], ignore_index=True).sort_values(
        ["scenario", "seed", "auction_id", "vehicle_id"]
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    doc = {
        "measured": {
            "command": command,
            "scenarios": [str(p) for p in scenario_paths],
            "overrides": list(overrides),
            "seeds": list(seeds),
            "sumo_version": sumo_version(),
            "step_length_s": sorted({s.step_length_s for s in scenarios}),
            "aggressive_share": sorted({s.drivers.aggressive_share for s in scenarios}),
            "behavior": dataclasses.asdict(scenarios[0].behavior),
            "cmetric_weights": {**DEFAULT_WEIGHTS, **scenarios[0].behavior.weights},
            "cmetric_graph_weights": {
                **GRAPH_DEFAULT_WEIGHTS,
                **scenarios[0].behavior.weights,
                "overspeeding": 0.0,
            },
            "cmetric_scales": {**DEFAULT_SCALES, **scenarios[0].behavior.scales},
            "scored_under": list(SCORED_UNDER),
            "scored_when": "first step a vehicle is an active agent (lead inside the control zone) "
            "after a full observation window; at_auction: the bid (through behavior.bid_memory) "
            "of every agent at every auction it took part in",
            "ci": "95 % t-interval across seeds",
        },
        "results": summarise(scored, profiles, at_auction),
    }
    write_parquet(out_dir / "scores.parquet", scored)
    write_parquet(out_dir / "bids.parquet", at_auction)
    write_atomic(out_dir / "zeta_by_class.png", lambda p: plot_distributions(scored, profiles, p))
    write_json(out_dir / "profile_eval.json", doc)
    return doc


def plot_distributions(scored: pd.DataFrame, profiles: Sequence[str], path: Path) -> None:
    """Histograms of zeta per class: one row per scenario, one column per profile."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(scored["scenario"]))
    fig, axes = plt.subplots(
        len(names), len(profiles), figsize=(4.2 * len(profiles), 2.8 * len(names)), squeeze=False
    )
    for r, name in enumerate(names):
        group = scored[scored["scenario"] == name]
        for c, profile in enumerate(profiles):
            ax = axes[r][c]
            values = group[f"zeta_{profile}"]
            bins = np.histogram_bin_edges(values, bins=40)
            for cls, colour in (("conservative", "tab:blue"), ("aggressive", "tab:red")):
                ax.hist(
                    values[group["driver_class"] == cls],
                    bins=bins,
                    density=True,
                    alpha=0.55,
                    color=colour,
                    label=cls,
                )
            ax.set_title(f"{name}: {profile}", fontsize=9)
            ax.set_xlabel("zeta")
            if c == 0:
                ax.set_ylabel("density")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
