"""Behaviour profiles: per-vehicle aggressiveness scores zeta from observed trajectories.

A profile is fed one :class:`~gameplan_sumo.observation.Snapshot` per step and returns
:class:`ProfileScores` aligned with the snapshot. It sees only what sensors see; the
snapshot type has no field for a vehicle's type or valuation. Profiles are registered
by name (``cmetric``, ``speed-ratio``) and chosen with the scenario key ``behavior.profile``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..observation import Snapshot

#: Indicators that make up CMetric's zeta (see ``cmetric.py``).
INDICATORS = ("overtaking", "overspeeding", "closeness_trend", "lane_change", "weaving")


@dataclass(frozen=True)
class ProfileScores:
    """zeta per vehicle at one step, aligned with the snapshot's ``ids``.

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


def context_for(network: Any, scenario: Any) -> ProfileContext:
    """The map data of a run: lane speed limits, or the scenario's ``speed_limit`` on every lane."""
    lanes = network.lane_speed_m_s
    if scenario.speed_limit_m_s is not None:
        lanes = dict.fromkeys(lanes, scenario.speed_limit_m_s)
    return ProfileContext(scenario.step_length_s, lanes)


class BehaviorProfile(Protocol):
    name: str

    def update(self, snapshot: Snapshot) -> ProfileScores: ...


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
    _load_builtin()
    return sorted(_PROFILES)


def make_profile(name: str, config: Any, context: ProfileContext) -> BehaviorProfile:
    """Build the profile ``name`` for one run (``config``: a scenario's BehaviorConfig)."""
    _load_builtin()
    try:
        factory = _PROFILES[name]
    except KeyError:
        raise KeyError(
            f"unknown behaviour profile {name!r} (available: {', '.join(sorted(_PROFILES))})"
        ) from None
    return factory(config, context)


def _load_builtin() -> None:
    from . import cmetric, speed_ratio  # noqa: F401 - registers the built-in profiles


def rank_descending(scores: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Indices that sort ``scores`` from highest to lowest, ties broken at random by ``rng``
    (the run's seeded generator, so the same seed gives the same order)."""
    scores = np.asarray(scores, dtype=float)
    return np.lexsort((rng.random(len(scores)), -scores))
