"""gameplan-sumo: game-theoretic, behaviour-aware junction management for Eclipse SUMO.

Layers, each importing only the ones below it (checked in CI with import-linter, see
``.importlinter``):

- ``cli``: the ``gameplan-sumo`` command (parse, call, print);
- ``study``: sweeps, profile evaluation, reports, statistics;
- ``run``: one run (prepare, step loop, summary, result files);
- ``sumo``: the SUMO adapter (binaries, networks, libsumo / TraCI backends, outputs);
- ``config``: the scenario schema, scenario and sweep files, bundled data;
- ``drivers``: the simulated humans (population, demand, reactions);
- ``control``: auctions, bidders, the turn controller, strategies, deadlock detection;
- ``behavior``: behaviour profiles (CMetric);
- ``model``: snapshots, commands, the network model, active agents, seeds, errors;
- ``api``: the Python API, ``run``, ``compare``, ``sweep`` (loaded on first use, so that
  ``import gameplan_sumo`` stays cheap and starts no SUMO).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

__version__ = "0.1.0"

#: Names served lazily from ``gameplan_sumo.api`` (imported on first use, by name, so that
#: no layer below reaches the API through this package's ``__version__``).
_API = ("compare", "sweep", "scenario", "RunResult", "RunsFailed", "ScenarioError")

__all__ = ["__version__", "run", *_API]


def __getattr__(name: str) -> Any:
    if name in _API:
        return getattr(importlib.import_module("gameplan_sumo.api"), name)
    raise AttributeError(f"module 'gameplan_sumo' has no attribute {name!r}")


def __dir__() -> list[str]:
    """``dir(gameplan_sumo)``: the API (``run``, ``compare``, ``sweep`` ...) besides the rest."""
    here = dict(globals())
    loaded = [
        n
        for n, v in here.items()
        if isinstance(v, types.ModuleType) and v.__name__.startswith(__name__ + ".")
    ]
    return sorted({*__all__, *loaded, *(n for n in here if n.startswith("__"))})


class _RunEntry:
    """``gameplan_sumo.run``: called, the API's :func:`gameplan_sumo.api.run`; otherwise the
    ``gameplan_sumo.run`` package (``gameplan_sumo.run.prepare_run``, its submodules).
    ``help()`` and ``inspect.signature`` show the API function's (importing it then)."""

    @property
    def __doc__(self) -> str | None:  # type: ignore[override]
        import inspect

        run = importlib.import_module("gameplan_sumo.api").run
        return f"run{inspect.signature(run)}\n\n{inspect.getdoc(run)}"

    @property
    def __signature__(self) -> Any:
        import inspect

        return inspect.signature(importlib.import_module("gameplan_sumo.api").run)

    @property
    def __wrapped__(self) -> Any:
        return importlib.import_module("gameplan_sumo.api").run

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return importlib.import_module("gameplan_sumo.api").run(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        return getattr(importlib.import_module("gameplan_sumo.run"), name)

    def __repr__(self) -> str:
        return "<gameplan_sumo.run: call it to simulate a scenario (gameplan_sumo.api.run)>"


class _Package(types.ModuleType):
    """The package module: its ``run`` attribute stays the entry point above even after the
    ``gameplan_sumo.run`` subpackage is imported (which would otherwise rebind it)."""

    @property
    def run(self) -> _RunEntry:
        return _RUN

    @run.setter
    def run(self, _module: Any) -> None:  # the import system binding the subpackage
        pass


_RUN = _RunEntry()
sys.modules[__name__].__class__ = _Package
