"""The request models of a scenario's ``control:`` and ``behavior:`` sections, made from
their settings dataclasses: the same names, defaults and descriptions, the ranges of
``model.ranges`` and the choices of the scenario checks (profiles, bid memories,
indicators), so that the service refuses exactly what a scenario file may not hold."""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Callable
from typing import Annotated, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, create_model

from ..behavior import INDICATORS, BehaviorConfig, available_profiles
from ..behavior.bids import BID_MEMORY_MODES
from ..control import ControlConfig
from ..model.ranges import RANGES
from .descriptions import dataclass_comments
from .ids import Id

STRICT = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, use_attribute_docstrings=True)


def whole(value: object) -> object:
    """A float with no fraction counts as an integer (as JSON Schema has it): 3.0 -> 3."""
    return int(value) if isinstance(value, float) and value.is_integer() else value


#: An integer; ``3.0`` is one too (JSON Schema's ``integer``), ``"3"`` is not.
Int = Annotated[int, BeforeValidator(whole)]

#: An indicator of the behaviour profiles (``behavior.weights`` and ``scales`` keys).
Indicator = Literal[INDICATORS]  # type: ignore[valid-type]

#: section -> text setting -> its allowed values, from where the scenario checks read them.
CHOICES: dict[str, dict[str, Callable[[], tuple[str, ...]]]] = {
    "control": {},
    "behavior": {
        "profile": lambda: tuple(available_profiles()),
        "bid_memory": lambda: BID_MEMORY_MODES,
    },
}


def _settings_model(config_class: type, section: str, doc: str) -> type[BaseModel]:
    """A strict model with the fields, defaults, ranges and choices of a settings
    dataclass (the scenario checks' own)."""
    defaults = config_class()
    hints = typing.get_type_hints(config_class)
    comments = dataclass_comments(config_class)
    fields: dict = {}
    for f in dataclasses.fields(config_class):
        default = getattr(defaults, f.name)
        limits = RANGES[section].get(f.name, {})
        if typing.get_origin(hints[f.name]) is Literal:
            kind: object = hints[f.name]
        elif isinstance(default, bool):
            kind = bool
        elif isinstance(default, int):
            kind = Annotated[int, Field(**limits), BeforeValidator(whole)]
        elif isinstance(default, float):
            kind = Annotated[float, Field(**limits)]
        elif isinstance(default, str) and f.name in CHOICES[section]:
            kind = Literal[CHOICES[section][f.name]()]
        elif isinstance(default, str):
            kind = Id
        elif isinstance(default, dict):
            kind = dict[Indicator, Annotated[float, Field(**limits)]]
        else:  # pragma: no cover - a new kind of setting needs a rule here
            raise TypeError(f"{config_class.__name__}.{f.name}: unsupported setting type")
        fields[f.name] = (kind, Field(default, description=comments.get(f.name)))
    return create_model(
        config_class.__name__.replace("Config", "Settings"),
        __config__=STRICT,
        __doc__=doc,
        **fields,
    )


ControlSettings = _settings_model(
    ControlConfig,
    "control",
    "The scenario's ``control:`` section (same names, units and defaults).",
)
BehaviorSettings = _settings_model(
    BehaviorConfig,
    "behavior",
    "The scenario's ``behavior:`` section (same names, units and defaults).",
)
