"""The files of a run folder, named once, and the one way results are written: atomically.

A result file is written to a hidden temporary name beside its target and renamed into
place, so a reader never sees half a file, and ``summary.json`` (written last) marks a
finished run.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

#: Inputs a run writes for SUMO (the network and any extra route files are copied in too).
ROUTES = "routes.rou.xml"
ADDITIONAL = "edgedata.add.xml"
#: SUMO's own rules on the same inputs, every output prefixed ``native-rules.``.
REPLAY_CONFIG = "replay-native-rules.sumocfg"
REPLAY_PREFIX = "native-rules."
#: The run's own options, for a sumo-gui that ``--attach`` connects to.
ATTACH_CONFIG = "attach.sumocfg"
#: The network alone, for ``fcdReplay.py`` to draw the recorded trajectories on.
WATCH_CONFIG = "watch-fcd.sumocfg"
#: SUMO's own outputs (the source of truth).
TRIPINFO = "tripinfo.xml"
COLLISIONS = "collisions.xml"
STATISTICS = "statistics.xml"
EDGEDATA = "edgedata.xml"
SSM = "ssm.xml"
FCD = "fcd.xml"
SUMO_LOG = "sumo.log"
#: SUMO also prints every warning to the console (stderr); during a run that goes here.
CONSOLE_LOG = "sumo.console.log"
#: Our results.
VEHICLES = "vehicles.parquet"
AUCTIONS = "auctions.parquet"
#: One row per junction: how it was handled, crossings, collisions, deadlocks, auctions.
JUNCTIONS = "junctions.parquet"
CONFLICTS = "conflicts.parquet"
SUMMARY = "summary.json"
ERROR = "error.json"
RUN_FILES = (
    ROUTES,
    ADDITIONAL,
    REPLAY_PREFIX + ADDITIONAL,
    REPLAY_CONFIG,
    ATTACH_CONFIG,
    WATCH_CONFIG,
    TRIPINFO,
    COLLISIONS,
    STATISTICS,
    EDGEDATA,
    SSM,
    FCD,
    SUMO_LOG,
    CONSOLE_LOG,
    VEHICLES,
    AUCTIONS,
    CONFLICTS,
    JUNCTIONS,
    SUMMARY,
    ERROR,
)
#: A sweep's tables, beside its ``runs/`` folder.
SWEEP_SPEC = "sweep.json"
SWEEP_RUNS = "runs.parquet"
SWEEP_AUCTIONS = "auctions.parquet"


def write_atomic(path: Path, write: Callable[[Path], Any]) -> Path:
    """Call ``write(tmp)`` on a temporary path beside ``path``, then rename it into place."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_json(path: Path, data: Any) -> Path:
    text = json.dumps(data, indent=2, sort_keys=True, default=_json_default) + "\n"
    return write_atomic(path, lambda p: p.write_text(text, encoding="utf-8"))


def write_text(path: Path, text: str) -> Path:
    return write_atomic(path, lambda p: p.write_text(text, encoding="utf-8"))


def write_parquet(path: Path, frame: pd.DataFrame) -> Path:
    return write_atomic(path, lambda p: frame.to_parquet(p, index=False))


def _json_default(value: Any) -> Any:
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, (Path, np.str_)):
        return str(value)
    if isinstance(value, (set, frozenset, tuple)):
        return list(value)
    raise TypeError(f"not JSON serialisable: {value!r}")


def log_tail(path: Path, lines: int = 20) -> list[str]:
    """The last ``lines`` lines of a log file ([] when it cannot be read)."""
    try:
        return path.read_text(encoding="utf-8", errors="replace").splitlines()[-lines:]
    except OSError:
        return []
