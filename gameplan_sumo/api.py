"""The Python API for notebooks and scripts: ``run``, ``compare``, ``sweep``.

>>> import gameplan_sumo as gs
>>> r = gs.run("intersection", strategy="gameplan", seed=1, duration_s=600)
>>> r.summary.collisions, r.vehicles["time_loss_s"].mean(), r.folder

Overrides are keyword arguments: plain fields (``duration_s=600``), dotted keys
(``**{"demand.veh_per_hour": 600}``) or nested dicts (``demand={"veh_per_hour": 600}``).
Bad input raises :class:`~gameplan_sumo.model.errors.ScenarioError` (a ``ValueError``)
naming the key, before anything is written.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import pandas as pd

from .config.loading import load_scenario
from .config.schema import Scenario
from .model.errors import ScenarioError
from .run import RunSummary, prepare_run
from .run import run as run_prepared
from .run.files import AUCTIONS, CONFLICTS, SUMMARY, VEHICLES
from .run.identity import default_run_folder, scenario_digest
from .study.compare import Comparison, compare_sweep, default_compare_folder, run_compare
from .study.defaults import DEFAULT_SEEDS, DEFAULT_STRATEGIES
from .study.pool import ExecutorFactory, local_executor
from .study.sweep import load_checked_sweep, run_sweep

__all__ = ["RunResult", "compare", "run", "sweep"]


@dataclass(frozen=True)
class RunResult:
    """One finished run: its typed summary and its folder's tables (read when first used)."""

    folder: Path
    #: The typed summary (``summary.collisions``, ``summary.trips.mean_time_loss_s``, ...).
    summary: RunSummary

    @cached_property
    def summary_row(self) -> pd.DataFrame:
        """``summary.json`` as a one-row DataFrame (the columns of a sweep's runs.parquet)."""
        flat = {k: v for k, v in self.summary.to_dict().items() if not isinstance(v, (dict, list))}
        return pd.DataFrame([flat])

    @cached_property
    def vehicles(self) -> pd.DataFrame:
        """One row per vehicle: ground truth, route, trip figures, collisions."""
        return pd.read_parquet(self.folder / VEHICLES)

    @cached_property
    def auctions(self) -> pd.DataFrame:
        """One row per auction (empty for ``sumo``, which holds none)."""
        path = self.folder / AUCTIONS
        return pd.read_parquet(path) if path.is_file() else pd.DataFrame()

    @cached_property
    def conflicts(self) -> pd.DataFrame:
        """One row per conflicting vehicle pair from SUMO's SSM device (min TTC, PET [s])."""
        path = self.folder / CONFLICTS
        return pd.read_parquet(path) if path.is_file() else pd.DataFrame()


def overrides_from(fields: Mapping[str, Any]) -> list[str]:
    """Keyword overrides as ``key=value`` strings (nested dicts become dotted keys)."""
    out: list[str] = []

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, Mapping) and not prefix.endswith("sumo.options") and value:
            for k, v in value.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        elif isinstance(value, Mapping):  # sumo.options: option names keep their dots
            for k, v in value.items():
                out.append(f"{prefix}.{k}={json.dumps(v)}")
        else:
            out.append(f"{prefix}={json.dumps(value, default=str)}")

    for key, value in fields.items():
        walk(key, value)
    return out


def scenario(name_or_path: str | Path, **overrides: Any) -> Scenario:
    """The scenario (file or bundled name) with overrides applied and every default filled in."""
    return load_scenario(name_or_path, overrides_from(overrides))


def run(
    scenario_arg: str | Path,
    *,
    out: str | Path | None = None,
    force: bool = False,
    fcd: bool = False,
    ssm: bool = True,
    allow_option_override: bool = False,
    backend: str = "libsumo",
    **overrides: Any,
) -> RunResult:
    """Simulate a scenario once and return its result.

    ``out`` defaults to ``results/<scenario>/<strategy>-seed<seed>-<hash>`` as on the command
    line. A folder that already holds a finished run of exactly these inputs (same digest)
    is read, not simulated again, unless ``force``; one holding another run raises
    ScenarioError unless ``force``. ``strategy=`` and ``seed=`` are overrides like any other.
    """
    scn = load_scenario(scenario_arg, overrides_from(overrides))
    prep = prepare_run(scn, ssm=ssm, fcd=fcd, allow_option_override=allow_option_override)
    folder = Path(out) if out is not None else default_run_folder(scn, prep.net_path)
    done = folder / SUMMARY
    if done.is_file() and not force:
        recorded = json.loads(done.read_text(encoding="utf-8")).get("scenario_digest")
        if recorded != scenario_digest(scn, prep.net_path):
            raise ScenarioError(
                f"{folder}: holds a finished run of other inputs (force=True overwrites it)"
            )
        return RunResult(folder, _read_summary(folder))
    summary = run_prepared(prep, folder, backend=backend)
    return RunResult(folder, summary)


def _read_summary(folder: Path) -> RunSummary:
    """A RunSummary back from ``summary.json`` (its sections rebuilt from the flat keys)."""
    import dataclasses
    import typing

    from .control.deadlock import DeadlockEvent
    from .run import summary as sections

    flat = json.loads((folder / SUMMARY).read_text(encoding="utf-8"))
    hints = typing.get_type_hints(RunSummary, vars(sections))
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(RunSummary):
        hint = typing.get_args(hints[f.name]) or (hints[f.name],)
        section = next((h for h in hint if dataclasses.is_dataclass(h)), None)
        if f.name == "deadlock_events":
            kwargs[f.name] = tuple(
                DeadlockEvent(
                    **{
                        **e,
                        "vehicles": tuple(e["vehicles"]),
                        "waits_for": tuple(e.get("waits_for", ())),
                    }
                )
                for e in flat[f.name]
            )
        elif section is not None:
            names = [g.name for g in dataclasses.fields(section)]
            present = all(n in flat for n in names)
            kwargs[f.name] = section(**{n: flat[n] for n in names}) if present else None
        elif f.name in flat:
            kwargs[f.name] = flat[f.name]
    return RunSummary(**kwargs)


def compare(
    scenario_arg: str | Path,
    strategies: Sequence[str] = DEFAULT_STRATEGIES,
    seeds: int = DEFAULT_SEEDS,
    *,
    baseline: str | None = None,
    out: str | Path | None = None,
    workers: int | None = None,
    resume: bool = True,
    **overrides: Any,
) -> Comparison:
    """Every strategy on seeds 1..``seeds`` of one scenario, side by side.

    Returns a Comparison: ``.table`` (numeric: strategy, metric, mean, ci_low, ci_high, n,
    interval, mean_difference, p_value, p_adjusted), ``.markdown``, ``.runs`` (one row per
    run), ``.files`` (compare.md/csv/png in ``out``), ``.warnings``. Runs already finished
    in ``out`` are kept (``resume``)."""
    sweep_spec = compare_sweep(scenario_arg, list(strategies), seeds, overrides_from(overrides))
    name = load_scenario(scenario_arg).name
    folder = Path(out) if out else default_compare_folder(sweep_spec, name)
    return run_compare(sweep_spec, folder, _pool(workers), baseline=baseline, resume=resume)


def sweep(
    sweep_file: str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    resume: bool = False,
    executor: ExecutorFactory | None = None,
) -> pd.DataFrame:
    """Run a sweep file (every combination checked first) into ``out``; returns runs.parquet's
    table (one row per run: status, parameters, seed, every summary figure)."""
    spec = load_checked_sweep(sweep_file)
    return run_sweep(spec, Path(out), executor or _pool(workers), resume=resume)


def _pool(workers: int | None) -> ExecutorFactory:
    return local_executor(workers or os.cpu_count() or 1)
