"""What makes a held driver break form: named triggers, each a hazard rate [1/s] computed
from what that one driver can perceive.

A trigger sees a :class:`Perception`: the driver's own valuation, how long it has waited,
and which vehicles it saw join the wait after it yet go onto the junction before it. It has
no field for another driver's valuation or class. The one exception is ``envy-oracle``, the
rule of the first studies ("a driver with a lower *hidden* valuation was ranked ahead of
me"), kept as a labelled ablation: it is given ``envied`` only because it says it reads
hidden information (``uses_hidden_information``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from .settings import TRIGGERS, IncentiveConfig


@dataclass(frozen=True)
class Perception:
    """One held driver's view at one step."""

    #: Its own hidden valuation (impatience) in [0, 1].
    valuation: float
    #: How long it has been held as an active agent [s].
    waited_s: float
    #: Vehicles it saw join the wait at its junction after it and go before it.
    overtaken_by: int
    #: envy-oracle only: was a driver with a lower hidden valuation ranked ahead of it?
    envied: bool = False
    #: The factor that stands for v in its hazard (``incentive.hazard_shape``; see
    #: :func:`hazard_weights`); None: its own valuation (``proportional``).
    weight: float | None = None

    @property
    def hazard_weight(self) -> float:
        return self.valuation if self.weight is None else self.weight


class Trigger(Protocol):
    name: str
    #: True only for the oracle ablation: its rate depends on other drivers' hidden data.
    uses_hidden_information: bool

    def rate_per_s(self, p: Perception) -> float: ...


@dataclass(frozen=True)
class Impatience:
    """The paper's premise: impatient drivers who are made to wait act out. The hazard grows
    with the driver's own valuation and its own waiting time: base * v * wait / wait_scale."""

    base_rate_per_s: float
    wait_scale_s: float
    name: str = "impatience"
    uses_hidden_information: bool = False

    def rate_per_s(self, p: Perception) -> float:
        return self.base_rate_per_s * p.hazard_weight * p.waited_s / self.wait_scale_s


@dataclass(frozen=True)
class Unfairness:
    """Resentment of queue jumping, as seen: each vehicle that joined the wait after the
    driver but went first adds base * v to its hazard."""

    base_rate_per_s: float
    name: str = "unfairness"
    uses_hidden_information: bool = False

    def rate_per_s(self, p: Perception) -> float:
        return self.base_rate_per_s * p.hazard_weight * p.overtaken_by


@dataclass(frozen=True)
class EnvyOracle:
    """ABLATION, reads hidden information: a driver envies when one with a lower true
    valuation was ranked ahead of it; then base * v * (1 + wait / wait_scale). A perfect
    estimator makes this collision-free by construction."""

    base_rate_per_s: float
    wait_scale_s: float
    name: str = "envy-oracle"
    uses_hidden_information: bool = True

    def rate_per_s(self, p: Perception) -> float:
        if not p.envied:
            return 0.0
        return self.base_rate_per_s * p.hazard_weight * (1.0 + p.waited_s / self.wait_scale_s)


def hazard_weights(drivers: dict[str, tuple[str, float]], shape: str) -> dict[str, float]:
    """Vehicle -> the factor that stands for v in its hazard, from vehicle -> (class, v):
    ``proportional``: its own v; ``none``: the mean v of all ``drivers`` (the same mean
    rate, independent of any one driver's v); ``class``: the mean v of its class."""
    if shape == "proportional":
        return {vid: v for vid, (_, v) in drivers.items()}
    if shape not in ("none", "class"):
        raise ValueError(f"unknown hazard shape {shape!r} (known: proportional, none, class)")
    groups: dict[str, list[float]] = {}
    for cls, v in drivers.values():
        groups.setdefault(cls if shape == "class" else "", []).append(v)
    means = {g: math.fsum(vs) / len(vs) for g, vs in groups.items()}  # order-free sum
    return {vid: means[cls if shape == "class" else ""] for vid, (cls, _) in drivers.items()}


def make_trigger(settings: IncentiveConfig) -> Trigger:
    """The trigger the scenario names (``incentive.trigger``)."""
    s = settings
    if s.trigger == "impatience":
        return Impatience(s.base_rate_per_s, s.wait_scale_s)
    if s.trigger == "unfairness":
        return Unfairness(s.base_rate_per_s)
    if s.trigger == "envy-oracle":
        return EnvyOracle(s.base_rate_per_s, s.wait_scale_s)
    raise ValueError(f"unknown trigger {s.trigger!r} (known: {', '.join(TRIGGERS)})")
