"""Re-running a committed study's runs at HEAD and saying which differ.

A committed study folder (``docs/results/STUDY``) holds ``sweep.json`` (every run: key,
block, base scenario, overrides, seed), ``runs.parquet`` (one row of figures per run) and a
``README.md`` that records the commit and the command that made it. :func:`verify_study`
re-runs a sample of its finished runs with the code at hand (one at a time, each in a
temporary folder) and compares every figure the committed row has (inputs, identities and
wall time aside).
"""

from __future__ import annotations

import json
import math
import random
import re
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ..config.loading import load_scenario
from ..config.sweep_file import RunSpec
from ..model.errors import ScenarioError
from ..run.files import SWEEP_RUNS, SWEEP_SPEC
from .runs_table import missing
from .sweep import execute_run

#: Columns that are not figures of the simulation: identities, inputs, wall time.
NOT_COMPARED = frozenset(
    {
        "key",
        "block",
        "status",
        "error",
        "seed",
        "wall_s",
        "scenario_digest",
        "gameplan_sumo_version",
        "platform",
        "code_digest",
    }
)
#: Columns recorded in a form that changed without the run changing: compared as normalised.
NORMALISED: dict[str, Callable[[Any], Any]] = {
    "net_file": lambda x: Path(str(x)).name,  # once an absolute path into the build cache
}
#: Relative tolerance of a float figure (what a parquet round trip may change: nothing).
REL_TOL = 1e-9


@dataclass(frozen=True)
class Recorded:
    """What the study's README says made it."""

    commit: str | None
    commands: tuple[str, ...]


@dataclass(frozen=True)
class RunCheck:
    """One re-run: its spec, and each figure that differs (name, committed, now)."""

    spec: RunSpec
    differences: tuple[tuple[str, Any, Any], ...] = ()
    #: The re-run failed (its error); a failure is a difference.
    error: str | None = None
    compared: int = 0
    #: Where the committed run and the re-run ran, when they are not the same ("" if so).
    platforms: str = ""

    @property
    def same(self) -> bool:
        return self.error is None and not self.differences

    def describe(self) -> str:
        label = ", ".join(f"{k}={v}" for k, v in self.spec.params.items()) or "(base)"
        block = f"{self.spec.block}: " if self.spec.block else ""
        head = f"{self.spec.key} {block}{label} seed {self.spec.seed}"
        if self.error:
            return f"DIFFERS {head}: the run failed: {self.error}"
        if self.same:
            return f"same    {head} ({self.compared} figures)"
        shown = "; ".join(f"{k} {a!r} -> {b!r}" for k, a, b in self.differences[:6])
        more = len(self.differences) - 6
        tail = (f" (+{more} more)" if more > 0 else "") + (
            f" [{self.platforms}]" if self.platforms else ""
        )
        return f"DIFFERS {head}: {shown}{tail}"


@dataclass
class StudyToVerify:
    """A committed study folder, read and checked (no run started)."""

    folder: Path
    recorded: Recorded
    specs: list[RunSpec]
    committed: dict[str, dict[str, Any]] = field(repr=False)


def read_recorded(folder: Path) -> Recorded:
    """The commit and the ``gameplan-sumo sweep`` command lines the README records."""
    readme = folder / "README.md"
    if not readme.is_file():
        return Recorded(None, ())
    text = readme.read_text(encoding="utf-8")
    commit = re.search(r"\bcommit ([0-9a-f]{7,40})\b", text)
    commands = tuple(
        m.group(1).strip() for m in re.finditer(r"^\s+((?:\S+=\S+ )*gameplan-sumo .+)$", text, re.M)
    )
    return Recorded(commit.group(1) if commit else None, commands)


def resolve_base(base: str, roots: list[Path]) -> str:
    """A run's base scenario: as recorded if it exists (or a bundled name), else the same
    ``scenarios/...`` path under one of ``roots`` (studies are made in temporary work trees
    of one commit, so the recorded path is often gone)."""
    if Path(base).is_file() or "/" not in base:
        return base
    parts = Path(base).parts
    if "scenarios" in parts:
        tail = Path(*parts[len(parts) - 1 - parts[::-1].index("scenarios") :])
        for root in roots:
            if (root / tail).is_file():
                return str(root / tail)
    raise ScenarioError(f"{base}: base scenario not found (nor under {', '.join(map(str, roots))})")


def load_study(folder: Path, roots: list[Path] | None = None) -> StudyToVerify:
    """Read ``sweep.json`` and ``runs.parquet``; ScenarioError naming the file otherwise.
    Every finished run's base scenario is resolved and loaded (checked) here."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ScenarioError(f"{folder}: no such study folder")
    for name in (SWEEP_SPEC, SWEEP_RUNS):
        if not (folder / name).is_file():
            raise ScenarioError(f"{folder / name}: missing (not a sweep's study folder)")
    try:
        spec = json.loads((folder / SWEEP_SPEC).read_text(encoding="utf-8"))
        runs = spec["runs"]
        table = pd.read_parquet(folder / SWEEP_RUNS)
    except (ValueError, KeyError, TypeError, OSError) as exc:
        raise ScenarioError(f"{folder}: unreadable study ({type(exc).__name__}: {exc})") from None
    if "status" not in table or "key" not in table:
        raise ScenarioError(f"{folder / SWEEP_RUNS}: no key / status columns")
    done = table[table["status"] == "done"]
    committed = {str(r["key"]): r for r in done.to_dict("records")}
    roots = roots or _roots(folder)
    specs = []
    for r in runs:
        if r.get("key") not in committed:
            continue
        base = resolve_base(str(r["base"]), roots)
        specs.append(RunSpec(r["key"], base, dict(r["params"]), int(r["seed"]), r.get("block", "")))
    return StudyToVerify(folder, read_recorded(folder), specs, committed)


def _roots(folder: Path) -> list[Path]:
    """The folders a recorded ``scenarios/...`` path may live under: the current one and
    every ancestor of the study folder."""
    here = [Path.cwd().resolve()]
    return here + [p for p in folder.resolve().parents if p not in here]


def sample(specs: list[RunSpec], n: int | None) -> list[RunSpec]:
    """``n`` runs spread over the study's configurations (block and overrides): fewer than
    there are configurations, the first seed of ``n`` of them drawn at random with a fixed
    seed (the same ones each time; over every block, not only the first, and not every k-th,
    which can keep to one strategy); else the first seed of each in order, then the second,
    ... (all with None)."""
    if n is None or n >= len(specs):
        return list(specs)
    configs: dict[str, list[RunSpec]] = {}
    for s in specs:
        configs.setdefault(json.dumps([s.block, s.params], sort_keys=True, default=str), []).append(
            s
        )
    if n < len(configs):
        firsts = [runs[0] for runs in configs.values()]
        return [firsts[i] for i in sorted(random.Random(0).sample(range(len(firsts)), n))]
    picked: list[RunSpec] = []
    depth = 0
    while len(picked) < n:
        for runs in configs.values():
            if depth < len(runs) and len(picked) < n:
                picked.append(runs[depth])
        depth += 1
    return picked


def compare_rows(committed: dict[str, Any], now: dict[str, Any]) -> tuple[list, int]:
    """(differences as (figure, committed, now), figures compared): every column of the
    committed row that the re-run has too, inputs and identities aside."""
    diffs, compared = [], 0
    for name, old in committed.items():
        if name in NOT_COMPARED or name.startswith("param.") or name not in now:
            continue
        compared += 1
        a, b = old, now[name]
        norm = NORMALISED.get(name)
        if norm is not None and not (missing(a) or missing(b)):
            a, b = norm(a), norm(b)
        if not _equal(a, b):
            diffs.append((name, _plain(a), _plain(b)))
    return diffs, compared


def platforms_apart(committed: dict[str, Any], now: dict[str, Any]) -> str:
    """Where the two runs ran, if not on the same platform ("" if the same): results of a
    large network can differ in their last bits between C libraries and CPUs."""
    a, b = committed.get("platform"), now.get("platform")
    a = "" if missing(a) else str(a)
    if a == (b or ""):
        return ""
    return f"made on {a or 'a platform not recorded'}; re-run on {b or 'a platform not recorded'}"


def _equal(a: Any, b: Any) -> bool:
    if missing(a) or missing(b):
        return missing(a) and missing(b)
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(float(a), float(b), rel_tol=REL_TOL, abs_tol=1e-12)
    return _plain(a) == _plain(b)


def _plain(x: Any) -> Any:
    """numpy scalars as Python ones (for comparison and printing)."""
    return x.item() if hasattr(x, "item") and not isinstance(x, (list, dict, str)) else x


def verify_study(
    study: StudyToVerify,
    specs: list[RunSpec],
    on_check: Callable[[RunCheck], None] | None = None,
) -> list[RunCheck]:
    """Re-run ``specs`` of ``study`` one at a time (temporary folders) and compare."""
    return list(_checks(study, specs, on_check))


def _checks(
    study: StudyToVerify, specs: list[RunSpec], on_check: Callable[[RunCheck], None] | None
) -> Iterator[RunCheck]:
    unloadable = {}
    for spec in specs:  # a run HEAD cannot even load (a key renamed) differs, unrun
        try:
            load_scenario(spec.base, spec.overrides())
        except ScenarioError as exc:
            unloadable[spec.key] = f"not loadable at HEAD: {exc}"
    for spec in specs:
        if spec.key in unloadable:
            row = {"status": "failed", "error": unloadable[spec.key]}
        else:
            with tempfile.TemporaryDirectory(prefix="gameplan-sumo-verify-") as tmp:
                row = execute_run(spec, str(Path(tmp) / spec.key))
        if row.get("status") != "done":
            check = RunCheck(spec, error=str(row.get("error")))
        else:
            diffs, n = compare_rows(study.committed[spec.key], row)
            check = RunCheck(
                spec,
                tuple(diffs),
                compared=n,
                platforms=platforms_apart(study.committed[spec.key], row),
            )
        if on_check is not None:
            on_check(check)
        yield check
