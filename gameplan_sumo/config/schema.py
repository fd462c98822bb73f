"""The scenario schema: one frozen dataclass per section, composed into :class:`Scenario`.

A scenario says what to simulate: which network and junctions, the demand, the driver mix,
the strategy, the SUMO options. Each part's settings are defined once, beside the part that
uses them (``ControlConfig`` in ``control``, ``BehaviorConfig`` in ``behavior``, demand and
driver settings in ``drivers``); this module composes them. Reading and checking files:
``gameplan_sumo.config.loading``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal

from ..behavior.settings import BehaviorConfig
from ..control.settings import ControlConfig
from ..drivers.settings import DemandConfig, DriversConfig, IncentiveConfig
from ..model.seeds import SeedPlan
from .units import parse_speed

SCHEMA_VERSION = 1


@dataclass(frozen=True)
class DeadlockConfig:
    """Deadlock detector: >= 2 active vehicles standing >= ``standstill_s`` while nothing crosses."""

    #: Standstill time [s]; ``null`` means 10 s in episode mode and 30 s in flow mode.
    standstill_s: float | None = None
    #: Below this speed a vehicle counts as standing [m/s].
    speed_threshold_m_s: float = 0.1


@dataclass(frozen=True)
class SumoConfig:
    """Extra SUMO options, appended to the ones every study run needs (e.g. ``{"device.ssm.probability": 1}``)."""

    options: dict[str, str | float | int | bool] = field(default_factory=dict)


@dataclass(frozen=True)
class Scenario:
    """One simulation setup. Durations in seconds, speeds in m/s."""

    name: str
    #: Bundled network name (see ``gameplan-sumo networks list``), a path to a ``.net.xml``, or
    #: a ``.sumocfg`` (its network, route and additional files, end and step length).
    network: str
    schema_version: int = SCHEMA_VERSION
    #: Junction ids to observe and control, or ``auto`` (every node with >= 2 incoming edges).
    junctions: Literal["auto"] | list[str] = "auto"
    strategy: str = "sumo"
    #: ``full``: every driver follows the turn order; ``incentive``: envious drivers may break form.
    compliance: Literal["full", "incentive"] = "full"
    #: Let non-conflicting movements go together (false: strictly one vehicle at a time).
    concurrent: bool = True
    seed: int = 1
    #: Demand period [s]; the run stops once all vehicles are done or after ``drain_s`` more.
    duration_s: float = 3600.0
    drain_s: float = 600.0
    step_length_s: float = 0.5
    #: Speed limit on every normal edge: m/s, or a string with a unit (``45mph``); null keeps the network's.
    speed_limit: float | str | None = None
    #: Signalized junctions: ``keep`` their programs (left to SUMO), ``actuated`` (every
    #: signal gets SUMO's actuated program, still left to SUMO), ``remove`` every signal,
    #: ``allway_stop`` (every signal becomes a stop sign), or a list of junction ids to
    #: remove. Removed ones become ``signal_removal_type`` junctions (``allway_stop``: all-way
    #: stops) in a converted copy of the network and, with ``junctions: auto``, are
    #: controlled by a controlled strategy; under ``sumo`` SUMO's own rules apply there.
    signals: Literal["keep", "remove", "actuated", "allway_stop"] | list[str] = "keep"
    signal_removal_type: Literal["priority", "right_before_left", "allway_stop"] = "priority"
    demand: DemandConfig = field(default_factory=DemandConfig)
    drivers: DriversConfig = field(default_factory=DriversConfig)
    deadlock: DeadlockConfig = field(default_factory=DeadlockConfig)
    behavior: BehaviorConfig = field(default_factory=BehaviorConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    incentive: IncentiveConfig = field(default_factory=IncentiveConfig)
    sumo: SumoConfig = field(default_factory=SumoConfig)
    #: Folder the scenario was read from; relative network paths resolve against it.
    base_dir: str | None = None

    @property
    def speed_limit_m_s(self) -> float | None:
        return None if self.speed_limit is None else parse_speed(self.speed_limit)

    @property
    def seeds(self) -> SeedPlan:
        """The run's named random streams."""
        return SeedPlan(self.seed)

    @property
    def deadlock_standstill_s(self) -> float:
        if self.deadlock.standstill_s is not None:
            return self.deadlock.standstill_s
        return 10.0 if self.demand.mode == "episode" else 30.0

    def to_dict(self) -> dict[str, Any]:
        """Plain data, as it would be written in a scenario file."""
        data = dataclasses.asdict(self)
        data.pop("base_dir")
        return data

    def replace(self, **changes: Any) -> Scenario:
        return dataclasses.replace(self, **changes)
