"""One run: prepare (check and plan), the step loop, the typed summary, the run folder's files.

The names below are imported on first use, so that checking a scenario (``prepare_run``,
``gameplan-sumo validate``) does not load the step loop and with it libsumo, pandas and
scipy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .loop import Observer, run
    from .prepare import PreparedRun, prepare_run
    from .summary import RunSummary

#: Each public name and the submodule that defines it.
_WHERE = {
    "Observer": "loop",
    "run": "loop",
    "PreparedRun": "prepare",
    "prepare_run": "prepare",
    "RunSummary": "summary",
}

__all__ = ["Observer", "PreparedRun", "RunSummary", "prepare_run", "run"]


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # found directly from now on
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
