"""The built-in strategies: SUMO's own rules, and the turn controller with each bidder."""

from __future__ import annotations

import numpy as np

from ..behavior import make_profile
from ..behavior.bids import BidMemory
from . import oracle  # noqa: F401 - registers the labelled ablation ``oracle``
from .bidding import Bidder, EconomicBids, FifoBids, ProfileBids, RandomBids
from .registry import StrategyContext, register_strategy
from .turns import TurnController


@register_strategy("sumo")
def _native_right_of_way(_ctx: StrategyContext) -> None:
    """SUMO's own junction rules (right_before_left, allway_stop, priority, zipper): no controller."""
    return None


def _turn_controller(ctx: StrategyContext, name: str, bidder: Bidder) -> TurnController:
    return TurnController(
        ctx.network.junctions,
        bidder,
        name,
        ctx.control,
        ctx.concurrent,
        ctx.rng,
        index=ctx.agent_index(),
    )


@register_strategy("gameplan")
def _gameplan(ctx: StrategyContext) -> TurnController:
    """GamePlan: the position auction with bid = the behaviour profile's zeta."""
    b = ctx.behavior
    profile = make_profile(b.profile, b, ctx.profile_context)
    memory = BidMemory(b.bid_memory, ctx.agent_index())
    return _turn_controller(ctx, "gameplan", ProfileBids(profile, memory))


@register_strategy("fifo")
def _fifo(ctx: StrategyContext) -> TurnController:
    """First come (into the control zone), first served."""
    return _turn_controller(ctx, "fifo", FifoBids())


@register_strategy("random")
def _random(ctx: StrategyContext) -> TurnController:
    """Bids drawn at random, independent of behaviour."""
    bidder = RandomBids(np.random.default_rng(ctx.rng.integers(2**63)))
    return _turn_controller(ctx, "random", bidder)


@register_strategy("economic")
def _economic(ctx: StrategyContext) -> TurnController:
    """Monetary auction with wallets (Carlino et al. 2013)."""
    e = ctx.control
    bidder = EconomicBids(
        np.random.default_rng(ctx.rng.integers(2**63)),
        wallet_range=(e.wallet_min, e.wallet_max),
        bid_share=e.bid_share,
        subsidy_per_s=e.subsidy_per_s,
    )
    return _turn_controller(ctx, "economic", bidder)
