"""The ranges of the numeric settings of a scenario's ``control:`` and ``behavior:``
sections, stated once: the scenario checks (``checks.py``) and the decision service's
request schema (``service/schema.py``) both read them. Bounds use pydantic's names
(``gt``, ``ge``, ``lt``, ``le``); the upper bounds keep a typo from a run that never ends."""

from __future__ import annotations

Bounds = dict[str, float]

#: section -> setting -> bounds; ``weights``/``scales``: the bounds of each indicator's value.
RANGES: dict[str, dict[str, Bounds]] = {
    "control": {
        "pacing_lookahead_m": {"gt": 0, "le": 2000},
        "pacing_margin_s": {"ge": 0, "le": 60},
        "pacing_decel_m_s2": {"gt": 0, "le": 10},
        "pacing_min_speed_m_s": {"ge": 0, "le": 50},
        "zone_length_m": {"gt": 0, "le": 1000},
        "stop_before_end_m": {"ge": 0, "le": 100},
        "watchdog_s": {"gt": 0, "le": 3600},
        "clearance_margin_s": {"ge": 0, "le": 60},
        "yield_speed_factor": {"gt": 0, "le": 1},
        "min_yield_speed_m_s": {"ge": 0, "le": 100},
        "merge_gap_s": {"ge": 0, "le": 60},
        "exit_room_m": {"ge": 0, "le": 1000},
        "exit_slow_m_s": {"ge": 0, "le": 100},
        "gridlock_room_m": {"ge": 0, "le": 1000},
        "gridlock_clear_s": {"ge": 0, "le": 3600},
        "cycle_reserve_veh": {"ge": 0, "le": 1000},
        "wallet_min": {"ge": 0, "le": 1e9},
        "wallet_max": {"ge": 0, "le": 1e9},
        "bid_share": {"gt": 0, "le": 1},
        "subsidy_per_s": {"ge": 0, "le": 1e6},
    },
    "behavior": {
        "window_s": {"gt": 0, "le": 60},
        "radius_m": {"gt": 0, "le": 1000},
        "smoothing_s": {"ge": 0, "le": 60},
        "closeness_noise_per_s": {"ge": 0, "le": 100},
        "overspeed_threshold": {"ge": 0, "le": 100},
        "weights": {"ge": 0, "le": 1e6},
        "scales": {"gt": 0, "le": 1e6},
    },
}
_OPS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}


def out_of_range(value: float, bounds: Bounds) -> str | None:
    """Why ``value`` is outside ``bounds`` (``must be > 0 and <= 1000, got -1``), or None."""
    ok = {
        "gt": lambda b: value > b,
        "ge": lambda b: value >= b,
        "lt": lambda b: value < b,
        "le": lambda b: value <= b,
    }
    for name, bound in bounds.items():
        if not ok[name](bound):
            shown = " and ".join(f"{_OPS[n]} {b:g}" for n, b in bounds.items())
            return f"must be {shown}, got {value}"
    return None


def range_problems(section: str, settings: object) -> list[tuple[str, str]]:
    """(dotted key, why) for every setting of ``settings`` (a ``control:`` or ``behavior:``
    section) outside its range."""
    out = []
    for name, bounds in RANGES[section].items():
        value = getattr(settings, name)
        values = value.items() if isinstance(value, dict) else [(None, value)]
        for key, v in values:
            why = out_of_range(v, bounds)
            if why is not None:
                out.append((f"{section}.{name}" + (f".{key}" if key else ""), why))
    return out
