"""Settings of the simulated humans: demand, driver mix, defection model (the scenario's
``demand:``, ``drivers:`` and ``incentive:`` sections)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from ..model.errors import ScenarioError


@dataclass(frozen=True)
class DemandConfig:
    """Traffic demand. ``flow``: Poisson arrivals per approach for ``duration_s``.
    ``episode``: ``episode_vehicles`` vehicles that reach the junction at about the same time.
    ``routes``: the vehicles, trips and flows of the user's own ``route_files`` (routed by
    SUMO's duarouter), each given a driver from the population."""

    mode: Literal["flow", "episode", "routes"] = "flow"
    #: SUMO route / trip / flow files (relative to the scenario's folder), for ``mode: routes``.
    route_files: list[str] = field(default_factory=list)
    #: Arrival rate per approach [veh/h]; a number for every approach, or ``{edge_id: rate}``.
    veh_per_hour: float | dict[str, float] = 300.0
    #: Vehicles per episode (episode mode), spread round-robin over the approaches.
    episode_vehicles: int = 4
    #: Number of episodes in one run (episode mode), each ``episode_interval_s`` apart [s].
    episode_count: int = 1
    episode_interval_s: float = 60.0
    #: Spread of departure times within an episode [s].
    episode_jitter_s: float = 1.0


@dataclass(frozen=True)
class DriversConfig:
    """Simulated driver population (ground truth, never seen by a controller)."""

    #: Probability that a vehicle's driver is aggressive, in [0, 1].
    aggressive_share: float = 0.0
    #: Exact number of aggressive drivers (overrides the share): per episode in episode
    #: mode (the paper's "# aggressive agents"), among all vehicles of the run in flow mode.
    aggressive_count: int | None = None
    #: Per-driver noise between valuation and style: every style parameter is the class's
    #: value at v times (1 + style_noise * N(0, 1)), clipped to its valid range (0: none).
    style_noise: float = 0.1
    #: SUMO's speedDev: each vehicle draws its own speed factor around its style's (0: none).
    speed_dev: float = 0.1
    #: Share of conservative drivers who act aggressive on the approach to a controlled
    #: junction (faster, eager to change lanes) to raise their profile and win the auction.
    strategic_share: float = 0.0
    #: How far before the control zone strategic drivers start acting [m].
    strategic_range_m: float = 150.0
    #: How a driver's junction risk (jmIgnoreFoeProb, jmIgnoreJunctionFoeProb, impatience)
    #: is drawn within its class: ``by-valuation`` (interpolated at its own v, like every
    #: other style parameter) or ``independent`` (at a uniform draw of its own within the
    #: class's range, independent of v).
    junction_risk: Literal["by-valuation", "independent"] = "by-valuation"
    #: Partial deployment: share of vehicles the controller can command (the others are
    #: seen by its sensors but drive by SUMO's rules; their holds count as refused).
    commandable_share: float = 1.0
    #: Matched-compliance baseline, for ``strategy: sumo`` only: class -> share of that
    #: class's drivers who break SUMO's rules (keep their junction risk for the trip); the
    #: others' junction risk is zeroed, as a complier's is under control. null: everybody
    #: keeps it (SUMO's own rules, as measured). See docs: "Matched-compliance baseline".
    sumo_rule_breaking: dict[str, float] | None = None
    #: Speed advice (``control.pacing: advisory``) is followed this long after it is given
    #: [s]: the time to notice a new advised speed and act on it (rounded up to whole
    #: steps). 1 s assumes a driver who glances at an in-car display or a roadside sign
    #: now and then and reacts at about a normal perception-reaction time; 0: at once.
    advice_lag_s: float = 1.0
    #: A driver follows advised speeds at its own share of them: 1 + advice_speed_noise *
    #: N(0, 1), drawn once per driver (clipped at 3 standard deviations). 0.1 assumes
    #: drivers keep an advised speed about as closely as they keep the speed limit
    #: (SUMO's speedDev 0.1); 0: exactly. See ``drivers/advice.py``.
    advice_speed_noise: float = 0.1


#: Names of the defection triggers (``drivers/triggers.py``).
TRIGGERS = ("impatience", "unfairness", "envy-oracle")


@dataclass(frozen=True)
class IncentiveConfig:
    """How the simulated drivers react to a controller: the defection model (``compliance:
    incentive``) and what compliers keep of their risk, see
    ``gameplan_sumo/drivers/triggers.py`` and ``reactions.py``."""

    #: What makes a held driver break form: ``impatience`` (its own valuation and wait),
    #: ``unfairness`` (vehicles it saw arrive after it go before it), or ``envy-oracle`` (a
    #: driver with a lower hidden valuation ranked ahead: an ablation that reads hidden data).
    trigger: str = "impatience"
    #: Rate scale [1/s]: impatience: base * v * wait / wait_scale_s; unfairness:
    #: base * v * (vehicles seen jumping the queue); envy-oracle: base * v * (1 + wait / wait_scale_s).
    #: (v: the driver's own valuation, or what ``hazard_shape`` puts in its place.)
    base_rate_per_s: float = 0.01
    #: Waiting time over which the impatience (and envy-oracle) hazard grows by one base rate [s].
    wait_scale_s: float = 10.0
    #: How a driver who broke form drives: ``own-junction-model`` (ignores the hold, keeps
    #: SUMO's right-of-way checks with its own style's jmIgnore* and impatience, as under
    #: SUMO's own rules) or ``blind`` (speed mode 55: ignores every foe; an ablation).
    hazard: Literal["own-junction-model", "blind"] = "own-junction-model"
    #: How the hazard depends on the driver's own valuation v: ``proportional`` (a factor
    #: v), ``none`` (a factor mean(v) over the run's drivers: the same mean rate, v-free)
    #: or ``class`` (the mean v of the driver's class in the run: v-free within a class).
    hazard_shape: Literal["proportional", "none", "class"] = "proportional"
    #: What a driver who complies with the controller keeps of its junction risk (in both
    #: compliance modes): ``zeroed`` (jmIgnore* and impatience set to 0 on a controlled
    #: approach) or ``kept`` (it may still misjudge a foe once released, as under SUMO's
    #: own rules).
    complier_risk: Literal["zeroed", "kept"] = "zeroed"


def check_driver_settings(strategy: str, drivers: DriversConfig) -> None:
    """Range and consistency checks of the factors above; ScenarioError naming the key."""
    share = drivers.commandable_share
    if not 0.0 <= share <= 1.0:
        raise ScenarioError(f"drivers.commandable_share: must be in [0, 1], got {share}")
    lag, noise = drivers.advice_lag_s, drivers.advice_speed_noise
    if not 0.0 <= lag <= 60.0:
        raise ScenarioError(f"drivers.advice_lag_s: must be in [0, 60], got {lag}")
    if not 0.0 <= noise < 1.0 / 3.0:
        # at 3 standard deviations a driver's share of the advice would reach 0
        raise ScenarioError(f"drivers.advice_speed_noise: must be >= 0 and < 1/3, got {noise}")
    breaking = drivers.sumo_rule_breaking
    if breaking is None:
        return
    if strategy != "sumo":
        raise ScenarioError(
            "drivers.sumo_rule_breaking: only for strategy sumo (the matched-compliance "
            f"baseline); under {strategy!r} held drivers defect by incentive.trigger"
        )
    for name, rate in breaking.items():
        key = f"drivers.sumo_rule_breaking.{name}"
        if name not in DRIVER_CLASSES:
            raise ScenarioError(f"{key}: unknown driver class (known: {', '.join(DRIVER_CLASSES)})")
        if not 0.0 <= rate <= 1.0:
            raise ScenarioError(f"{key}: must be in [0, 1], got {rate}")


#: Names of the driver classes (``drivers/population.py``).
DRIVER_CLASSES = ("conservative", "aggressive")
