"""What strategic drivers gain: the same vehicles (same seed, same demand and drivers) with and
without acting aggressive on the approach, per strategy.

Reads a finished sweep of ``scenarios/sweeps/strategic.yaml`` (its run folders are needed, for
``vehicles.parquet``) and writes ``report/strategic_gain.csv`` (mean over seeds with a 95 %
t interval, Wilcoxon signed-rank p of the waiting-time gain) and
``report/strategic_gain_per_seed.csv``:

    python tools/strategic_gain.py docs/results/strategic

Gains are [s] per strategic vehicle (positive: it waited less when acting aggressive);
``others_wait_change_s`` is what every other vehicle lost meanwhile [s].
"""

import sys

import pandas as pd
from scipy.stats import wilcoxon

from gameplan_sumo.study.stats import mean_ci

root = sys.argv[1]  # the sweep folder
runs = pd.read_parquet(f"{root}/runs.parquet")
rows = []
for (strategy, seed), g in runs.groupby(["param.strategy", "seed"]):
    by = {float(r["param.drivers.strategic_share"]): r["key"] for _, r in g.iterrows()}
    run = {float(r["param.drivers.strategic_share"]): r for _, r in g.iterrows()}
    base = pd.read_parquet(f"{root}/runs/{by[0.0]}/vehicles.parquet").set_index("vehicle_id")
    strat = pd.read_parquet(f"{root}/runs/{by[0.3]}/vehicles.parquet").set_index("vehicle_id")
    assert (base["style_speedFactor"] == strat["style_speedFactor"]).all(), "same drivers"
    ids = strat.index[strat["strategic"]]
    others = strat.index[~strat["strategic"]]
    rows.append(
        {
            "strategy": strategy,
            "seed": seed,
            "strategic_vehicles": len(ids),
            "wait_gain_s": base.loc[ids, "waiting_time_s"].mean()
            - strat.loc[ids, "waiting_time_s"].mean(),
            "time_loss_gain_s": base.loc[ids, "time_loss_s"].mean()
            - strat.loc[ids, "time_loss_s"].mean(),
            "others_wait_change_s": strat.loc[others, "waiting_time_s"].mean()
            - base.loc[others, "waiting_time_s"].mean(),
            "strategic_collisions": int(strat.loc[ids, "collisions"].sum()),
            "strategic_collisions_base": int(base.loc[ids, "collisions"].sum()),
            "ttc_conflicts_change": run[0.3]["ttc_conflicts"] - run[0.0]["ttc_conflicts"],
            "collisions_change": run[0.3]["collisions"] - run[0.0]["collisions"],
        }
    )
t = pd.DataFrame(rows)
t.to_csv(f"{root}/report/strategic_gain_per_seed.csv", index=False)
out = []
for strategy, g in t.groupby("strategy"):

    def ci(x):
        mean, half = mean_ci(x)  # 95 % t interval across seeds
        return mean, mean - half, mean + half

    w = ci(g["wait_gain_s"])
    tl = ci(g["time_loss_gain_s"])
    o = ci(g["others_wait_change_s"])
    c = ci(g["ttc_conflicts_change"])
    p = wilcoxon(g["wait_gain_s"]).pvalue if (g["wait_gain_s"] != 0).any() else 1.0
    out.append(
        {
            "strategy": strategy,
            "n_seeds": len(g),
            "wait_gain_s": w[0],
            "wait_gain_ci_low": w[1],
            "wait_gain_ci_high": w[2],
            "wait_gain_p": p,
            "time_loss_gain_s": tl[0],
            "time_loss_gain_ci_low": tl[1],
            "time_loss_gain_ci_high": tl[2],
            "others_wait_change_s": o[0],
            "others_ci_low": o[1],
            "others_ci_high": o[2],
            "strategic_collisions": g["strategic_collisions"].sum(),
            "same_vehicles_collisions_when_honest": g["strategic_collisions_base"].sum(),
            "ttc_conflicts_change_per_run": c[0],
            "ttc_conflicts_change_ci_low": c[1],
            "ttc_conflicts_change_ci_high": c[2],
            "ttc_conflicts_change_p": wilcoxon(g["ttc_conflicts_change"]).pvalue
            if (g["ttc_conflicts_change"] != 0).any()
            else 1.0,
            "collisions_change_total": int(g["collisions_change"].sum()),
        }
    )
s = pd.DataFrame(out)
s.to_csv(f"{root}/report/strategic_gain.csv", index=False)
print(s.round(4).to_string())
