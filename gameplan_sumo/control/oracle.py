"""ABLATION ``oracle``: the position auction with bid = the driver's true hidden valuation.

The upper bound any behaviour profile can reach (a perfect estimator of v). It is the one
controller that reads ground truth, and it reads it only one way: the simulated drivers'
side hands it their audited lookup (``drivers.reactions.Drivers.hidden_valuation``, the same
one the ``envy-oracle`` trigger uses) because it says it reads hidden information
(:class:`ReadsHiddenValuations`). :class:`~gameplan_sumo.control.registry.StrategyContext`
still has no field for ground truth; no other strategy declares the protocol, so none is
handed the lookup. Label its results as an ablation, never as a deployable strategy.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

from .registry import StrategyContext, register_strategy
from .turns import TurnController

#: vehicle -> its driver's hidden valuation (None: a vehicle without a simulated driver).
ValuationLookup = Callable[[str], float | None]


@runtime_checkable
class ReadsHiddenValuations(Protocol):
    """A controller that must be handed the drivers' hidden valuations (ablations only)."""

    uses_hidden_information: bool

    def connect_valuations(self, lookup: ValuationLookup) -> None: ...


class OracleBids:
    """Bid = the agent's true valuation (0 for a vehicle without a simulated driver)."""

    def __init__(self) -> None:
        self._lookup: ValuationLookup | None = None

    def connect(self, lookup: ValuationLookup) -> None:
        self._lookup = lookup

    def observe(self, snap):
        pass

    def bids(self, junction, agents, queued, zone_entry_s, now_s):
        if not agents:
            return {}
        if self._lookup is None:
            raise RuntimeError(
                "strategy oracle: no valuations connected (it needs the run's simulated "
                "drivers; it cannot run behind the decision service)"
            )
        return {a: _or_zero(self._lookup(a)) for a in agents}

    def on_release(self, vehicle, result):
        pass


def _or_zero(v: float | None) -> float:
    return 0.0 if v is None else float(v)


class OracleController(TurnController):
    """The turn controller with :class:`OracleBids`, connectable to the hidden valuations."""

    uses_hidden_information = True

    def connect_valuations(self, lookup: ValuationLookup) -> None:
        self.oracle.connect(lookup)

    @property
    def oracle(self) -> OracleBids:
        assert isinstance(self.bidder, OracleBids)
        return self.bidder


@register_strategy("oracle")
def _oracle(ctx: StrategyContext) -> OracleController:
    """ABLATION: bid = the driver's true hidden valuation (the profile's upper bound)."""
    return OracleController(
        ctx.network.junctions,
        OracleBids(),
        "oracle",
        ctx.control,
        ctx.concurrent,
        ctx.rng,
        index=ctx.agent_index(),
    )
