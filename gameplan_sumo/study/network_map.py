"""A run's network as a map, coloured by one metric: a junction metric of ``junctions.parquet``
or an approach measure (:mod:`~gameplan_sumo.study.approaches`), drawn at the nodes, or one of
SUMO's per-edge measures from ``edgedata.xml`` (drawn on the edges). Shapes come from the run
folder's own copy of the network (sumolib). With ``against`` another run of the same network,
the map shows the difference run - against on a diverging scale centred at 0."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..model.errors import ScenarioError
from ..run.files import EDGEDATA, JUNCTIONS, SUMMARY, write_atomic
from ..sumo.geometry import read_geometry
from ..sumo.outputs import read_edge_data
from .approaches import approach_table

#: Junction metrics a map can show (columns of ``junctions.parquet``) and their units.
JUNCTION_METRICS = {
    "collisions": "collisions (SUMO's check)",
    "conflicts": "serious conflicts (TTC < 1.5 s or PET < 1 s)",
    "deadlocks": "deadlocks",
    "auctions": "auctions",
    "gridlocks": "gridlocks dissolved (waits-for cycles)",
    "crossings": "vehicles crossed",
    "throughput_veh_h": "throughput [veh/h]",
    "mean_wait_s": "mean wait as active agent [s]",
    "approach_delay_s": "approach delay (held time included) [s]",
    "approach_time_s": "time on the approaches per vehicle [s]",
}
#: Edge measures of SUMO's edgeData output a map can show, and their units.
EDGE_METRICS = {
    "timeLoss": "time loss, held time left out [s]",
    "waitingTime": "waiting time, held time left out [s]",
    "sampledSeconds": "vehicle-seconds on the edge, held time included [s]",
    "density": "density [veh/km]",
    "occupancy": "occupancy [%]",
    "speed": "mean speed [m/s]",
    "speedRelative": "speed / speed limit",
    "entered": "vehicles entered",
    "traveltime": "travel time [s]",
}


def draw_network_map(
    run_dir: Path, metric: str, out: Path | None = None, against: Path | None = None
) -> Path:
    """Write a PNG of ``run_dir``'s network coloured by ``metric`` (default file:
    ``map_<metric>.png`` in the run folder), or by ``metric`` in ``run_dir`` minus ``metric``
    in the run folder ``against`` (``map_<metric>_minus_<against's folder>.png``); return its
    path. Raises ScenarioError naming the problem (unknown metric, not a finished run
    folder, no junction or edge with a value in both runs)."""
    run_dir = Path(run_dir)
    if metric not in JUNCTION_METRICS and metric not in EDGE_METRICS:
        raise ScenarioError(
            f"metric: unknown {metric!r} (at junctions: {', '.join(JUNCTION_METRICS)}; "
            f"on edges: {', '.join(EDGE_METRICS)})"
        )
    summary = _summary(run_dir)
    geometry = read_geometry(run_dir / summary["net_file"])
    values = _values(run_dir, metric)
    label = JUNCTION_METRICS.get(metric) or EDGE_METRICS[metric]
    title = _describe(summary)
    if against is not None:
        other = _summary(Path(against))
        base = _values(Path(against), metric)
        common = values.index.intersection(base.index)
        values = values[common] - base[common]
        if values.notna().sum() == 0:
            hint = (
                " (SUMO's own rules have none; try approach_delay_s)"
                if metric == "mean_wait_s"
                else ""
            )
            raise ScenarioError(
                f"{metric}: no junction or edge has a value in both {run_dir} and {against}{hint}"
            )
        label = (
            f"{label}, {summary.get('strategy', '')} − {other.get('strategy', '')} (arm − baseline)"
        )
        title = f"{title}\nminus {_describe(other)}"

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize

    if against is not None:
        reach = float(np.nanmax(np.abs(values.to_numpy(float)))) or 1.0
        colours = {"cmap": "RdBu_r", "norm": Normalize(-reach, reach)}
        dot_edges = {"edgecolors": "0.3", "linewidths": 0.5}
    else:
        colours, dot_edges = {"cmap": "viridis"}, {}
    fig, ax = plt.subplots(figsize=(8, 8))
    edge_ids = list(geometry.edges)
    lines = [geometry.edges[e] for e in edge_ids]
    if metric in EDGE_METRICS:
        shown = values.reindex(edge_ids).to_numpy(float)
        quiet = np.isnan(shown)
        # every edge in grey underneath: near 0 a diverging scale is white
        ax.add_collection(LineCollection(lines, colors="0.85", linewidths=2.6))
        coloured = LineCollection(
            [ln for ln, q in zip(lines, quiet, strict=True) if not q], linewidths=2.0, **colours
        )
        coloured.set_array(shown[~quiet])
        ax.add_collection(coloured)
        fig.colorbar(coloured, ax=ax, shrink=0.7, label=label)
    else:
        ax.add_collection(LineCollection(lines, colors="0.75", linewidths=0.8))
        where = geometry.junctions
        shown = values[[j for j in values.index if j in where]]
        known, left = shown[shown.notna()], shown[shown.isna()]
        if len(left):
            xy = np.array([where[j] for j in left.index])
            why = "no value in both runs" if against is not None else "no value (left to SUMO)"
            ax.scatter(xy[:, 0], xy[:, 1], marker="x", s=10, c="0.6", label=why)
            ax.legend(loc="upper right", fontsize=7)
        if len(known):
            xy = np.array([where[j] for j in known.index])
            dots = ax.scatter(
                xy[:, 0], xy[:, 1], c=known.to_numpy(float), s=22, zorder=3, **colours, **dot_edges
            )
            fig.colorbar(dots, ax=ax, shrink=0.7, label=label)
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    default = (
        f"map_{metric}.png" if against is None else f"map_{metric}_minus_{Path(against).name}.png"
    )
    out = Path(out) if out is not None else run_dir / default
    write_atomic(out, lambda tmp: fig.savefig(tmp, dpi=150, format="png"))
    plt.close(fig)
    return out


def _summary(run_dir: Path) -> dict:
    path = run_dir / SUMMARY
    if not path.is_file():
        raise ScenarioError(f"{run_dir}: not a finished run folder (no {SUMMARY})")
    return json.loads(path.read_text())


def _describe(summary: dict) -> str:
    return (
        f"{summary.get('scenario', '')}: {summary.get('strategy', '')}, seed "
        f"{summary.get('seed', '')}, {summary.get('duration_s', 0):g} s "
        f"(SUMO {summary.get('sumo_version', '?')})"
    )


def _values(run_dir: Path, metric: str) -> pd.Series:
    """``metric`` in one run: by edge id (edge measures, edges with traffic) or by junction
    id (the junctions of ``junctions.parquet``; NaN where there is no value)."""
    if metric in EDGE_METRICS:
        data = read_edge_data(run_dir / EDGEDATA)
        return data[metric] if metric in data else pd.Series(dtype=float)
    table = pd.read_parquet(run_dir / JUNCTIONS).set_index("junction")
    if metric in table:
        return table[metric].astype(float)
    approaches = approach_table(run_dir).set_index("junction")[metric]
    return approaches.reindex(table.index).astype(float)
