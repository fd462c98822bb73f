"""The signals what-ifs: a copy of a network whose signals are removed (the chosen
signalized junctions become unsignalized: netconvert patches their node type, so the
controller can take them over), replaced by stop signs, or made actuated.

The user's network is never changed: converted networks go into the build cache, keyed by a
hash of the source file's content, the junctions and the conversion.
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

#: netconvert's own actuated programs for every signal (plans rebuilt from the network).
ACTUATED_OPTIONS = ("--tls.rebuild", "true", "--tls.default-type", "actuated")


def signalized_junctions(path: Path) -> list[str]:
    """Ids of the junctions of ``path`` that have a traffic light."""
    return sorted(
        n.getID() for n in read_sumo_net(path).getNodes() if "traffic_light" in n.getType()
    )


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
    every = set(ids) == set(present)
    return _converted(path, " ".join([*ids, to_type]), [], patch, discard_on_failure=every)


def _converted(
    path: Path,
    what: str,
    options: list[str],
    node_patch: str | None,
    discard_on_failure: bool = False,
) -> Path:
    """``path`` rebuilt by netconvert with ``options`` (and a plain-XML node patch), cached
    under a hash of the file's content, ``what`` and the SUMO version; if it fails and
    ``discard_on_failure``, once more discarding the loaded signal programs."""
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
        if (proc.returncode != 0 or not out.exists()) and discard_on_failure:
            cmd.append("--tls.discard-loaded")
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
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
