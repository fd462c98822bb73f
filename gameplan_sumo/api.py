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
from concurrent.futures import Executor
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import pandas as pd

from .config.loading import load_scenario
from .config.schema import Scenario
from .config.sweep_file import yaml_text
from .model.errors import ScenarioError
from .run import RunSummary, prepare_run
from .run import run as run_prepared
from .run.files import AUCTIONS, CONFLICTS, SUMMARY, VEHICLES
from .run.identity import default_run_folder, scenario_digest
from .study.compare import Comparison, compare_sweep, default_compare_folder, run_compare
from .study.defaults import DEFAULT_SEEDS, DEFAULT_STRATEGIES
from .study.pool import ExecutorFactory, local_executor
from .study.sweep import load_checked_sweep, run_sweep

__all__ = ["RunResult", "RunsFailed", "compare", "run", "sweep"]


@dataclass(frozen=True)
class RunResult:
    """One finished run: its typed summary and its folder's tables (read when first used)."""

    folder: Path
    #: The typed summary (``summary.collisions``, ``summary.trips.mean_time_loss_s``, ...).
    summary: RunSummary

    def _repr_markdown_(self) -> str:
        """In a notebook: the run's main figures as a small table."""
        return _figures_markdown(self)

    def _repr_html_(self) -> str:
        import html

        rows = "".join(
            f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>"
            for k, v in _figures(self)
        )
        return f"<table><caption>{html.escape(str(self.folder))}</caption>{rows}</table>"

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


#: The figures a RunResult shows in a notebook.
SHOWN = (
    "scenario",
    "strategy",
    "seed",
    "vehicles_planned",
    "vehicles_arrived",
    "collisions",
    "deadlocks",
    "mean_time_loss_s",
    "throughput_veh_h",
)


def _figures(result: RunResult) -> list[tuple[str, str]]:
    flat = result.summary.to_dict()
    return [
        (k, f"{flat[k]:.4g}" if isinstance(flat[k], float) else str(flat[k]))
        for k in SHOWN
        if flat.get(k) is not None
    ]


def _figures_markdown(result: RunResult) -> str:
    lines = [f"Run `{result.folder}`", "", "| figure | value |", "|---|---|"]
    return "\n".join(lines + [f"| {k} | {v} |" for k, v in _figures(result)]) + "\n"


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
            out.append(f"{prefix}={yaml_text(value)}")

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


class RunsFailed(RuntimeError):
    """Some runs of a ``compare`` or ``sweep`` failed (``allow_failed=False``, the default).
    ``.result``: the Comparison or the runs table all the same; ``.failed``: their rows."""

    def __init__(self, message: str, result: Any, failed: pd.DataFrame) -> None:
        super().__init__(message)
        self.result, self.failed = result, failed


def compare(
    scenario_arg: str | Path,
    strategies: Sequence[str] = DEFAULT_STRATEGIES,
    seeds: int = DEFAULT_SEEDS,
    *,
    baseline: str | None = None,
    out: str | Path | None = None,
    workers: int | None = None,
    resume: bool = True,
    allow_failed: bool = False,
    **overrides: Any,
) -> Comparison:
    """Every strategy on seeds 1..``seeds`` of one scenario, side by side.

    Returns a Comparison: ``.table`` (numeric: strategy, metric, mean, ci_low, ci_high, n,
    interval, mean_difference, p_value, p_adjusted), ``.markdown``, ``.runs`` (one row per
    run), ``.files`` (compare.md/csv/png in ``out``), ``.warnings``. Runs already finished
    in ``out`` are kept (``resume``). ``baseline``: the strategy the others are compared
    against [the first]. A failed run raises RunsFailed unless ``allow_failed``.

    Runs go to worker processes (``workers``, default: one per core), which import the
    calling script again: in a script, call this under ``if __name__ == "__main__":``."""
    _refuse_in_worker()
    sweep_spec = compare_sweep(scenario_arg, list(strategies), seeds, overrides_from(overrides))
    name = load_scenario(scenario_arg).name
    folder = Path(out) if out else default_compare_folder(sweep_spec, name)
    result = run_compare(sweep_spec, folder, _pool(workers), baseline=baseline, resume=resume)
    _raise_failed(result.runs, result, allow_failed)
    return result


def sweep(
    sweep_file: str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    resume: bool = False,
    force: bool = False,
    allow_failed: bool = False,
    executor: ExecutorFactory | None = None,
) -> pd.DataFrame:
    """Run a sweep file (every combination checked first) into ``out``; returns runs.parquet's
    table (one row per run: status, parameters, seed, every summary figure).

    ``resume`` finishes this sweep in ``out``; another sweep there raises ScenarioError
    unless ``force``. A failed run raises RunsFailed unless ``allow_failed``. Worker
    processes import the calling script again: call this under ``if __name__ == "__main__":``."""
    _refuse_in_worker()
    spec = load_checked_sweep(sweep_file)
    table = run_sweep(spec, Path(out), executor or _pool(workers), resume=resume, force=force)
    _raise_failed(table, table, allow_failed)
    return table


def _raise_failed(runs: pd.DataFrame, result: Any, allow_failed: bool) -> None:
    failed = runs[runs["status"] == "failed"] if "status" in runs else runs.iloc[:0]
    if len(failed) and not allow_failed:
        first = failed["error"].iloc[0] if "error" in failed else "?"
        raise RunsFailed(
            f"{len(failed)} of {len(runs)} runs failed (first: {first}); the rows are in "
            "runs.parquet, each folder has error.json (allow_failed=True returns the rest)",
            result,
            failed,
        )


#: What an unguarded script that starts worker processes is told.
GUARD_MESSAGE = (
    "worker processes could not start: each imports the calling script again, and this "
    "script calls gameplan_sumo.compare/sweep when imported. Put those calls under "
    '`if __name__ == "__main__":` (see the user guide, docs/guide/api.md)'
)


def _refuse_in_worker() -> None:
    """RuntimeError while a spawned worker imports the parent's main script
    (multiprocessing's bootstrapping phase): an unguarded script calling compare/sweep
    from there would start workers of its own, without end."""
    import multiprocessing

    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise RuntimeError(GUARD_MESSAGE)


def _pool(workers: int | None) -> ExecutorFactory:
    """A process pool factory whose first pool (made only when a run is left to do) is
    known to start its workers: RuntimeError telling the user to add the ``__main__``
    guard otherwise."""
    from concurrent.futures.process import BrokenProcessPool

    factory = local_executor(workers or os.cpu_count() or 1)
    made: list[bool] = []

    def make() -> Executor:
        executor = factory()
        if made:
            return executor
        made.append(True)
        try:
            executor.submit(os.getpid).result(timeout=300)
        except BrokenProcessPool:
            executor.shutdown(wait=False, cancel_futures=True)
            raise RuntimeError(GUARD_MESSAGE) from None
        return executor

    return make
