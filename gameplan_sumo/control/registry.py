"""Junction strategies by name, and what a strategy may build its controller from.

A strategy is a factory ``factory(context) -> Controller | None``; ``None`` means SUMO's own
right of way (no controller). Register one with :func:`register_strategy`; the built-in
strategies are in :mod:`gameplan_sumo.control.strategies`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..behavior import BehaviorConfig, ProfileContext
from ..model.agents import ActiveAgentIndex
from ..model.commands import Command
from ..model.network import NetworkModel
from ..model.snapshot import Snapshot
from .settings import ControlConfig


class Controller(Protocol):
    """A junction controller. ``decide`` is called once per simulation step."""

    def decide(self, snapshot: Snapshot) -> list[Command]: ...


@dataclass(frozen=True)
class StrategyContext:
    """What a strategy may build its controller from: map data, settings, its own seeded
    random stream. No vehicle ground truth."""

    network: NetworkModel
    control: ControlConfig
    #: Let non-conflicting movements go together (false: strictly one at a time).
    concurrent: bool
    behavior: BehaviorConfig
    profile_context: ProfileContext
    rng: np.random.Generator
    #: The run's shared active-agent index (one pass over each snapshot for everyone who
    #: shares it); None: the controller builds its own from ``network`` and ``control``.
    zones: ActiveAgentIndex | None = None

    def agent_index(self) -> ActiveAgentIndex:
        """The shared index, or a new one for this network and zone length."""
        if self.zones is not None:
            return self.zones
        return ActiveAgentIndex(self.network.junctions.values(), self.control.zone_length_m)


StrategyFactory = Callable[[StrategyContext], Controller | None]

_STRATEGIES: dict[str, StrategyFactory] = {}


def register_strategy(name: str) -> Callable[[StrategyFactory], StrategyFactory]:
    """Decorator: register a controller factory under ``name`` (a duplicate name is an error)."""

    def decorate(factory: StrategyFactory) -> StrategyFactory:
        if name in _STRATEGIES:
            raise ValueError(f"strategy {name!r} is already registered")
        _STRATEGIES[name] = factory
        return factory

    return decorate


def available_strategies() -> list[str]:
    return sorted(_STRATEGIES)


def strategy_factory(name: str) -> StrategyFactory:
    try:
        return _STRATEGIES[name]
    except KeyError:
        raise KeyError(
            f"unknown strategy {name!r} (available: {', '.join(available_strategies())})"
        ) from None
