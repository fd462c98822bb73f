"""Scenario files: typed, versioned YAML with errors that name the key (and its line).

A scenario says what to simulate: which network and junctions, the demand, the driver
mix, the strategy, the SUMO options. ``load_scenario`` reads a file, applies
``--set key=value`` overrides and returns a frozen :class:`Scenario`, or raises
:class:`ScenarioError` with a one-line message naming the offending key.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Union

import yaml

from .units import parse_speed

SCHEMA_VERSION = 1


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the key or file at fault."""


@dataclass(frozen=True)
class DemandConfig:
    """Traffic demand. ``flow``: Poisson arrivals per approach for ``duration_s``.
    ``episode``: ``episode_vehicles`` vehicles that reach the junction at about the same time."""

    mode: Literal["flow", "episode"] = "flow"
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


@dataclass(frozen=True)
class DeadlockConfig:
    """Deadlock detector: >= 2 active vehicles standing >= ``standstill_s`` while nothing crosses."""

    #: Standstill time [s]; ``null`` means 10 s in episode mode and 30 s in flow mode.
    standstill_s: float | None = None
    #: Below this speed a vehicle counts as standing [m/s].
    speed_threshold_m_s: float = 0.1
    #: Length of the control zone before the stop line in which lead vehicles are active [m].
    zone_length_m: float = 50.0


@dataclass(frozen=True)
class BehaviorConfig:
    """Behaviour profiles (bids): CMetric from observed trajectories, or a naive yardstick.

    See ``docs/algorithms.md`` section 1 and ``gameplan_sumo/behavior/cmetric.py``.
    """

    #: Registered profile name: ``cmetric`` or ``speed-ratio``.
    profile: str = "cmetric"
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


@dataclass(frozen=True)
class ControlConfig:
    """Junction controller (auction strategies), see ``gameplan_sumo/control.py``."""

    #: Lead vehicles this close to the stop line are active agents [m].
    zone_length_m: float = 50.0
    #: Hold vehicles this far before the end of their incoming lane [m].
    stop_before_end_m: float = 1.0
    #: Release the first waiting agent when nothing moved at a junction for this long [s].
    watchdog_s: float = 20.0
    #: Flowing traffic (ring, main road) that must yield slows to this share of its speed...
    yield_speed_factor: float = 0.5
    #: ...but not below this [m/s].
    min_yield_speed_m_s: float = 5.0
    #: Merging into flowing traffic only when no conflicting vehicle is this close in time [s].
    merge_gap_s: float = 3.0
    #: Economic auction: initial wallets drawn uniformly in [wallet_min, wallet_max] [credits].
    wallet_min: float = 50.0
    wallet_max: float = 150.0
    #: Economic auction: share of its wallet a driver bids.
    bid_share: float = 0.1
    #: Economic auction: system-wallet credits added per second a lead has waited.
    subsidy_per_s: float = 0.5


@dataclass(frozen=True)
class IncentiveConfig:
    """Defection model of the simulated drivers (``compliance: incentive``), see ``humans.py``."""

    #: Rate at which an envious driver with valuation 1 breaks form when it has just stopped [1/s].
    base_rate_per_s: float = 0.05
    #: The rate grows by the base rate for every this-many seconds waited [s].
    wait_scale_s: float = 10.0


@dataclass(frozen=True)
class SumoConfig:
    """Extra SUMO options, appended to the ones every study run needs (e.g. ``{"device.ssm.probability": 1}``)."""

    options: dict[str, str | float | int | bool] = field(default_factory=dict)


@dataclass(frozen=True)
class Scenario:
    """One simulation setup. Durations in seconds, speeds in m/s."""

    name: str
    #: Bundled network name (see ``gameplan-sumo networks list``) or a path to a ``.net.xml``.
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


# ---------------------------------------------------------------------------
# Loading


def load_scenario(path: str | Path, overrides: typing.Sequence[str] = ()) -> Scenario:
    """Read a scenario file, apply ``key=value`` overrides, validate, and return it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file ({exc.strerror})") from None
    return scenario_from_text(text, overrides, source=path)


def scenario_from_text(
    text: str, overrides: typing.Sequence[str] = (), source: Path | None = None
) -> Scenario:
    where = f"{source}: " if source else ""
    try:
        raw = yaml.safe_load(text)
        lines = _key_lines(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" (line {mark.line + 1})" if mark else ""
        raise ScenarioError(f"{where}not valid YAML{at}: {getattr(exc, 'problem', exc)}") from None
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}a scenario must be a mapping of keys to values")
    raw.setdefault("name", source.stem if source else "scenario")
    for item in overrides:
        _apply_override(raw, item)
    if source is not None:
        raw["base_dir"] = str(source.parent.resolve())
    try:
        scenario = _build(Scenario, raw, "")
        _check_values(scenario)
    except ScenarioError as exc:
        key = str(exc).split(":", 1)[0]
        overridden = {item.partition("=")[0].strip() for item in overrides}
        if key in overridden:
            at = " (set by an override)"
        else:
            at = f" (line {lines[key]})" if key in lines else ""
        raise ScenarioError(f"{where}{exc}{at}") from None
    return scenario


def _apply_override(raw: dict, item: str) -> None:
    """Set ``a.b.c=value`` in ``raw``; the value is read as YAML (``0.5``, ``null``, ``[C]``)."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError(f"--set {item!r}: expected key=value")
    try:
        value = yaml.safe_load(text) if text.strip() else ""
    except yaml.YAMLError:
        value = text
    node = raw
    parts = key.split(".")
    for part in parts[:-1]:
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            raise ScenarioError(
                f"{key}: cannot set a field inside {part!r}, which is not a section"
            )
        node = child
    node[parts[-1]] = value


def _key_lines(text: str) -> dict[str, int]:
    """Map dotted keys to their 1-based line in the YAML text."""
    lines: dict[str, int] = {}

    def walk(node: yaml.Node | None, prefix: str) -> None:
        if isinstance(node, yaml.MappingNode):
            for key_node, value_node in node.value:
                key = f"{prefix}.{key_node.value}" if prefix else str(key_node.value)
                lines[key] = key_node.start_mark.line + 1
                walk(value_node, key)

    walk(yaml.compose(text, Loader=yaml.SafeLoader), "")
    return lines


def _build(cls: type, data: Any, prefix: str) -> Any:
    """Build dataclass ``cls`` from a mapping, checking unknown keys and types."""
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{prefix.rstrip('.') or 'scenario'}: expected a section (mapping), got {data!r}"
        )
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(map(str, data)) - set(fields))
    if unknown:
        key = f"{prefix}{unknown[0]}"
        raise ScenarioError(f"{key}: unknown key (known here: {', '.join(sorted(fields))})")
    kwargs = {}
    for name, f in fields.items():
        key = f"{prefix}{name}"
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ScenarioError(f"{key}: required key is missing")
            continue
        kwargs[name] = _convert(data[name], hints[name], key)
    return cls(**kwargs)


def _convert(value: Any, hint: Any, key: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, f"{key}.")
    if origin in (Union, types.UnionType):
        errors = []
        for option in args:
            try:
                return _convert(value, option, key)
            except ScenarioError as exc:
                errors.append(str(exc).split(": ", 1)[-1])
        raise ScenarioError(f"{key}: " + " or ".join(dict.fromkeys(errors)))
    if origin is Literal:
        if value in args:
            return value
        raise ScenarioError(f"{key}: must be one of {', '.join(map(repr, args))}, got {value!r}")
    if hint is type(None):
        if value is None:
            return None
        raise ScenarioError(f"{key}: expected null, got {value!r}")
    if origin is list:
        if not isinstance(value, list):
            raise ScenarioError(f"{key}: expected a list, got {value!r}")
        return [_convert(v, args[0], f"{key}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, dict):
            raise ScenarioError(f"{key}: expected a mapping, got {value!r}")
        return {str(k): _convert(v, args[1], f"{key}.{k}") for k, v in value.items()}
    if hint is bool:
        if isinstance(value, bool):
            return value
        raise ScenarioError(f"{key}: expected true or false, got {value!r}")
    if hint is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ScenarioError(f"{key}: expected an integer, got {value!r}")
    if hint is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        raise ScenarioError(f"{key}: expected a number, got {value!r}")
    if hint is str:
        if isinstance(value, str):
            return value
        raise ScenarioError(f"{key}: expected a string, got {value!r}")
    raise TypeError(f"unsupported schema type {hint!r} for {key}")  # a bug in the schema


def _check_values(s: Scenario) -> None:
    """Range and consistency checks; each error starts with the dotted key."""
    from .strategies import available_strategies  # local: keeps scenario importable alone

    def need(ok: bool, key: str, msg: str) -> None:
        if not ok:
            raise ScenarioError(f"{key}: {msg}")

    need(
        s.schema_version == SCHEMA_VERSION,
        "schema_version",
        f"this version of gameplan-sumo reads schema {SCHEMA_VERSION}, got {s.schema_version}",
    )
    need(
        s.strategy in available_strategies(),
        "strategy",
        f"unknown strategy {s.strategy!r} (available: {', '.join(available_strategies())})",
    )
    need(bool(s.network.strip()), "network", "must name a bundled network or a .net.xml file")
    need(
        s.junctions == "auto" or len(s.junctions) > 0, "junctions", "give at least one id, or auto"
    )
    need(s.seed >= 0, "seed", f"must be >= 0, got {s.seed}")
    need(s.duration_s > 0, "duration_s", f"must be > 0, got {s.duration_s}")
    need(s.drain_s >= 0, "drain_s", f"must be >= 0, got {s.drain_s}")
    need(0 < s.step_length_s <= 1.0, "step_length_s", f"must be in (0, 1] s, got {s.step_length_s}")
    if s.speed_limit is not None:
        try:
            parse_speed(s.speed_limit)
        except ValueError as exc:
            raise ScenarioError(f"speed_limit: {exc}") from None
    d = s.demand
    rates = d.veh_per_hour if isinstance(d.veh_per_hour, dict) else {"": d.veh_per_hour}
    for edge, rate in rates.items():
        key = f"demand.veh_per_hour.{edge}" if edge else "demand.veh_per_hour"
        need(rate >= 0, key, f"flows must be >= 0 veh/h, got {rate}")
    need(
        d.episode_vehicles >= 1,
        "demand.episode_vehicles",
        f"must be >= 1, got {d.episode_vehicles}",
    )
    need(d.episode_count >= 1, "demand.episode_count", f"must be >= 1, got {d.episode_count}")
    need(d.episode_interval_s > 0, "demand.episode_interval_s", "must be > 0")
    need(d.episode_jitter_s >= 0, "demand.episode_jitter_s", "must be >= 0")
    share = s.drivers.aggressive_share
    need(0.0 <= share <= 1.0, "drivers.aggressive_share", f"must be in [0, 1], got {share}")
    count = s.drivers.aggressive_count
    need(count is None or count >= 0, "drivers.aggressive_count", f"must be >= 0, got {count}")
    if count is not None and d.mode == "episode":
        need(
            count <= d.episode_vehicles,
            "drivers.aggressive_count",
            f"{count} aggressive drivers per episode but only {d.episode_vehicles} vehicles in one",
        )
    dl = s.deadlock
    need(dl.standstill_s is None or dl.standstill_s > 0, "deadlock.standstill_s", "must be > 0")
    need(dl.speed_threshold_m_s >= 0, "deadlock.speed_threshold_m_s", "must be >= 0")
    need(dl.zone_length_m > 0, "deadlock.zone_length_m", "must be > 0")
    b = s.behavior
    from .behavior import INDICATORS, available_profiles

    need(
        b.profile in available_profiles(),
        "behavior.profile",
        f"unknown profile {b.profile!r} (available: {', '.join(available_profiles())})",
    )
    need(b.window_s > 0, "behavior.window_s", f"must be > 0, got {b.window_s}")
    need(b.window_s >= 2 * s.step_length_s, "behavior.window_s", "must cover at least two steps")
    need(b.radius_m > 0, "behavior.radius_m", f"must be > 0, got {b.radius_m}")
    need(b.smoothing_s >= 0, "behavior.smoothing_s", f"must be >= 0, got {b.smoothing_s}")
    need(b.closeness_noise_per_s >= 0, "behavior.closeness_noise_per_s", "must be >= 0")
    need(b.overspeed_threshold >= 0, "behavior.overspeed_threshold", "must be >= 0")
    for section in ("weights", "scales"):
        for name, value in getattr(b, section).items():
            key = f"behavior.{section}.{name}"
            need(name in INDICATORS, key, f"unknown indicator (known: {', '.join(INDICATORS)})")
            need(
                value > 0 if section == "scales" else value >= 0,
                key,
                f"must be {'> 0' if section == 'scales' else '>= 0'}, got {value}",
            )
    c = s.control
    need(c.zone_length_m > 0, "control.zone_length_m", f"must be > 0, got {c.zone_length_m}")
    need(c.stop_before_end_m >= 0, "control.stop_before_end_m", "must be >= 0")
    need(c.watchdog_s > 0, "control.watchdog_s", f"must be > 0, got {c.watchdog_s}")
    need(0 < c.yield_speed_factor <= 1, "control.yield_speed_factor", "must be in (0, 1]")
    need(c.min_yield_speed_m_s >= 0, "control.min_yield_speed_m_s", "must be >= 0")
    need(c.merge_gap_s >= 0, "control.merge_gap_s", "must be >= 0")
    need(
        0 <= c.wallet_min <= c.wallet_max,
        "control.wallet_min",
        "need 0 <= wallet_min <= wallet_max",
    )
    need(0 < c.bid_share <= 1, "control.bid_share", "must be in (0, 1]")
    need(c.subsidy_per_s >= 0, "control.subsidy_per_s", "must be >= 0")
    i = s.incentive
    need(i.base_rate_per_s >= 0, "incentive.base_rate_per_s", "must be >= 0")
    need(i.wait_scale_s > 0, "incentive.wait_scale_s", "must be > 0")
    for opt in s.sumo.options:
        need(not opt.startswith("-"), f"sumo.options.{opt}", "write option names without dashes")
