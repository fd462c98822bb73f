"""Sweep files: a base scenario plus axes, expanded to runs (executed by ``gameplan_sumo.study.sweep``).

A sweep file (YAML, ``schema_version: 1``)::

    name: smoke
    base: intersection            # a scenario file (relative to the sweep file) or bundled name
    set: {duration_s: 300}        # overrides for every run
    axes:                         # every combination of these values...
      strategy: [gameplan, fifo]
      drivers.aggressive_share: [0.2, 0.33]
    zip: [[demand.mode, demand.episode_vehicles]]   # ...except zipped axes, which vary together
    exclude: [{strategy: fifo, drivers.aggressive_share: 0.2}]
    seeds: 3                      # seeds 1..3, or a list
    blocks:                       # optional: several grids in one sweep, each adding its own
      - {name: share, axes: {drivers.aggressive_share: [0.2, 0.5]}}   # set/axes/zip/exclude
      - {name: speed, set: {speed_limit: 45mph}}
      - {name: ring, base: roundabout, seeds: 30}   # and its own base scenario and seeds

Each run has a stable key, which names its folder: by default a hash of the fully resolved
scenario (every default, override and the seed) and the package version; the study layer
adds the network file's content (``gameplan_sumo.study.sweep.load_checked_sweep``).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import __version__
from ..model.errors import ScenarioError
from .bundled import resolve_scenario
from .loading import load_scenario
from .schema import Scenario
from .suggest import did_you_mean
from .yaml_strict import load_yaml, read_text_file

#: A run's key from its resolved scenario and block.
KeyFunction = Callable[[Scenario, str], str]

SWEEP_SCHEMA_VERSION = 1
SWEEP_KEYS = {"schema_version", "name", "base", "set", "axes", "zip", "exclude", "seeds", "blocks"}
BLOCK_KEYS = {"name", "base", "set", "axes", "zip", "exclude", "seeds"}


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: the base scenario, its overrides (dotted keys) and a seed."""

    key: str
    base: str
    params: dict[str, Any]
    seed: int
    #: The sweep block the run belongs to ('' for a sweep without blocks).
    block: str = ""

    def overrides(self) -> list[str]:
        return [f"{k}={yaml_text(v)}" for k, v in self.params.items()] + [f"seed={self.seed}"]


def yaml_text(value: Any) -> str:
    """A value as YAML text that reads back as the same value (JSON, but ``.inf``/``.nan``
    for the floats JSON spells ``Infinity``/``NaN``, which YAML reads as strings)."""
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else (".inf" if value > 0 else "-.inf")
    if isinstance(value, dict):
        return (
            "{" + ", ".join(f"{json.dumps(str(k))}: {yaml_text(v)}" for k, v in value.items()) + "}"
        )
    if isinstance(value, list):
        return "[" + ", ".join(yaml_text(v) for v in value) + "]"
    return json.dumps(value, default=str)


def shown(value: Any) -> str:
    """A value as a message shows it: YAML's spelling (``.inf``, ``50km/h``, ``{N2C: 100}``)."""
    return value if isinstance(value, str) else yaml_text(value).replace('"', "")


@dataclass(frozen=True)
class Sweep:
    name: str
    base: str
    runs: list[RunSpec] = field(default_factory=list)
    axes: list[str] = field(default_factory=list)


def run_key(scenario: Scenario, block: str = "", extra: str = "") -> str:
    """Stable id of a run: the resolved scenario (its name aside), the block, the package
    version and ``extra`` (e.g. the network's content digest)."""
    data = scenario.to_dict()
    data.pop("name", None)
    doc = {"scenario": data, "block": block, "version": __version__, "extra": extra}
    text = json.dumps(doc, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def load_sweep(path: str | Path, key_of: KeyFunction = run_key) -> Sweep:
    """Read and expand a sweep file; every expanded scenario is loaded and checked
    (ScenarioError naming the run and key) before anything runs, and repeated axes, values,
    seeds or runs are errors."""
    path = Path(path)
    raw = load_yaml(read_text_file(path, "sweep file"), f"{path}: ")
    where = f"{path}: "
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}a sweep must be a mapping")
    unknown = sorted(set(raw) - SWEEP_KEYS)
    if unknown:
        hint = did_you_mean(unknown[0], SWEEP_KEYS)
        raise ScenarioError(
            f"{where}{unknown[0]}: unknown key{hint} (known: {', '.join(sorted(SWEEP_KEYS))})"
        )
    if raw.get("schema_version") != SWEEP_SCHEMA_VERSION:
        raise ScenarioError(
            f"{where}schema_version: this version reads sweep schema {SWEEP_SCHEMA_VERSION}"
        )
    blocks = raw.get("blocks") or [{}]
    if not isinstance(blocks, list) or not all(isinstance(b, dict) for b in blocks):
        raise ScenarioError(f"{where}blocks: give a list of mappings")
    if "base" not in raw and not all("base" in b for b in blocks):
        raise ScenarioError(f"{where}base: required key is missing (here or in every block)")
    base = _resolve_base(str(raw["base"]), path.parent) if "base" in raw else ""
    seeds = _seeds(raw.get("seeds", 1), f"{where}seeds")
    runs, all_axes = [], []
    for k, block in enumerate(blocks):
        unknown = sorted(set(block) - BLOCK_KEYS)
        if unknown:
            hint = did_you_mean(unknown[0], BLOCK_KEYS)
            raise ScenarioError(f"{where}blocks[{k}].{unknown[0]}: unknown key{hint}")
        name = str(block.get("name", f"block{k}")) if raw.get("blocks") else ""
        block_base = _resolve_base(str(block["base"]), path.parent) if "base" in block else base
        block_seeds = (
            _seeds(block["seeds"], f"{where}blocks[{k}].seeds") if "seeds" in block else seeds
        )
        merged = {
            "set": {
                **_mapping(raw.get("set"), "set", where),
                **_mapping(block.get("set"), "set", where),
            },
            "axes": {
                **_mapping(raw.get("axes"), "axes", where),
                **_mapping(block.get("axes"), "axes", where),
            },
            "zip": [*_list(raw, "zip", where), *_list(block, "zip", where)],
            "exclude": [*_list(raw, "exclude", where), *_list(block, "exclude", where)],
        }
        combos = _grid(merged, where)
        all_axes += [a for a in merged["axes"] if a not in all_axes]
        for combo in combos:
            params = {**merged["set"], **combo}
            for seed in block_seeds:
                spec = RunSpec("", block_base, params, seed, name)
                label = f"run {name + ': ' if name else ''}{describe(combo)} seed {seed}"
                try:
                    scenario = load_scenario(block_base, spec.overrides())
                except ScenarioError as exc:
                    raise ScenarioError(f"{where}{label}: {exc}") from None
                runs.append(
                    (label, RunSpec(key_of(scenario, name), block_base, params, seed, name))
                )
    return Sweep(str(raw.get("name") or path.stem), base, _unique(runs, where), all_axes)


def _unique(runs: list[tuple[str, RunSpec]], where: str) -> list[RunSpec]:
    """The runs, refusing two that are the same run (they would race in one folder)."""
    seen: dict[str, str] = {}
    for label, spec in runs:
        if spec.key in seen:
            raise ScenarioError(f"{where}{label}: the same run as {seen[spec.key]}")
        seen[spec.key] = label
    return [spec for _, spec in runs]


def _seeds(value: Any, where: str) -> list[int]:
    """``n`` (seeds 1..n) or an explicit list of seeds."""
    if isinstance(value, int) and not isinstance(value, bool) and value >= 1:
        return list(range(1, value + 1))
    if isinstance(value, list) and value and all(isinstance(s, int) for s in value):
        repeated = sorted({s for s in value if value.count(s) > 1})
        if repeated:
            raise ScenarioError(f"{where}: seed {repeated[0]} given twice")
        return list(value)
    raise ScenarioError(f"{where}: a count >= 1 or a list of integers")


def _grid(spec: dict[str, Any], where: str) -> list[dict[str, Any]]:
    """The combinations of one grid: axes, zipped groups, minus the excluded ones."""
    axes = spec["axes"]
    for name, values in axes.items():
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"{where}axes.{name}: give a non-empty list of values")
        texts = [json.dumps(v, sort_keys=True) for v in values]
        repeated = [v for v, t in zip(values, texts, strict=True) if texts.count(t) > 1]
        if repeated:
            raise ScenarioError(f"{where}axes.{name}: value {repeated[0]!r} given twice")
    zips = spec["zip"]
    if not all(isinstance(z, list) for z in zips):
        raise ScenarioError(f"{where}zip: give a list of lists of axis names")
    for group in zips:
        for name in group:
            if name not in axes:
                raise ScenarioError(f"{where}zip: {name!r} is not an axis")
        if len({len(axes[n]) for n in group}) > 1:
            raise ScenarioError(f"{where}zip: axes {group} need lists of equal length")
    excludes = spec["exclude"]
    if not all(isinstance(e, dict) for e in excludes):
        raise ScenarioError(f"{where}exclude: give a list of mappings axis: value")
    combos = list(_combinations(axes, zips))
    return [
        c for c in combos if not any(all(c.get(k) == v for k, v in e.items()) for e in excludes)
    ]


def describe(combo: dict[str, Any]) -> str:
    """``key=value, ...`` of a run's parameters (values as YAML spells them)."""
    return ", ".join(f"{k}={shown(v)}" for k, v in combo.items()) or "(base)"


def _list(section: dict, key: str, where: str) -> list:
    value = section.get(key) or []
    if not isinstance(value, list):
        raise ScenarioError(f"{where}{key}: expected a list, got {value!r}")
    return value


def _mapping(value: Any, key: str, where: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(f"{where}{key}: expected a mapping")
    return {str(k): v for k, v in value.items()}


def _resolve_base(base: str, folder: Path) -> str:
    try:
        return str(resolve_scenario(base, relative_to=folder).resolve())
    except ScenarioError:
        raise ScenarioError(f"base: no scenario file or bundled scenario {base!r}") from None


def _combinations(axes: dict[str, list], zips: list[list[str]]) -> Iterable[dict[str, Any]]:
    """Cartesian product over axes, where each zip group counts as one axis."""
    zipped = {n for group in zips for n in group}
    dims: list[list[dict[str, Any]]] = [
        [
            dict(zip(group, values, strict=True))
            for values in zip(*(axes[n] for n in group), strict=True)
        ]
        for group in zips
    ]
    dims += [[{name: v} for v in values] for name, values in axes.items() if name not in zipped]
    for parts in itertools.product(*dims):
        combo: dict[str, Any] = {}
        for part in parts:
            combo.update(part)
        yield {k: combo[k] for k in axes}  # in the order the axes were written
