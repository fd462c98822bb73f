"""Time at each junction measured the same way with or without a controller: from SUMO's
edgeData (``edgedata.xml``) on the junction's incoming edges.

``sampledSeconds`` (vehicle-seconds on an edge) counts every second a vehicle is on the
edge, held at a controller's stop or not; edgeData's ``waitingTime`` and ``timeLoss``, like
tripinfo's, leave the time at a scheduled stop out (a controller's hold is one), so they
would flatter a controller. The controller's own ``mean_wait_s`` has no counterpart under
SUMO's rules (NaN there).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..run.files import EDGEDATA, SUMMARY
from ..sumo.geometry import Approaches, read_approaches
from ..sumo.outputs import read_edge_data

#: The measures of :func:`approach_table`, with their units.
APPROACH_MEASURES = {
    "approach_vehicles": "vehicles onto the incoming edges (entered or departed there)",
    "approach_time_s": "mean time on an incoming edge per vehicle [s]",
    "approach_delay_s": "mean time on an incoming edge beyond its length / speed limit [s]",
}

NetCache = dict[str, dict[str, Approaches]]


def approach_table(run_dir: Path, cache: NetCache | None = None) -> pd.DataFrame:
    """One row per junction of the run's network: ``junction``, ``node_type`` (from the net)
    and :data:`APPROACH_MEASURES` over the junction's incoming normal edges: with n = vehicles
    that entered or departed on them and T = their ``sampledSeconds``, ``approach_time_s`` =
    T / n and ``approach_delay_s`` = (T - sum of n_e * length_e / speed limit_e) / n (NaN
    when n = 0). A vehicle still on an edge at the end counts in n with its time so far.
    ``cache``: networks already read, by content digest (copies in many run folders)."""
    run_dir = Path(run_dir)
    summary = json.loads((run_dir / SUMMARY).read_text())
    net_file = run_dir / summary["net_file"]
    digest = hashlib.sha256(net_file.read_bytes()).hexdigest()
    cache = {} if cache is None else cache
    if digest not in cache:
        cache[digest] = read_approaches(net_file)
    data = read_edge_data(run_dir / EDGEDATA)
    rows = []
    for jid, app in sorted(cache[digest].items()):
        n = t = free = 0.0
        for edge, length_m, speed_m_s in app.edges:
            if edge not in data.index:  # no traffic (excludeEmpty)
                continue
            e = data.loc[edge]
            k = float(e.get("entered", 0.0)) + float(e.get("departed", 0.0))
            n += k
            t += float(e.get("sampledSeconds", 0.0))
            free += k * length_m / speed_m_s if speed_m_s > 0 else 0.0
        rows.append(
            {
                "junction": jid,
                "node_type": app.node_type,
                "approach_vehicles": n,
                "approach_time_s": t / n if n else np.nan,
                "approach_delay_s": (t - free) / n if n else np.nan,
            }
        )
    return pd.DataFrame(rows, columns=["junction", "node_type", *APPROACH_MEASURES])
