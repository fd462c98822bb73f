"""Locating SUMO's binaries and version from the PyPI wheels (no SUMO_HOME needed)."""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
from pathlib import Path


class SumoNotFound(RuntimeError):
    """No SUMO binary could be found."""


@functools.cache
def sumo_home() -> Path | None:
    """SUMO's home folder: the ``eclipse-sumo`` wheel's, else ``$SUMO_HOME``."""
    try:
        import sumo  # the eclipse-sumo wheel

        return Path(sumo.SUMO_HOME)
    except (ImportError, AttributeError):
        env = os.environ.get("SUMO_HOME")
        return Path(env) if env else None


@functools.cache
def binary(name: str) -> str:
    """Absolute path of a SUMO tool such as ``sumo``, ``sumo-gui`` or ``netconvert``."""
    home = sumo_home()
    if home is not None:
        candidate = home / "bin" / name
        if candidate.exists():
            return str(candidate)
    found = shutil.which(name)
    if found:
        return found
    raise SumoNotFound(
        f"cannot find the SUMO program {name!r}: install the 'eclipse-sumo' package "
        "(pip install eclipse-sumo) or set SUMO_HOME"
    )


@functools.cache
def sumo_version() -> str:
    """Version string of the ``sumo`` binary, e.g. ``1.28.0``."""
    out = subprocess.run([binary("sumo"), "--version"], capture_output=True, text=True, check=False)
    first = (out.stdout or out.stderr).splitlines()[0] if (out.stdout or out.stderr) else ""
    # "Eclipse SUMO sumo 1.28.0" (possibly followed by a git hash)
    for token in first.split():
        if token[:1].isdigit():
            return token
    return first.strip() or "unknown"
