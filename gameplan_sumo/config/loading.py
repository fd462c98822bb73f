"""Reading scenario files: YAML into the typed schema, with errors that name the key and line.

``load_scenario`` reads a file (or a bundled scenario by name), applies ``--set key=value``
overrides and returns a frozen :class:`~gameplan_sumo.config.schema.Scenario`, or raises
:class:`~gameplan_sumo.model.errors.ScenarioError` with one line naming the offending key.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import types
import typing
from pathlib import Path
from typing import Any, Literal, Union

import yaml

from ..model.errors import ScenarioError
from .bundled import resolve_scenario
from .checks import check_values
from .schema import Scenario
from .suggest import did_you_mean
from .sumocfg import is_sumocfg, merged, sumocfg_keys
from .yaml_strict import StrictLoader, load_yaml, load_yaml_value, read_text_file

#: Keys the loader fills in itself; never offered to (or accepted from) a user.
INTERNAL_KEYS = frozenset({"base_dir"})


def load_scenario(scenario: str | Path, overrides: typing.Sequence[str] = ()) -> Scenario:
    """Read a scenario (a file, or the name of a bundled one), apply ``key=value``
    overrides, validate, and return it."""
    path = resolve_scenario(scenario)
    if is_sumocfg(path):  # a SUMO configuration is the scenario "network: <it>"
        return _scenario_from_raw({"network": path.name}, {}, overrides, path)
    text = read_text_file(path, "scenario file")
    return scenario_from_text(text, overrides, source=path)


def scenario_from_text(
    text: str, overrides: typing.Sequence[str] = (), source: Path | None = None
) -> Scenario:
    where = f"{source}: " if source else ""
    parsed, lines = _parsed(text, where)
    raw = copy.deepcopy(parsed)
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}a scenario must be a mapping of keys to values")
    for key in INTERNAL_KEYS & set(raw):
        raise ScenarioError(f"{where}{key}: unknown key (set by the loader, not in a file)")
    raw.setdefault("name", source.stem if source else "scenario")
    return _scenario_from_raw(raw, lines, overrides, source)


def _scenario_from_raw(
    raw: dict, lines: dict[str, int], overrides: typing.Sequence[str], source: Path | None
) -> Scenario:
    """Overrides applied, a ``network: x.sumocfg`` expanded (the scenario's keys win), built
    and checked."""
    where = f"{source}: " if source else ""
    for item in overrides:
        _apply_override(raw, item)
    cfg_keys: set[str] = set()
    if isinstance(raw.get("network"), str) and is_sumocfg(raw["network"]):
        cfg = Path(raw["network"]).expanduser()
        if not cfg.is_absolute() and source is not None:
            cfg = source.parent / cfg
        try:
            keys = sumocfg_keys(cfg)
        except ScenarioError as exc:
            raise ScenarioError(f"{where}{exc}") from None
        if "name" in raw:
            keys.pop("name")
        cfg_keys = set(_dotted(keys))
        raw = merged(keys, {k: v for k, v in raw.items() if k != "network"})
    if source is not None:
        raw["base_dir"] = str(source.parent.resolve())
    try:
        scenario = _build(Scenario, raw, "")
        check_values(scenario)
        _check_run_length(scenario)
    except ScenarioError as exc:
        key = str(exc).split(":", 1)[0]
        overridden = {item.partition("=")[0].strip() for item in overrides}
        if key in overridden:
            at = " (set by an override)"
        elif key in cfg_keys and key not in lines:
            at = " (from the .sumocfg)"
        else:
            at = f" (line {lines[key]})" if key in lines else ""
        raise ScenarioError(f"{where}{exc}{at}") from None
    return scenario


#: SUMO's time resolution is a millisecond; finer steps would also never end.
MIN_STEP_LENGTH_S = 0.001


def _check_run_length(s: Scenario) -> None:
    """Limits that keep a run finite in wall time (beyond check_values' ranges)."""
    if s.step_length_s < MIN_STEP_LENGTH_S:
        raise ScenarioError(
            f"step_length_s: must be >= {MIN_STEP_LENGTH_S} s (SUMO's resolution), got {s.step_length_s}"
        )


def _apply_override(raw: dict, item: str) -> None:
    """Set ``a.b.c=value`` in ``raw``; the value is read as YAML (``0.5``, ``null``, ``[C]``)."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError(f"--set {item!r}: expected key=value")
    value = load_yaml_value(text)
    set_dotted(raw, key, value)


#: Sections whose keys may themselves contain dots (SUMO option names).
OPAQUE_SECTIONS = ("sumo.options",)


def set_dotted(raw: dict, key: str, value: Any) -> None:
    """``raw[a][b][c] = value`` for ``key`` ``a.b.c`` (a SUMO option name after
    ``sumo.options.`` stays one key: ``sumo.options.collision.action``)."""
    node = raw
    parts = key.split(".")
    for section in OPAQUE_SECTIONS:
        if key.startswith(section + "."):
            parts = [*section.split("."), key[len(section) + 1 :]]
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


def _dotted(data: dict, prefix: str = "") -> typing.Iterator[str]:
    """The dotted keys of a nested mapping (``demand.route_files``)."""
    for key, value in data.items():
        yield f"{prefix}{key}"
        if isinstance(value, dict):
            yield from _dotted(value, f"{prefix}{key}.")


@functools.lru_cache(maxsize=32)
def _parsed(text: str, where: str) -> tuple[Any, dict[str, int]]:
    """A scenario text parsed once (a sweep loads one base file thousands of times); the
    caller deep-copies the mapping before changing it."""
    raw = load_yaml(text, where)
    return raw, (_key_lines(text) if isinstance(raw, dict) else {})


def _key_lines(text: str) -> dict[str, int]:
    """Map dotted keys to their 1-based line in the YAML text."""
    lines: dict[str, int] = {}

    def walk(node: yaml.Node | None, prefix: str) -> None:
        if isinstance(node, yaml.MappingNode):
            for key_node, value_node in node.value:
                key = f"{prefix}.{key_node.value}" if prefix else str(key_node.value)
                lines[key] = key_node.start_mark.line + 1
                walk(value_node, key)

    walk(yaml.compose(text, Loader=StrictLoader), "")
    return lines


#: A schema class's field types, read once per class.
_type_hints = functools.lru_cache(maxsize=None)(typing.get_type_hints)


def _build(cls: type, data: Any, prefix: str) -> Any:
    """Build dataclass ``cls`` from a mapping, checking unknown keys and types."""
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{prefix.rstrip('.') or 'scenario'}: expected a section (mapping), got {data!r}"
        )
    hints = _type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(map(str, data)) - set(fields))
    if unknown:
        key = f"{prefix}{unknown[0]}"
        known = sorted(set(fields) - INTERNAL_KEYS)
        hint = did_you_mean(unknown[0], known)
        raise ScenarioError(f"{key}: unknown key{hint} (known here: {', '.join(known)})")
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
        # a value of exactly one of the types stays that type (2 stays an int, not 2.0)
        exact = [a for a in args if a in (bool, int, float, str) and type(value) is a]
        errors = []
        for option in [*exact, *(a for a in args if a not in exact)]:
            try:
                return _convert(value, option, key)
            except ScenarioError as exc:
                errors.append(str(exc).split(": ", 1)[-1])
        raise ScenarioError(f"{key}: " + " or ".join(dict.fromkeys(errors)))
    if origin is Literal:
        if isinstance(value, bool) and ("off" if not value else "on") in args:
            return "off" if not value else "on"  # YAML 1.1 reads off / on as booleans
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
            if not math.isfinite(value):
                raise ScenarioError(f"{key}: must be a finite number, got {value!r}")
            return float(value)
        raise ScenarioError(f"{key}: expected a number, got {value!r}")
    if hint is str:
        if isinstance(value, str):
            return value
        raise ScenarioError(f"{key}: expected a string, got {value!r}")
    raise TypeError(f"unsupported schema type {hint!r} for {key}")  # a bug in the schema
