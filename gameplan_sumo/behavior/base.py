"""What every behaviour profile shares: its scores, its map context, and the registry of
profiles by name."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..model.network import NetworkModel
from ..model.snapshot import Snapshot
from .settings import BehaviorConfig

#: Indicators that make up CMetric's zeta (see ``cmetric.py``).
INDICATORS = ("overtaking", "overspeeding", "closeness_trend", "lane_change", "weaving")


@dataclass(frozen=True)
class ProfileScores:
    """zeta per vehicle at one step, aligned with ``ids``: the snapshot's vehicles, or the
    ones asked for (``rows``).

    ``observed_s`` is how long each vehicle has been observed, capped at the window [s];
    a vehicle is fully scored once ``observed_s`` reaches the window.
    """

    time_s: float
    ids: tuple[str, ...]
    zeta: np.ndarray
    observed_s: np.ndarray
    #: Indicator name -> values (CMetric only), for inspection and calibration.
    indicators: dict[str, np.ndarray] = field(default_factory=dict)

    def as_dict(self) -> dict[str, float]:
        return dict(zip(self.ids, self.zeta.tolist(), strict=True))


@dataclass(frozen=True)
class ProfileContext:
    """Static map data a profile may use (no vehicle ground truth)."""

    step_length_s: float
    #: Speed limit per lane id [m/s] (normal lanes).
    lane_speed_m_s: dict[str, float] = field(default_factory=dict)


def context_for(
    network: NetworkModel, step_length_s: float, speed_limit_m_s: float | None
) -> ProfileContext:
    """The map data of a run: lane speed limits, or ``speed_limit_m_s`` on every lane."""
    lanes = network.lane_speed_m_s
    if speed_limit_m_s is not None:
        lanes = dict.fromkeys(lanes, speed_limit_m_s)
    return ProfileContext(step_length_s, lanes)


class BehaviorProfile(Protocol):
    name: str

    def update(self, snapshot: Snapshot, rows: np.ndarray | None = None) -> ProfileScores:
        """Add the snapshot to every vehicle's history; score the vehicles at ``rows``
        (indices into the snapshot; None: all of them)."""
        ...


_PROFILES: dict[str, Callable[..., BehaviorProfile]] = {}


def register_profile(name: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorator: register a profile factory ``factory(config, context)`` under ``name``."""

    def decorate(factory: Callable[..., Any]) -> Callable[..., Any]:
        if name in _PROFILES:
            raise ValueError(f"behaviour profile {name!r} is already registered")
        _PROFILES[name] = factory
        return factory

    return decorate


def available_profiles() -> list[str]:
    return sorted(_PROFILES)


def make_profile(name: str, config: BehaviorConfig, context: ProfileContext) -> BehaviorProfile:
    """Build the profile ``name`` for one run."""
    try:
        factory = _PROFILES[name]
    except KeyError:
        raise KeyError(
            f"unknown behaviour profile {name!r} (available: {', '.join(sorted(_PROFILES))})"
        ) from None
    return factory(config, context)


def rank_descending(scores: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Indices that sort ``scores`` from highest to lowest, ties broken at random by ``rng``
    (the run's seeded generator, so the same seed gives the same order)."""
    scores = np.asarray(scores, dtype=float)
    return np.lexsort((rng.random(len(scores)), -scores))
