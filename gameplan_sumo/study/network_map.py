"""A run's network as a map, coloured by one metric: a junction metric of ``junctions.parquet``
(drawn at the nodes) or one of SUMO's per-edge measures from ``edgedata.xml`` (drawn on the
edges). Shapes come from the run folder's own copy of the network (sumolib)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..model.errors import ScenarioError
from ..run.files import EDGEDATA, JUNCTIONS, SUMMARY, write_atomic
from ..sumo.geometry import read_geometry
from ..sumo.outputs import read_edge_data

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
}
#: Edge measures of SUMO's edgeData output a map can show, and their units.
EDGE_METRICS = {
    "timeLoss": "time loss [s]",
    "waitingTime": "waiting time [s]",
    "density": "density [veh/km]",
    "occupancy": "occupancy [%]",
    "speed": "mean speed [m/s]",
    "speedRelative": "speed / speed limit",
    "entered": "vehicles entered",
    "traveltime": "travel time [s]",
}


def draw_network_map(run_dir: Path, metric: str, out: Path | None = None) -> Path:
    """Write a PNG of ``run_dir``'s network coloured by ``metric`` (default file:
    ``map_<metric>.png`` in the run folder); return its path. Raises ScenarioError naming
    the problem (unknown metric, not a finished run folder)."""
    run_dir = Path(run_dir)
    if metric not in JUNCTION_METRICS and metric not in EDGE_METRICS:
        raise ScenarioError(
            f"metric: unknown {metric!r} (at junctions: {', '.join(JUNCTION_METRICS)}; "
            f"on edges: {', '.join(EDGE_METRICS)})"
        )
    summary_path = run_dir / SUMMARY
    if not summary_path.is_file():
        raise ScenarioError(f"{run_dir}: not a finished run folder (no {SUMMARY})")
    summary = json.loads(summary_path.read_text())
    geometry = read_geometry(run_dir / summary["net_file"])

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    fig, ax = plt.subplots(figsize=(8, 8))
    edge_ids = list(geometry.edges)
    lines = [geometry.edges[e] for e in edge_ids]
    if metric in EDGE_METRICS:
        data = read_edge_data(run_dir / EDGEDATA)
        values = np.array(
            [data.at[e, metric] if e in data.index and metric in data else np.nan for e in edge_ids]
        )
        quiet = np.isnan(values)
        ax.add_collection(
            LineCollection([ln for ln, q in zip(lines, quiet, strict=True) if q], colors="0.85")
        )
        coloured = LineCollection(
            [ln for ln, q in zip(lines, quiet, strict=True) if not q],
            linewidths=2.0,
            cmap="viridis",
        )
        coloured.set_array(values[~quiet])
        ax.add_collection(coloured)
        fig.colorbar(coloured, ax=ax, shrink=0.7, label=EDGE_METRICS[metric])
    else:
        ax.add_collection(LineCollection(lines, colors="0.75", linewidths=0.8))
        table = pd.read_parquet(run_dir / JUNCTIONS)
        _draw_junctions(ax, fig, table, geometry.junctions, metric)
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"{summary.get('scenario', '')}: {summary.get('strategy', '')}, seed "
        f"{summary.get('seed', '')}, {summary.get('duration_s', 0):g} s "
        f"(SUMO {summary.get('sumo_version', '?')})",
        fontsize=9,
    )
    fig.tight_layout()
    out = Path(out) if out is not None else run_dir / f"map_{metric}.png"
    write_atomic(out, lambda tmp: fig.savefig(tmp, dpi=150, format="png"))
    plt.close(fig)
    return out


def _draw_junctions(ax, fig, table: pd.DataFrame, where: dict, metric: str) -> None:
    """Junctions with a value: coloured dots; junctions left to SUMO: small grey crosses."""
    table = table[table["junction"].isin(list(where))]
    known = table[table[metric].notna()]
    left = table[table[metric].isna()]
    if len(left):
        xy = np.array([where[j] for j in left["junction"]])
        ax.scatter(xy[:, 0], xy[:, 1], marker="x", s=10, c="0.6", label="no value (left to SUMO)")
    if len(known):
        xy = np.array([where[j] for j in known["junction"]])
        dots = ax.scatter(
            xy[:, 0], xy[:, 1], c=known[metric].to_numpy(float), s=22, cmap="viridis", zorder=3
        )
        fig.colorbar(dots, ax=ax, shrink=0.7, label=JUNCTION_METRICS[metric])
    if len(left):
        ax.legend(loc="upper right", fontsize=7)
