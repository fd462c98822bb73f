"""Settings of the behaviour profiles (the scenario's ``behavior:`` section)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class BehaviorConfig:
    """Behaviour profiles (bids): CMetric from observed trajectories, or a naive yardstick.

    See ``docs/algorithms.md`` section 1 and ``gameplan_sumo/behavior/cmetric.py``.
    """

    #: Registered profile name (``gameplan-sumo show`` lists them; ``cmetric+speed``,
    #: ``cmetric-graph`` the paper's graph-only CMetric, and the yardsticks ``speed-ratio``,
    #: ``max-speed-ratio``).
    profile: str = "cmetric+speed"
    #: Which zeta a bid uses: ``current``, ``zone-entry`` (frozen when the vehicle first came
    #: within the control zone) or ``trajectory-max`` (see ``behavior/bids.py``).
    bid_memory: str = "zone-entry"
    #: Rolling observation window [s] (the paper's 5 s observation period).
    window_s: float = 5.0
    #: Traffic-graph radius mu: vehicles closer than this are neighbours [m].
    radius_m: float = 10.0
    #: Savitzky-Golay smoothing of the centrality curves [s] (0 = none).
    smoothing_s: float = 2.0
    #: Changes of closeness below this rate are noise for the weaving count [1/s].
    closeness_noise_per_s: float = 0.02
    #: Overspeeding counts how far speed / limit exceeds this ratio (calibrated, see cmetric.py).
    overspeed_threshold: float = 0.9
    #: Weight of an indicator in zeta, overriding the documented defaults
    #: (``gameplan_sumo.behavior.cmetric.DEFAULT_WEIGHTS``).
    weights: dict[str, float] = field(default_factory=dict)
    #: Scale of an indicator (its value that counts as 1), overriding the calibrated
    #: defaults (``DEFAULT_SCALES``, from ``tools/calibrate_cmetric.py``).
    scales: dict[str, float] = field(default_factory=dict)
