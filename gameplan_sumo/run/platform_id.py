"""Where a run ran: recorded beside its figures, so that a re-run that differs can say so.

SUMO's binaries use the machine's C library (its maths functions pick code paths by CPU), so
the last bits of a result can differ between machines; on a large network such differences
can grow into different figures. ``gameplan-sumo verify`` names the two platforms when a
re-run differs and they are not the same.
"""

from __future__ import annotations

import functools
import platform
from pathlib import Path


@functools.cache
def platform_id() -> str:
    """OS and machine, C library, CPU model and Python, as one line."""
    libc, libc_version = platform.libc_ver()
    parts = [
        f"{platform.system()} {platform.machine()}",
        f"{libc} {libc_version}".strip() or "libc unknown",
        _cpu_model(),
        f"Python {platform.python_version()}",
    ]
    return ", ".join(p for p in parts if p)


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()
