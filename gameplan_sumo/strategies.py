"""Registry of junction strategies, by name.

A strategy is a factory that builds a :class:`~gameplan_sumo.controller.Controller` for a
run, or ``None`` for SUMO's own right of way (no controller). Later issues register the
auction strategies (``gameplan``, ``fifo``, ``economic``, ``random``) here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: name -> factory(junctions, scenario, rng) returning a Controller or None.
_STRATEGIES: dict[str, Callable[..., Any]] = {}


def register_strategy(name: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Decorator: register a controller factory under ``name`` (a duplicate name is an error)."""

    def decorate(factory: Callable[..., Any]) -> Callable[..., Any]:
        if name in _STRATEGIES:
            raise ValueError(f"strategy {name!r} is already registered")
        _STRATEGIES[name] = factory
        return factory

    return decorate


def available_strategies() -> list[str]:
    return sorted(_STRATEGIES)


def strategy_factory(name: str) -> Callable[..., Any]:
    try:
        return _STRATEGIES[name]
    except KeyError:
        raise KeyError(
            f"unknown strategy {name!r} (available: {', '.join(available_strategies())})"
        ) from None


@register_strategy("sumo")
def _native_right_of_way(*_args: Any, **_kwargs: Any) -> None:
    """SUMO's own junction rules (right_before_left, allway_stop, priority, zipper): no controller."""
    return None
