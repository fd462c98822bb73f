"""The "remove these signals" what-if: a copy of a network whose chosen signalized junctions
become unsignalized (netconvert patches their node type), so the controller can take them over.

The user's network is never changed: converted networks go into the build cache, keyed by a
hash of the source file's content, the junctions and the new type.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

from ..model.errors import ScenarioError
from .binaries import binary, sumo_version
from .netread import read_sumo_net
from .networks import cache_dir


def signalized_junctions(path: Path) -> list[str]:
    """Ids of the junctions of ``path`` that have a traffic light."""
    return sorted(
        n.getID() for n in read_sumo_net(path).getNodes() if "traffic_light" in n.getType()
    )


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
    digest = hashlib.sha256(Path(path).read_bytes())
    digest.update(" ".join([*ids, to_type, sumo_version()]).encode())
    target_dir = cache_dir() / "without-signals" / digest.hexdigest()[:16]
    target = target_dir / Path(path).name
    if target.exists():
        return target
    target_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target_dir, prefix=".build-") as tmp:
        patch = Path(tmp) / "types.nod.xml"
        nodes = "".join(f'    <node id="{j}" type="{to_type}"/>\n' for j in ids)
        patch.write_text(f"<nodes>\n{nodes}</nodes>\n", encoding="utf-8")
        out = Path(tmp) / target.name
        cmd = [binary("netconvert"), "-s", str(path), "-n", str(patch), "-o", str(out)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not out.exists():
            detail = (proc.stderr or proc.stdout).strip().splitlines()
            raise ScenarioError(f"signals: netconvert failed: {detail[-1] if detail else ''}")
        os.replace(out, target)
    return target
