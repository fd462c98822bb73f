"""The driver population: hidden valuations and the driving styles that follow from them.

Each driver gets a private valuation (impatience) ``v`` in [0, 1] and a class. The class
fixes a valuation range; within it, every SUMO car-following and junction parameter is
interpolated linearly in ``v``, so styles are continuous within a class and more
impatient drivers drive harder. The aggressive class is centred on the type measured in
``docs/experiment-design.md`` to make SUMO's own right of way collide; the conservative
class never ignores foes. This is ground truth: it goes into each vehicle's own vType and
the results table, never into a :class:`~gameplan_sumo.observation.Snapshot`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class DriverClass:
    """A class of drivers: a valuation range and SUMO vType parameters at both ends of it."""

    name: str
    valuation_range: tuple[float, float]
    #: vType attribute -> (value at the low valuation, value at the high valuation).
    params: dict[str, tuple[float, float]]
    color: str

    def vtype_params(self, valuation: float) -> dict[str, float]:
        lo, hi = self.valuation_range
        w = 0.0 if hi == lo else (valuation - lo) / (hi - lo)
        return {k: round(a + w * (b - a), 4) for k, (a, b) in self.params.items()}


CONSERVATIVE = DriverClass(
    name="conservative",
    valuation_range=(0.0, 0.4),
    params={
        "speedFactor": (0.85, 0.95),
        "accel": (2.4, 2.8),  # [m/s2]
        "decel": (4.5, 4.5),  # [m/s2]
        "tau": (1.6, 1.4),  # [s] desired time headway
        "sigma": (0.5, 0.5),
        "impatience": (0.0, 0.0),
        "lcAssertive": (1.0, 1.0),
        "lcSpeedGain": (0.5, 1.0),  # eagerness to change lanes for speed
        "lcKeepRight": (1.0, 1.0),
    },
    color="0,90,255",
)

AGGRESSIVE = DriverClass(
    name="aggressive",
    valuation_range=(0.6, 1.0),
    params={
        "speedFactor": (1.1, 1.3),
        "accel": (3.0, 4.0),  # [m/s2]
        "decel": (5.5, 6.5),  # [m/s2]
        "tau": (0.7, 0.5),  # [s]
        "sigma": (0.6, 0.6),
        "impatience": (1.0, 1.0),
        "lcAssertive": (4.0, 6.0),
        "lcSpeedGain": (4.0, 8.0),
        "lcKeepRight": (0.2, 0.0),
        "lcCooperative": (0.5, 0.2),
        "jmIgnoreFoeProb": (0.4, 0.6),
        "jmIgnoreFoeSpeed": (10.0, 10.0),  # [m/s]
        "jmIgnoreJunctionFoeProb": (0.2, 0.4),
    },
    color="230,30,30",
)


#: Valid range of every style parameter (noise is clipped into it).
PARAM_BOUNDS: dict[str, tuple[float, float]] = {
    "speedFactor": (0.5, 2.0),
    "accel": (0.5, 6.0),  # [m/s2]
    "decel": (1.0, 9.0),  # [m/s2]
    "tau": (0.2, 3.0),  # [s]
    "sigma": (0.0, 1.0),
    "impatience": (0.0, 1.0),
    "lcAssertive": (0.0, 20.0),
    "lcSpeedGain": (0.0, 20.0),
    "lcKeepRight": (0.0, 20.0),
    "lcCooperative": (0.0, 1.0),
    "jmIgnoreFoeProb": (0.0, 1.0),
    "jmIgnoreFoeSpeed": (0.0, 50.0),  # [m/s]
    "jmIgnoreJunctionFoeProb": (0.0, 1.0),
}


@dataclass(frozen=True)
class Driver:
    driver_class: str
    valuation: float
    vtype_params: dict[str, float] = field(repr=False)
    color: str = field(repr=False, default="")
    #: Acts aggressive on the approach to a controlled junction to win its auction.
    strategic: bool = False
    #: The controller can command its vehicle (``drivers.commandable_share``); if not, it
    #: drives by SUMO's rules and keeps its junction risk, seen but never commanded.
    commandable: bool = True
    #: Matched-compliance baseline only (``drivers.sumo_rule_breaking``): it breaks SUMO's
    #: rules (keeps its junction risk); None: no such baseline in this run.
    breaks_sumo_rules: bool | None = None

    @property
    def aggressive(self) -> bool:
        return self.driver_class == AGGRESSIVE.name


def _noisy(params: dict[str, float], noise: np.ndarray) -> dict[str, float]:
    """Each parameter times (1 + noise), clipped to its valid range."""
    out = {}
    for (name, value), e in zip(params.items(), noise, strict=False):
        lo, hi = PARAM_BOUNDS[name]
        # min/max: np.clip's result for a scalar, without its call overhead (~5 us each)
        out[name] = round(min(max(float(value * (1.0 + e)), lo), hi), 4)
    return out


def draw_drivers(
    n: int,
    rng: np.random.Generator,
    aggressive_share: float = 0.0,
    aggressive_count: int | None = None,
) -> list[Driver]:
    """Draw ``n`` drivers: each aggressive with probability ``aggressive_share``, or exactly
    ``aggressive_count`` of them aggressive (chosen at random) when that is given. Styles
    are the class's at each driver's valuation (see :func:`individualise` for the noise)."""
    if aggressive_count is not None:
        if aggressive_count > n:
            raise ValueError(f"{aggressive_count} aggressive drivers requested among {n} vehicles")
        is_aggr = np.zeros(n, dtype=bool)
        is_aggr[rng.choice(n, size=aggressive_count, replace=False)] = True
    else:
        is_aggr = rng.random(n) < aggressive_share
    u = rng.random(n)
    # per class, as arrays: the same numpy arithmetic as DriverClass.vtype_params on each
    # driver's valuation (np.round of arrays and of scalars agree), ~10x faster
    made = {}
    for cls, members in ((AGGRESSIVE, is_aggr), (CONSERVATIVE, ~is_aggr)):
        lo, hi = cls.valuation_range
        v = np.round(lo + u[members] * (hi - lo), 6)
        w = np.zeros_like(v) if hi == lo else (v - lo) / (hi - lo)
        params = {k: np.round(a + w * (b - a), 4) for k, (a, b) in cls.params.items()}
        styles = [dict(zip(params, row, strict=True)) for row in zip(*params.values(), strict=True)]
        made[cls.name] = zip(v, styles, strict=True)
    drivers = []
    for aggr in is_aggr:
        cls = AGGRESSIVE if aggr else CONSERVATIVE
        v, style = next(made[cls.name])
        drivers.append(Driver(cls.name, v, style, cls.color))
    return drivers


def individualise(
    drivers: list[Driver],
    rng: np.random.Generator,
    style_noise: float = 0.0,
    strategic_share: float = 0.0,
) -> list[Driver]:
    """Give each driver its own style around its class's (relative noise ``style_noise`` per
    parameter) and make a share ``strategic_share`` of the conservative ones strategic.
    Uses its own random stream, so classes and valuations stay those of :func:`draw_drivers`."""
    n = len(drivers)
    width = max(len(CONSERVATIVE.params), len(AGGRESSIVE.params))
    noise = style_noise * rng.standard_normal((n, width))
    strategic = rng.random(n) < strategic_share
    return [
        dataclasses.replace(
            d,
            vtype_params=_noisy(d.vtype_params, noise[k]) if style_noise > 0 else d.vtype_params,
            strategic=bool(strategic[k]) and not d.aggressive,
        )
        for k, d in enumerate(drivers)
    ]


#: The style parameters that make up a driver's junction risk (what a complier gives up:
#: ``model.commands.SetJunctionRisk``).
JUNCTION_RISK_PARAMS = ("jmIgnoreFoeProb", "jmIgnoreJunctionFoeProb", "impatience")
CLASSES = {c.name: c for c in (CONSERVATIVE, AGGRESSIVE)}


def redraw_junction_risk(drivers: list[Driver], rng: np.random.Generator) -> list[Driver]:
    """``drivers.junction_risk: independent``: each driver's junction risk is its class's at
    a uniform draw of its own within the class's valuation range, not at its v (one draw
    per driver from ``rng``; classes, valuations and every other parameter unchanged)."""
    u = rng.random(len(drivers))
    out = []
    for d, ui in zip(drivers, u, strict=True):
        cls = CLASSES[d.driver_class]
        lo, hi = cls.valuation_range
        at = cls.vtype_params(lo + float(ui) * (hi - lo))
        risk = {k: at[k] for k in JUNCTION_RISK_PARAMS if k in at}
        out.append(dataclasses.replace(d, vtype_params={**d.vtype_params, **risk}))
    return out


def deploy(drivers: list[Driver], rng: np.random.Generator, share: float) -> list[Driver]:
    """Partial deployment: each driver's vehicle commandable with probability ``share``."""
    commandable = rng.random(len(drivers)) < share
    return [
        dataclasses.replace(d, commandable=bool(c))
        for d, c in zip(drivers, commandable, strict=True)
    ]


def match_rule_breaking(
    drivers: list[Driver], rng: np.random.Generator, rates: dict[str, float]
) -> list[Driver]:
    """Matched-compliance baseline under SUMO's rules: a driver of class c breaks the rules
    with probability ``rates[c]`` (0 for a class not named) and keeps its junction risk;
    every other driver's junction risk is zeroed, as a complier's is under control."""
    u = rng.random(len(drivers))
    out = []
    for d, ui in zip(drivers, u, strict=True):
        breaks = bool(ui < rates.get(d.driver_class, 0.0))
        params = d.vtype_params
        if not breaks:
            params = {k: 0.0 if k in JUNCTION_RISK_PARAMS else x for k, x in params.items()}
        out.append(dataclasses.replace(d, vtype_params=params, breaks_sumo_rules=breaks))
    return out
