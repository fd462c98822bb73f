"""Behaviour profiles: per-vehicle aggressiveness scores zeta from observed trajectories.

A profile is fed one :class:`~gameplan_sumo.model.snapshot.Snapshot` per step and returns
:class:`ProfileScores` aligned with the snapshot. It sees only what sensors see; the
snapshot type has no field for a vehicle's type or valuation. Profiles are registered
by name (``cmetric``, ``cmetric-graph``, ``speed-ratio``) and chosen with the scenario key
``behavior.profile``. Importing this package registers the built-in ones.
"""

from . import cmetric, speed_ratio
from .base import (
    INDICATORS,
    BehaviorProfile,
    ProfileContext,
    ProfileScores,
    available_profiles,
    context_for,
    make_profile,
    rank_descending,
    register_profile,
)
from .settings import BehaviorConfig

__all__ = [
    "INDICATORS",
    "BehaviorConfig",
    "BehaviorProfile",
    "ProfileContext",
    "ProfileScores",
    "available_profiles",
    "cmetric",
    "context_for",
    "make_profile",
    "rank_descending",
    "register_profile",
    "speed_ratio",
]
