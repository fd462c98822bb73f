"""Registry of junction strategies, by name.

A strategy is a factory ``factory(context) -> Controller | None`` that builds the
controller of one run; ``None`` means SUMO's own right of way (no controller).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

#: name -> factory(StrategyContext) returning a Controller or None.
_STRATEGIES: dict[str, Callable[..., Any]] = {}


@dataclass(frozen=True)
class StrategyContext:
    """What a strategy may build its controller from: map data, settings, its own seeded
    random stream. No vehicle ground truth."""

    network: Any  # junctions.NetworkModel
    scenario: Any  # scenario.Scenario
    rng: np.random.Generator


def register_strategy(name: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorator: register a controller factory under ``name`` (a duplicate name is an error)."""

    def decorate(factory: Callable[..., Any]) -> Callable[..., Any]:
        if name in _STRATEGIES:
            raise ValueError(f"strategy {name!r} is already registered")
        _STRATEGIES[name] = factory
        return factory

    return decorate


def available_strategies() -> list[str]:
    return sorted(_STRATEGIES)


def strategy_factory(name: str) -> Callable[..., Any]:
    try:
        return _STRATEGIES[name]
    except KeyError:
        raise KeyError(
            f"unknown strategy {name!r} (available: {', '.join(available_strategies())})"
        ) from None


@register_strategy("sumo")
def _native_right_of_way(_ctx: StrategyContext) -> None:
    """SUMO's own junction rules (right_before_left, allway_stop, priority, zipper): no controller."""
    return None


def _turn_controller(ctx: StrategyContext, name: str, bidder: Any) -> Any:
    from .control import TurnController

    s = ctx.scenario
    return TurnController(ctx.network.junctions, bidder, name, s.control, s.concurrent, ctx.rng)


@register_strategy("gameplan")
def _gameplan(ctx: StrategyContext) -> Any:
    """GamePlan: the position auction with bid = the behaviour profile's zeta."""
    from .behavior import context_for, make_profile
    from .bidding import ProfileBids

    s = ctx.scenario
    profile = make_profile(s.behavior.profile, s.behavior, context_for(ctx.network, s))
    return _turn_controller(ctx, "gameplan", ProfileBids(profile))


@register_strategy("fifo")
def _fifo(ctx: StrategyContext) -> Any:
    """First come (into the control zone), first served."""
    from .bidding import FifoBids

    return _turn_controller(ctx, "fifo", FifoBids())


@register_strategy("random")
def _random(ctx: StrategyContext) -> Any:
    """Bids drawn at random, independent of behaviour."""
    from .bidding import RandomBids

    return _turn_controller(
        ctx, "random", RandomBids(np.random.default_rng(ctx.rng.integers(2**63)))
    )


@register_strategy("economic")
def _economic(ctx: StrategyContext) -> Any:
    """Monetary auction with wallets (Carlino et al. 2013)."""
    from .bidding import EconomicBids

    e = ctx.scenario.control
    bidder = EconomicBids(
        np.random.default_rng(ctx.rng.integers(2**63)),
        wallet_range=(e.wallet_min, e.wallet_max),
        bid_share=e.bid_share,
        subsidy_per_s=e.subsidy_per_s,
    )
    return _turn_controller(ctx, "economic", bidder)
