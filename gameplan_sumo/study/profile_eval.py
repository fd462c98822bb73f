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
from ..behavior.cmetric import DEFAULT_SCALES, DEFAULT_WEIGHTS, GRAPH_DEFAULT_WEIGHTS
from ..config.loading import load_scenario
from ..config.schema import Scenario
from ..model.agents import ActiveAgentIndex
from ..model.snapshot import Snapshot
from ..run import PreparedRun, prepare_run, run
from ..run.files import VEHICLES, write_atomic, write_json, write_parquet
from ..sumo.binaries import sumo_version
from .pool import local_executor
from .stats import mean_ci


@dataclass
class ActivationRecorder:
    """Observer: updates every profile each step and records zeta at first activation."""

    profiles: dict[str, BehaviorProfile]
    index: ActiveAgentIndex
    window_s: float
    rows: list[dict] = field(default_factory=list)
    _done: set[str] = field(default_factory=set)

    @classmethod
    def for_run(cls, prep: PreparedRun, profile_names: Sequence[str]) -> ActivationRecorder:
        s = prep.scenario
        context = context_for(prep.network, s.step_length_s, s.speed_limit_m_s)
        profiles = {name: make_profile(name, s.behavior, context) for name in profile_names}
        index = ActiveAgentIndex(prep.network.junctions.values(), s.control.zone_length_m)
        return cls(profiles, index, s.behavior.window_s)

    def observe(self, snap: Snapshot) -> None:
        scores = {name: p.update(snap) for name, p in self.profiles.items()}
        observed = next(iter(scores.values())).observed_s
        for jid, leads in self.index.leads(snap).items():
            for i in leads:
                vid = snap.ids[i]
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


def score_run(
    scenario: Scenario, profile_names: Sequence[str], keep_dir: Path | None = None
) -> pd.DataFrame:
    """Run ``scenario`` once; one row per vehicle scored after a full window, with its
    ground truth (class, valuation) joined for evaluation."""
    prep = prepare_run(scenario)
    recorder = ActivationRecorder.for_run(prep, profile_names)
    with tempfile.TemporaryDirectory(prefix="gameplan-sumo-profile-") as tmp:
        out = keep_dir or Path(tmp)
        run(prep, out, observers=[recorder])
        truth = pd.read_parquet(
            out / VEHICLES,
            columns=["vehicle_id", "driver_class", "aggressive", "valuation"],
        )
    scored = pd.DataFrame(recorder.rows)
    if scored.empty:
        return scored
    scored = scored[scored["full_window"]].merge(truth, on="vehicle_id", how="inner")
    scored.insert(0, "seed", scenario.seed)
    scored.insert(0, "network", scenario.network)
    scored.insert(0, "scenario", scenario.name)
    return scored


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


def summarise(scored: pd.DataFrame, profile_names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Per scenario and profile: AUC and Spearman per seed, mean and 95 % CI across seeds."""
    results: dict[str, dict[str, Any]] = {}
    for name, group in scored.groupby("scenario", sort=False):
        per_profile = {}
        for profile in profile_names:
            col = f"zeta_{profile}"
            aucs, rhos = [], []
            for _seed, g in group.groupby("seed"):
                aucs.append(roc_auc(g[col].to_numpy(), g["aggressive"].to_numpy(bool)))
                rhos.append(spearman(g[col].to_numpy(), g["valuation"].to_numpy()))
            auc_mean, auc_ci = mean_ci(aucs)
            rho_mean, rho_ci = mean_ci(rhos)
            per_profile[profile] = {
                "roc_auc": {
                    "mean": _r(auc_mean),
                    "ci95": _r(auc_ci),
                    "per_seed": [_r(a) for a in aucs],
                },
                "spearman_valuation": {
                    "mean": _r(rho_mean),
                    "ci95": _r(rho_ci),
                    "per_seed": [_r(r) for r in rhos],
                },
                "vehicles": int(len(group)),
                "vehicles_aggressive": int(group["aggressive"].sum()),
            }
        results[str(name)] = {"network": str(group["network"].iloc[0]), "profiles": per_profile}
    return results


def _r(x: float) -> float | None:
    return None if x is None or math.isnan(x) else round(float(x), 4)


def _score_job(
    path: str, overrides: Sequence[str], seed: int, profiles: Sequence[str]
) -> pd.DataFrame:
    return score_run(load_scenario(path, [*overrides, f"seed={seed}"]), profiles)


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
    """Score every (scenario, seed) and write ``profile_eval.json``, ``scores.parquet`` and
    ``zeta_by_class.png`` into ``out_dir``; returns the JSON document."""
    profiles = list(profiles or available_profiles())
    scenarios = [load_scenario(p, overrides) for p in scenario_paths]  # fail early on bad input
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
    scored = pd.concat(frames, ignore_index=True).sort_values(
        ["scenario", "seed", "time_s", "vehicle_id"]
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
            "scored_when": "first step a vehicle is an active agent (lead inside the control zone) "
            "after a full observation window",
            "ci": "95 % t-interval across seeds",
        },
        "results": summarise(scored, profiles),
    }
    write_parquet(out_dir / "scores.parquet", scored)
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
