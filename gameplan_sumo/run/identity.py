"""What makes two runs the same run: the fully resolved scenario (every default filled in,
every override applied), the network file's content and the package version.

The digest names default result folders and keys sweep runs, so a changed input (a flow
edited inside a base file, a rebuilt network, a new release) never reuses old results.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

from .. import __version__
from ..config.schema import Scenario
from ..sumo.networks import resolve_network
from ..sumo.routefiles import route_file_path


@functools.lru_cache(maxsize=64)
def _file_digest(path: str, mtime_ns: int, size: int) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def file_digest(path: Path) -> str:
    """SHA-256 of a file's content (remembered while the file is unchanged)."""
    st = Path(path).stat()
    return _file_digest(str(Path(path).resolve()), st.st_mtime_ns, st.st_size)


@functools.cache
def code_digest() -> str:
    """Hex digest (16 digits) of the package's own source (every ``.py`` file under
    ``gameplan_sumo/``, by path and content): which code made a run, recorded in its summary,
    so that ``sweep --resume`` does not mix runs of other code into a study unnoticed."""
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def scenario_digest(scenario: Scenario, net_path: Path | None = None) -> str:
    """Hex digest of the resolved scenario (its name aside), the network's content and the
    package version. ``net_path``: the resolved network (resolved here when not given)."""
    net = net_path or resolve_network(scenario.network, scenario.base_dir)
    data = scenario.to_dict()
    data.pop("name", None)
    doc = {"scenario": data, "network": file_digest(net), "version": __version__}
    route_files = getattr(scenario.demand, "route_files", None) or []
    if route_files:  # demand read from the user's route files: their content counts
        doc["demand.route_files"] = [_route_file_digest(scenario, p) for p in route_files]
    for key in ("route-files", "additional-files"):
        if key in scenario.sumo.options:  # extra inputs count by their content too
            doc[key] = [
                _extra_digest(scenario, p) for p in str(scenario.sumo.options[key]).split(",")
            ]
    text = json.dumps(doc, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _extra_digest(scenario: Scenario, name: str) -> str:
    path = Path(name).expanduser()
    if not path.is_absolute() and scenario.base_dir:
        path = Path(scenario.base_dir) / path
    return file_digest(path) if path.is_file() else f"missing:{name}"


def _route_file_digest(scenario: Scenario, name: str) -> str:
    path = route_file_path(name, scenario.base_dir)
    return file_digest(path) if path.is_file() else f"missing:{name}"


def short_digest(scenario: Scenario, net_path: Path | None = None) -> str:
    """The first 8 hex digits, for folder names."""
    return scenario_digest(scenario, net_path)[:8]


def default_run_folder(scenario: Scenario, net_path: Path | None = None) -> Path:
    """``results/<scenario>/<strategy>-seed<seed>-<hash>``: the hash of the resolved
    scenario keeps differently configured runs apart."""
    tag = f"{scenario.strategy}-seed{scenario.seed}-{short_digest(scenario, net_path)}"
    return Path("results") / scenario.name / tag
