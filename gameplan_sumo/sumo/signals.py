"""The signals what-ifs: a copy of a network whose signals are removed (the chosen
signalized junctions become unsignalized: netconvert patches their node type, so the
controller can take them over), replaced by stop signs, or made actuated.

The user's network is never changed: converted networks go into the build cache, keyed by a
hash of the source file's content, the junctions and the conversion.
"""

from __future__ import annotations

import gzip
import hashlib
import os
import subprocess
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from ..model.errors import ScenarioError
from .binaries import binary, sumo_version
from .netread import read_sumo_net
from .networks import cache_dir

#: netconvert's own actuated programs for every signal (plans rebuilt from the network).
ACTUATED_OPTIONS = ("--tls.rebuild", "true", "--tls.default-type", "actuated")


def signalized_junctions(path: Path) -> list[str]:
    """Ids of the junctions of ``path`` that have a traffic light."""
    return sorted(
        n.getID() for n in read_sumo_net(path).getNodes() if "traffic_light" in n.getType()
    )


def frozen_signals(path: Path, longer_than_s: float) -> dict[str, float]:
    """Signals of ``path`` whose programs hold a phase longer than ``longer_than_s`` [s]
    (a game's or a manual program, switched by hand): signal id -> that phase [s]. Such a
    signal never changes within a run of that length."""
    frozen: dict[str, float] = {}
    with gzip.open(path) if path.suffix == ".gz" else open(path, "rb") as stream:
        for _, el in ET.iterparse(stream, events=("end",)):
            if el.tag == "tlLogic" and el.get("type", "static") == "static":
                phases = [float(p.get("duration", 0)) for p in el.iter("phase")]
                if max(phases, default=0.0) > longer_than_s:
                    tl = el.get("id", "")
                    frozen[tl] = max(*phases, frozen.get(tl, 0.0))
            if el.tag in ("edge", "tlLogic", "junction", "connection"):
                el.clear()
    return frozen


def apply_signals(path: Path, signals: str | list[str], removal_type: str = "priority") -> Path:
    """The network a scenario's ``signals:`` asks for: ``keep`` is ``path`` itself;
    ``remove`` / a list of ids turn those into ``removal_type`` junctions; ``allway_stop``
    turns every signal into an all-way stop; ``actuated`` gives every signal SUMO's
    actuated program (netconvert ``--tls.rebuild --tls.default-type actuated``: plans are
    rebuilt, the original timings are not kept)."""
    if signals == "allway_stop":
        return without_signals(path, "remove", "allway_stop")
    if signals == "actuated":
        if not signalized_junctions(path):
            return path
        return _converted(path, "actuated", [*ACTUATED_OPTIONS], None)
    return without_signals(path, signals, removal_type)


def without_signals(path: Path, signals: str | list[str], to_type: str = "priority") -> Path:
    """``path`` with the junctions in ``signals`` (``remove``: every signalized one) turned
    into ``to_type`` junctions; ``keep`` returns ``path`` itself."""
    if signals == "keep":
        return path
    present = signalized_junctions(path)
    ids = present if signals == "remove" else list(signals)
    unknown = [j for j in ids if j not in present]
    if unknown:
        raise ScenarioError(
            f"signals: {unknown[0]!r} is not a signalized junction of {path.name}"
            f" ({len(present)} are, e.g. {', '.join(present[:5]) or 'none'})"
        )
    if not ids:
        return path
    nodes = "".join(f'    <node id="{j}" type="{to_type}"/>\n' for j in ids)
    patch = f"<nodes>\n{nodes}</nodes>\n"
    # netconvert 1.28 dies without a word on some loaded programs of a junction it no longer
    # signals (bs3d's game programs); with every signal removed, no loaded program is needed
    every = (ids, to_type) if set(ids) == set(present) else None
    return _converted(path, " ".join([*ids, to_type]), [], patch, all_removed=every)


def _converted(
    path: Path,
    what: str,
    options: list[str],
    node_patch: str | None,
    all_removed: tuple[list[str], str] | None = None,
) -> Path:
    """``path`` rebuilt by netconvert with ``options`` (and a plain-XML node patch), cached
    under a hash of the file's content, ``what`` and the SUMO version; if it fails and
    ``all_removed`` (every signal's node ids and their new type), once more discarding the
    loaded signal programs, and then through netconvert's plain-XML round trip."""
    digest = hashlib.sha256(Path(path).read_bytes())
    digest.update(" ".join([what, sumo_version()]).encode())
    target_dir = cache_dir() / "without-signals" / digest.hexdigest()[:16]
    target = target_dir / Path(path).name
    if target.exists():
        return target
    target_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target_dir, prefix=".build-") as tmp:
        out = Path(tmp) / target.name
        cmd = [binary("netconvert"), "-s", str(path), *options, "-o", str(out)]
        if node_patch is not None:
            patch = Path(tmp) / "types.nod.xml"
            patch.write_text(node_patch, encoding="utf-8")
            cmd += ["-n", str(patch)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if (proc.returncode != 0 or not out.exists()) and all_removed is not None:
            cmd.append("--tls.discard-loaded")
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            if proc.returncode != 0 or not out.exists():
                # and on fkk_in's signal 335525545 even so; netconvert's plain-XML round
                # trip (the network as node, edge, connection and type files) converts it
                proc = _via_plain_xml(path, *all_removed, Path(tmp), out)
        if proc.returncode != 0 or not out.exists():
            raise ScenarioError(f"signals: {netconvert_failure(proc)}")
        os.replace(out, target)
    return target


def netconvert_failure(proc: subprocess.CompletedProcess, lines: int = 3) -> str:
    """What a failed netconvert said: its return code and the last non-empty lines of its
    stderr (else stdout), or that it printed nothing (e.g. a crash)."""
    returncode = proc.returncode
    for text in (proc.stderr, proc.stdout):
        said = [ln.strip() for ln in (text or "").splitlines() if ln.strip()]
        if said:
            return f"netconvert failed (exit code {returncode}): " + " | ".join(said[-lines:])
    return f"netconvert exited with code {returncode} and printed nothing"


def _via_plain_xml(
    path: Path, ids: list[str], to_type: str, tmp: Path, out: Path
) -> subprocess.CompletedProcess:
    """Convert ``path`` by writing it as plain XML, retyping the nodes ``ids`` there (and
    dropping their signal ids), and building it again without any signal program."""
    prefix = tmp / "plain"
    netconvert = binary("netconvert")
    cmd = [netconvert, "-s", str(path), "--plain-output-prefix", str(prefix)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    nod = Path(f"{prefix}.nod.xml")
    if proc.returncode != 0 or not nod.exists():
        return proc
    tree = ET.parse(nod)
    wanted = set(ids)
    for node in tree.getroot().iter("node"):
        if node.get("id") in wanted:
            node.set("type", to_type)
            node.attrib.pop("tl", None)
            node.attrib.pop("tlType", None)
            node.attrib.pop("tlLayout", None)
    tree.write(nod, encoding="utf-8", xml_declaration=True)
    cmd = [netconvert, "-n", str(nod), "-e", f"{prefix}.edg.xml", "-x", f"{prefix}.con.xml"]
    if Path(f"{prefix}.typ.xml").exists():
        cmd += ["-t", f"{prefix}.typ.xml"]
    return subprocess.run([*cmd, "-o", str(out)], capture_output=True, text=True, check=False)
