"""Range and consistency checks of a scenario, and the names it gives (strategies, profiles)."""

from __future__ import annotations

import re

from ..behavior import INDICATORS, available_profiles
from ..behavior.bids import BID_MEMORY_MODES
from ..control import available_strategies
from ..drivers.settings import TRIGGERS, check_driver_settings
from ..model.errors import ScenarioError
from ..model.ranges import range_problems
from .schema import SCHEMA_VERSION, Scenario
from .suggest import did_you_mean
from .units import parse_speed

#: Upper bounds that keep a typo from becoming a run that never ends.
MAX_SEED = 2**31 - 1
MAX_DURATION_S = 7 * 86400.0
MAX_VEH_PER_HOUR = 20000.0
MAX_EPISODE_VEHICLES = 1000
#: Vehicles one run may plan (expected count; every planned vehicle is held in memory with
#: its driver from the start): 50,000 is about 14 h at 1,000 veh/h on each of 4 approaches.
#: ``validate`` of a run at this bound takes seconds and a few hundred MB.
MAX_PLANNED_VEHICLES = 50_000


#: A scenario's name names its result folders (``results/<name>/...``).
MAX_NAME_LENGTH = 100
_UNSAFE_IN_NAME = re.compile(r"[/\\:*?\"<>|\x00-\x1f\x7f]")


def check_name(name: str) -> None:
    """ScenarioError unless ``name`` is one safe folder name: no path separator or other
    character a file system refuses, not ``.``/``..`` or hidden, at most MAX_NAME_LENGTH."""
    why = ""
    if not name.strip():
        why = "is empty"
    elif _UNSAFE_IN_NAME.search(name):
        bad = _UNSAFE_IN_NAME.search(name).group()  # type: ignore[union-attr]
        why = f"contains {bad!r} (a path or a character file systems refuse)"
    elif name.startswith(".") or name != name.strip():
        why = "starts with a dot or has spaces at its ends"
    elif len(name) > MAX_NAME_LENGTH:
        why = f"is {len(name)} characters long (at most {MAX_NAME_LENGTH})"
    if why:
        raise ScenarioError(
            f"name: {name[:60]!r}{'...' if len(name) > 60 else ''} {why}; the name is one "
            "folder under results/ (letters, digits, - _ . and spaces)"
        )


def check_planned_vehicles(expected: float, key: str, how: str) -> None:
    """ScenarioError naming ``key`` when a run would plan more than MAX_PLANNED_VEHICLES."""
    if expected > MAX_PLANNED_VEHICLES:
        raise ScenarioError(
            f"{key}: {how} plans about {expected:,.0f} vehicles in one run; at most "
            f"{MAX_PLANNED_VEHICLES:,} (lower the demand or duration_s, or split the period "
            "into several runs)"
        )


def check_values(s: Scenario) -> None:
    """Range and consistency checks; each error starts with the dotted key."""

    def need(ok: bool, key: str, msg: str) -> None:
        if not ok:
            raise ScenarioError(f"{key}: {msg}")

    check_name(s.name)
    need(
        s.schema_version == SCHEMA_VERSION,
        "schema_version",
        f"this version of gameplan-sumo reads schema {SCHEMA_VERSION}, got {s.schema_version}",
    )
    need(
        s.strategy in available_strategies(),
        "strategy",
        f"unknown strategy {s.strategy!r}{did_you_mean(s.strategy, available_strategies())} "
        f"(available: {', '.join(available_strategies())})",
    )
    need(bool(s.network.strip()), "network", "must name a bundled network or a .net.xml file")
    need(
        s.junctions == "auto" or len(s.junctions) > 0, "junctions", "give at least one id, or auto"
    )
    need(s.seed >= 0, "seed", f"must be >= 0, got {s.seed}")
    need(s.seed <= MAX_SEED, "seed", f"must be <= {MAX_SEED} (SUMO's seed is a 32-bit int)")
    need(s.duration_s > 0, "duration_s", f"must be > 0, got {s.duration_s}")
    need(s.duration_s <= MAX_DURATION_S, "duration_s", f"must be <= {MAX_DURATION_S:g} s (a week)")
    need(s.drain_s >= 0, "drain_s", f"must be >= 0, got {s.drain_s}")
    need(s.drain_s <= MAX_DURATION_S, "drain_s", f"must be <= {MAX_DURATION_S:g} s (a week)")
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
        need(rate <= MAX_VEH_PER_HOUR, key, f"must be <= {MAX_VEH_PER_HOUR} veh/h per approach")
    need(
        d.episode_vehicles >= 1,
        "demand.episode_vehicles",
        f"must be >= 1, got {d.episode_vehicles}",
    )
    need(
        d.episode_vehicles <= MAX_EPISODE_VEHICLES,
        "demand.episode_vehicles",
        f"must be <= {MAX_EPISODE_VEHICLES}",
    )
    need(d.episode_count >= 1, "demand.episode_count", f"must be >= 1, got {d.episode_count}")
    need(
        d.episode_count * d.episode_interval_s <= MAX_DURATION_S,
        "demand.episode_count",
        f"episodes must fit in a week ({MAX_DURATION_S:g} s)",
    )
    need(d.episode_interval_s > 0, "demand.episode_interval_s", "must be > 0")
    if d.mode == "episode":
        check_planned_vehicles(
            d.episode_count * d.episode_vehicles,
            "demand.episode_count",
            f"{d.episode_count} episodes of {d.episode_vehicles} vehicles",
        )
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
    b = s.behavior
    need(
        b.profile in available_profiles(),
        "behavior.profile",
        f"unknown profile {b.profile!r} (available: {', '.join(available_profiles())})"
        + ("; 'cmetric' is now named 'cmetric+speed'" if b.profile == "cmetric" else ""),
    )
    need(
        b.bid_memory in BID_MEMORY_MODES,
        "behavior.bid_memory",
        f"must be one of {', '.join(BID_MEMORY_MODES)}, got {b.bid_memory!r}",
    )
    for section in ("weights", "scales"):
        for name in getattr(b, section):
            key = f"behavior.{section}.{name}"
            need(name in INDICATORS, key, f"unknown indicator (known: {', '.join(INDICATORS)})")
    c = s.control
    for key, why in range_problems("behavior", b) + range_problems("control", c):
        need(False, key, why)  # the ranges shared with the decision service
    need(b.window_s >= 2 * s.step_length_s, "behavior.window_s", "must cover at least two steps")
    need(
        s.signals != [],
        "signals",
        "give at least one junction id, or keep / remove / actuated / allway_stop",
    )
    need(
        s.signals != "allway_stop" or s.signal_removal_type in ("priority", "allway_stop"),
        "signal_removal_type",
        "signals: allway_stop makes every signal an all-way stop; use signals: remove "
        f"for {s.signal_removal_type} junctions",
    )
    need(
        s.demand.mode != "routes" or bool(s.demand.route_files),
        "demand.route_files",
        "demand.mode: routes needs at least one route file",
    )
    need(
        0 <= c.wallet_min <= c.wallet_max,
        "control.wallet_min",
        "need 0 <= wallet_min <= wallet_max",
    )
    dr = s.drivers
    need(dr.style_noise >= 0, "drivers.style_noise", f"must be >= 0, got {dr.style_noise}")
    need(dr.speed_dev >= 0, "drivers.speed_dev", f"must be >= 0, got {dr.speed_dev}")
    need(0 <= dr.strategic_share <= 1, "drivers.strategic_share", "must be in [0, 1]")
    need(dr.strategic_range_m >= 0, "drivers.strategic_range_m", "must be >= 0")
    check_driver_settings(s.strategy, dr)
    i = s.incentive
    need(
        i.trigger in TRIGGERS,
        "incentive.trigger",
        f"unknown trigger {i.trigger!r} (known: {', '.join(TRIGGERS)})",
    )
    need(i.base_rate_per_s >= 0, "incentive.base_rate_per_s", "must be >= 0")
    need(i.wait_scale_s > 0, "incentive.wait_scale_s", "must be > 0")
    for opt in s.sumo.options:
        need(not opt.startswith("-"), f"sumo.options.{opt}", "write option names without dashes")
