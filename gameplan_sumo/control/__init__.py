"""Junction control: the position auction, the bidders, the turn controller that enforces
the order, the strategy registry and the deadlock detector. Pure: sees only snapshots and
map data, returns commands. Importing this package registers the built-in strategies."""

from . import strategies
from .registry import (
    Controller,
    StrategyContext,
    available_strategies,
    register_strategy,
    strategy_factory,
)
from .settings import ControlConfig

__all__ = [
    "ControlConfig",
    "Controller",
    "StrategyContext",
    "available_strategies",
    "register_strategy",
    "strategies",
    "strategy_factory",
]
