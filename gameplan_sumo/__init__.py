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
_API = ("compare", "sweep", "scenario", "RunResult", "ScenarioError")

__all__ = ["__version__", "run", *_API]


def __getattr__(name: str) -> Any:
    if name in _API:
        return getattr(importlib.import_module("gameplan_sumo.api"), name)
    raise AttributeError(f"module 'gameplan_sumo' has no attribute {name!r}")


class _RunEntry:
    """``gameplan_sumo.run``: called, the API's :func:`gameplan_sumo.api.run`; otherwise the
    ``gameplan_sumo.run`` package (``gameplan_sumo.run.prepare_run``, its submodules)."""

    __doc__ = "Simulate a scenario once: gameplan_sumo.run('intersection', strategy='gameplan')."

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
