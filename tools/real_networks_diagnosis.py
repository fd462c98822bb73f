"""Where GamePlan loses to SUMO's own rules on a real network: per-run figures and, junction
by junction, the delay on each junction's approaches under both (same seed, same vehicles).

    python tools/real_networks_diagnosis.py SWEEP_OUT [--top 6] > table.md

SWEEP_OUT is a finished sweep of scenarios/sweeps/real-networks.yaml (or a reduced copy with
strategies sumo and gameplan). A junction's delay is the sum, over its incoming normal edges,
of SUMO's edgeData timeLoss and waitingTime (vehicle-seconds, whole run): the same measure
under both strategies (junctions.parquet's mean_wait_s exists for controlled junctions
only). Spillback beyond an approach counts at the junction upstream.
"""

from __future__ import annotations

import argparse
import xml.etree.ElementTree as ET
from pathlib import Path

import pandas as pd
import sumolib

SHORT_M = 30.0
FIGURES = {
    "vehicles_departed": "departed",
    "vehicles_arrived": "arrived",
    "mean_time_loss_s": "time loss [s]",
    "collisions": "collisions",
    "collisions_junction": "at junctions",
    "controlled_collisions": "at controlled",
    "deadlocks": "deadlocks",
    "deadlocks_unresolved": "unresolved",
    "refused_commands": "refused cmds",
    "forced_releases": "forced releases",
    "wall_s": "wall [s]",
}


def edge_delays(run: Path) -> pd.DataFrame:
    rows = []
    for interval in ET.parse(run / "edgedata.xml").getroot().iter("interval"):
        for e in interval.iter("edge"):
            rows.append(
                {
                    "edge": e.get("id"),
                    "time_loss": float(e.get("timeLoss", 0)),
                    "waiting": float(e.get("waitingTime", 0)),
                    "entered": float(e.get("entered", 0)),
                }
            )
    return pd.DataFrame(rows).groupby("edge").sum() if rows else pd.DataFrame()


def net_of(run: Path) -> sumolib.net.Net:
    (path,) = [p for p in run.iterdir() if p.name.endswith((".net.xml", ".net.xml.gz"))]
    return sumolib.net.readNet(str(path))


def controlled_collisions(run: Path) -> int:
    """Collisions at the junctions the controller takes (under SUMO's rules: observes)."""
    j = pd.read_parquet(run / "junctions.parquet")
    taken = j["control"].str.startswith(("controlled", "observed"))
    return int(j.loc[taken, "collisions"].sum())


def runs_table(out: Path) -> pd.DataFrame:
    runs = pd.read_parquet(out / "runs.parquet")
    runs = runs[runs["status"] == "done"].copy()
    runs["controlled_collisions"] = [controlled_collisions(out / "runs" / k) for k in runs["key"]]
    return runs


def per_net_tables(runs: pd.DataFrame) -> str:
    lines = []
    cols = [c for c in FIGURES if c in runs]
    for net, group in runs.groupby("block", sort=False):
        lines += [f"### {net}", ""]
        cells = group.groupby(["param.signals", "param.strategy"], sort=False)[cols].mean()
        header = ["signals", "strategy", *(FIGURES[c] for c in cols)]
        lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for (signals, strategy), row in cells.iterrows():
            vals = [f"{row[c]:.1f}" if pd.notna(row[c]) else "" for c in cols]
            lines.append(f"| {signals} | {strategy} | " + " | ".join(vals) + " |")
        lines.append("")
    return "\n".join(lines)


def describe_node(net: sumolib.net.Net, node_id: str) -> dict:
    """Type, approaches (id, length, lanes, link states: M major, m minor, = equal, s stop,
    w allway), approaches shorter than SHORT_M, and signals one edge away."""
    node = net.getNode(node_id)
    incoming = [e for e in node.getIncoming() if e.getFunction() != "internal"]
    near = set()
    for e in incoming + list(node.getOutgoing()):
        for other in (e.getFromNode(), e.getToNode()):
            if other.getID() != node_id and "traffic_light" in other.getType():
                near.add(other.getID())
    approaches = []
    for e in incoming:
        states = sorted({c.getState() for out in e.getOutgoing().values() for c in out})
        approaches.append((e.getID(), round(e.getLength(), 1), e.getLaneNumber(), "".join(states)))
    return {
        "type": node.getType(),
        "approaches": approaches,
        "short": [e.getID() for e in incoming if e.getLength() < SHORT_M],
        "signals_next": sorted(near),
    }


def junction_costs(out: Path, runs: pd.DataFrame, net_name: str, signals: str) -> pd.DataFrame:
    """Per junction, mean over seeds of the approach delay under both strategies."""
    sel = runs[(runs["block"] == net_name) & (runs["param.signals"] == signals)]
    rows, nets = [], {}
    for seed, group in sel.groupby("seed"):
        keys = dict(zip(group["param.strategy"], group["key"], strict=True))
        if not {"sumo", "gameplan"} <= set(keys):
            continue
        gp_run = out / "runs" / keys["gameplan"]
        net = nets.setdefault("net", net_of(gp_run))
        jt = pd.read_parquet(gp_run / "junctions.parquet").set_index("junction")
        delays = {s: edge_delays(out / "runs" / keys[s]) for s in ("sumo", "gameplan")}
        auctions = gp_run / "auctions.parquet"
        forced = (
            pd.read_parquet(auctions).groupby("junction")["forced_releases"].sum()
            if auctions.exists()
            else pd.Series(dtype=float)
        )
        for jid, info in jt.iterrows():
            control = str(info["control"])
            if not control.startswith(("controlled", "left to SUMO: signalized")):
                continue
            edges = [e.getID() for e in net.getNode(jid).getIncoming()]
            row = {"junction": jid, "seed": seed, "signal": not control.startswith("controlled")}
            for s, d in delays.items():
                part = d.reindex(edges).fillna(0)
                row[f"loss_{s}"] = part["time_loss"].sum()
                row[f"wait_{s}"] = part["waiting"].sum()
                row[f"entered_{s}"] = part["entered"].sum()
            row["mean_wait_gp"] = info["mean_wait_s"]
            row["forced_gp"] = forced.get(jid, 0)
            row["deadlocks_gp"] = info["deadlocks"]
            rows.append(row)
    if not rows:
        return pd.DataFrame()
    table = pd.DataFrame(rows).groupby("junction").mean(numeric_only=True)
    table["signal"] = table["signal"].astype(bool)
    table["extra_loss"] = table["loss_gameplan"] - table["loss_sumo"]
    return table.sort_values("extra_loss", ascending=False)


def per_edge(out: Path, runs: pd.DataFrame, net_name: str, signals: str, edges: list[str]):
    sel = runs[(runs["block"] == net_name) & (runs["param.signals"] == signals)]
    res = {}
    for strategy, group in sel.groupby("param.strategy"):
        frames = [edge_delays(out / "runs" / k).reindex(edges).fillna(0) for k in group["key"]]
        res[strategy] = sum(frames) / len(frames)
    return res


def diagnosis(out: Path, runs: pd.DataFrame, top: int) -> str:
    lines = []
    for (net_name, signals), _ in runs.groupby(["block", "param.signals"], sort=False):
        table = junction_costs(out, runs, net_name, signals)
        if table.empty:
            continue
        key = runs[
            (runs["block"] == net_name)
            & (runs["param.signals"] == signals)
            & (runs["param.strategy"] == "gameplan")
        ]
        net = net_of(out / "runs" / key["key"].iloc[0])
        ctl, sig = table[~table["signal"]], table[table["signal"]]
        lines += [
            f"### {net_name}, signals {signals}",
            "",
            f"{len(ctl)} controlled junctions: approach time loss sumo "
            f"{ctl['loss_sumo'].sum():.0f} veh·s, gameplan {ctl['loss_gameplan'].sum():.0f} veh·s; "
            f"{len(sig)} signals kept: sumo {sig['loss_sumo'].sum():.0f}, gameplan "
            f"{sig['loss_gameplan'].sum():.0f} (mean over seeds). Costliest under gameplan "
            "(signal: a kept signal, left to SUMO):",
            "",
            "| junction | type | Δ loss [veh·s] | loss sumo / gp | wait sumo / gp | entered sumo / gp"
            " | gp mean wait [s] | gp forced / deadlocks | approaches (id, m, lanes, links) | short < 30 m | signal next |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for jid, row in table.head(top).iterrows():
            d = describe_node(net, jid)
            apps = "; ".join(f"{e} {m} m {n}l {s}" for e, m, n, s in d["approaches"])
            kind = d["type"] + (" (signal)" if row["signal"] else "")
            lines.append(
                f"| {jid} | {kind} | {row['extra_loss']:+.0f} | {row['loss_sumo']:.0f} / "
                f"{row['loss_gameplan']:.0f} | {row['wait_sumo']:.0f} / {row['wait_gameplan']:.0f} | "
                f"{row['entered_sumo']:.0f} / {row['entered_gameplan']:.0f} | {row['mean_wait_gp']:.1f} | "
                f"{row['forced_gp']:.1f} / {row['deadlocks_gp']:.1f} | "
                f"{apps} | {', '.join(d['short']) or '-'} | {', '.join(d['signals_next']) or '-'} |"
            )
        lines.append("")
        for jid in table.head(min(top, 3)).index:
            edges = [e.getID() for e in net.getNode(jid).getIncoming()]
            res = per_edge(out, runs, net_name, signals, edges)
            parts = [
                f"{e}: loss {res['sumo'].loc[e, 'time_loss']:.0f} → {res['gameplan'].loc[e, 'time_loss']:.0f}"
                for e in edges
            ]
            lines.append(f"- {jid} per approach (sumo → gameplan, veh·s): " + "; ".join(parts))
        lines.append("")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--top", type=int, default=6)
    args = parser.parse_args()
    runs = runs_table(args.out)
    print("## Figures (mean over seeds)\n")
    print(per_net_tables(runs))
    print("## Junctions\n")
    print(diagnosis(args.out, runs, args.top))


if __name__ == "__main__":
    main()
