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
from typing import Any

import numpy as np
import pandas as pd

#: Inputs a run writes for SUMO.
ROUTES = "routes.rou.xml"
ADDITIONAL = "edgedata.add.xml"
CONFIG = "run.sumocfg"
#: SUMO's own outputs (the source of truth).
TRIPINFO = "tripinfo.xml"
COLLISIONS = "collisions.xml"
STATISTICS = "statistics.xml"
EDGEDATA = "edgedata.xml"
SUMO_LOG = "sumo.log"
#: SUMO also prints every warning to the console (stderr); during a run that goes here.
CONSOLE_LOG = "sumo.console.log"
#: Our results.
VEHICLES = "vehicles.parquet"
AUCTIONS = "auctions.parquet"
SUMMARY = "summary.json"
ERROR = "error.json"
RUN_FILES = (
    ROUTES,
    ADDITIONAL,
    CONFIG,
    TRIPINFO,
    COLLISIONS,
    STATISTICS,
    EDGEDATA,
    SUMO_LOG,
    CONSOLE_LOG,
    VEHICLES,
    AUCTIONS,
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
