"""Bundled SUMO networks: plain-XML sources under ``networks/``, built by netconvert on demand.

Built networks are cached under ``$GAMEPLAN_SUMO_CACHE`` (default
``~/.cache/gameplan-sumo/networks``), keyed by a hash of the source files, the netconvert
options and the SUMO version, so a changed source is rebuilt and parallel runs never
share a half-written file (builds go to a temporary folder and are renamed into place).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..config.bundled import package_data_dir
from ..config.suggest import did_you_mean
from ..model.errors import ScenarioError
from .binaries import binary, sumo_home, sumo_version

#: A network path starting with this is relative to the installed SUMO's home folder.
SUMO_PREFIX = "sumo:"

#: Options every bundled network is built with (internal links stay on: junction
#: collisions are undetectable without them).
NETCONVERT_OPTIONS: tuple[str, ...] = ("--no-turnarounds", "true")


@dataclass(frozen=True)
class NetworkSource:
    """How to build one bundled network from files in ``networks/<folder>/``: plain XML for
    netconvert, or a netgenerate configuration (``netgenerate_config``)."""

    name: str
    folder: str
    node_file: str
    edge_file: str
    connection_file: str | None
    description: str
    netgenerate_config: str = ""

    def files(self, root: Path) -> list[Path]:
        names = [self.node_file, self.edge_file, self.connection_file, self.netgenerate_config]
        return [root / self.folder / n for n in names if n]

    def build_command(self, root: Path, output: Path) -> list[str]:
        folder = root / self.folder
        if self.netgenerate_config:
            cfg = str(folder / self.netgenerate_config)
            return [binary("netgenerate"), "-c", cfg, "--output-file", str(output)]
        cmd = [
            binary("netconvert"),
            "--node-files",
            str(folder / self.node_file),
            "--edge-files",
            str(folder / self.edge_file),
        ]
        if self.connection_file:
            cmd += ["--connection-files", str(folder / self.connection_file)]
        return [*cmd, *NETCONVERT_OPTIONS, "--output-file", str(output)]


BUNDLED: dict[str, NetworkSource] = {
    s.name: s
    for s in (
        NetworkSource(
            "intersection",
            "intersection",
            "right_before_left.nod.xml",
            "intersection.edg.xml",
            None,
            "4-way crossing, 200 m arms, 2 lanes each way, right_before_left (junction C)",
        ),
        NetworkSource(
            "intersection_allway_stop",
            "intersection",
            "allway_stop.nod.xml",
            "intersection.edg.xml",
            None,
            "4-way crossing as 'intersection', all-way stop (junction C)",
        ),
        NetworkSource(
            "intersection_priority",
            "intersection",
            "priority.nod.xml",
            "intersection.edg.xml",
            None,
            "4-way crossing as 'intersection', E-W road has priority (junction C)",
        ),
        NetworkSource(
            "intersection_signal",
            "intersection",
            "traffic_light.nod.xml",
            "intersection.edg.xml",
            None,
            "4-way crossing as 'intersection', signalized (netconvert's program; junction C)",
        ),
        NetworkSource(
            "roundabout",
            "roundabout",
            "roundabout.nod.xml",
            "roundabout.edg.xml",
            None,
            "4-arm single-lane roundabout, radius 20 m (entry junctions RN, RW, RS, RE)",
        ),
        NetworkSource(
            "merge",
            "merge",
            "merge.nod.xml",
            "merge.edg.xml",
            "merge.con.xml",
            "highway on-ramp: 2-lane main road + 1-lane ramp zipping at junction Z",
        ),
        NetworkSource(
            "ring-block",
            "ring-block",
            "ring-block.nod.xml",
            "ring-block.edg.xml",
            None,
            "4 right_before_left junctions around a 60 m block, one lane each way round "
            "(clockwise ring A-B-C-D), an arm in and out at each (gridlock studies)",
        ),
        NetworkSource(
            "city-grid",
            "city-grid",
            "",
            "",
            None,
            "10 x 10 right_before_left grid, 120 m blocks, 100 m entry arms (netgenerate)",
            netgenerate_config="city-grid.netgcfg",
        ),
        NetworkSource(
            "city-grid-20",
            "city-grid",
            "",
            "",
            None,
            "20 x 20 right_before_left grid as 'city-grid' (netgenerate; saturation studies)",
            netgenerate_config="city-grid-20.netgcfg",
        ),
    )
}


def cache_dir() -> Path:
    env = os.environ.get("GAMEPLAN_SUMO_CACHE")
    base = Path(env) if env else Path.home() / ".cache" / "gameplan-sumo"
    return base / "networks"


def source_hash(source: NetworkSource) -> str:
    digest = hashlib.sha256()
    for path in source.files(package_data_dir("networks")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    digest.update(" ".join(NETCONVERT_OPTIONS).encode())
    digest.update(sumo_version().encode())
    return digest.hexdigest()[:16]


def build_network(name: str, out_dir: Path | None = None) -> Path:
    """Build bundled network ``name`` and return the path of its ``.net.xml``.

    With ``out_dir`` the net is written there (for netedit / sumo-gui); otherwise into the
    cache, reusing an earlier build of the same sources.
    """
    if name not in BUNDLED:
        raise ScenarioError(
            f"network: unknown bundled network {name!r} (bundled: {', '.join(BUNDLED)})"
        )
    source = BUNDLED[name]
    if out_dir is None:
        target_dir = cache_dir() / f"{name}-{source_hash(source)}"
        target = target_dir / f"{name}.net.xml"
        if target.exists():
            return target
    else:
        target_dir = Path(out_dir)
        target = target_dir / f"{name}.net.xml"
    target_dir.mkdir(parents=True, exist_ok=True)
    root = package_data_dir("networks")
    with tempfile.TemporaryDirectory(dir=target_dir, prefix=".build-") as tmp:
        tmp_net = Path(tmp) / target.name
        cmd = source.build_command(root, tmp_net)
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not tmp_net.exists():
            detail = (proc.stderr or proc.stdout).strip().splitlines()
            raise RuntimeError(
                f"{Path(cmd[0]).name} failed for {name}: {detail[0] if detail else proc.returncode}"
            )
        os.replace(tmp_net, target)
    return target


def resolve_network(network: str, base_dir: str | None = None) -> Path:
    """Path of a scenario's ``network``: a bundled build, a network shipped with SUMO
    (``sumo:tools/game/DRT/osm.net.xml``, relative to the installed SUMO's home), or the
    user's file (relative to the scenario's folder ``base_dir``; checked to exist)."""
    if network in BUNDLED:
        return build_network(network)
    if network.startswith(SUMO_PREFIX):
        home = sumo_home()
        if home is None:
            raise ScenarioError(f"network: {network!r} needs an installed SUMO (eclipse-sumo)")
        network = str(home / network.removeprefix(SUMO_PREFIX))
    path = Path(network).expanduser()
    if not path.is_absolute() and base_dir and (Path(base_dir) / path).exists():
        path = Path(base_dir) / path
    if not path.exists():
        hint = did_you_mean(network, BUNDLED) if len(path.parts) == 1 else ""
        raise ScenarioError(
            f"network: {network!r} is neither a bundled network{hint} "
            f"({', '.join(BUNDLED)}) nor an existing file"
        )
    if not path.is_file():
        raise ScenarioError(f"network: {path} is a folder, not a file (give its .net.xml)")
    if not path.name.endswith((".net.xml", ".net.xml.gz")):
        raise ScenarioError(f"network: {path} is not a SUMO network (expected a .net.xml file)")
    return path.resolve()
