"""Executing a sweep: every run of a :class:`~gameplan_sumo.config.sweep_file.Sweep` on an
executor (a local process pool or a Dask cluster), one folder ``DIR/runs/<key>/`` per run,
then ``DIR/runs.parquet`` (one tidy row per run) and ``DIR/auctions.parquet``.

A run is complete once its ``summary.json`` exists (written last, atomically); ``resume``
skips complete runs. A run that raises is recorded as failed with its error and the sweep
goes on; a worker that dies takes only its run with it (retried once).
"""

from __future__ import annotations

import json
import os
import time
import traceback
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, wait
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..config.loading import load_scenario
from ..config.schema import Scenario
from ..config.sweep_file import RunSpec, Sweep, load_sweep, run_key
from ..run import prepare_run, run
from ..run.files import (
    AUCTIONS,
    ERROR,
    SUMMARY,
    SWEEP_AUCTIONS,
    SWEEP_RUNS,
    SWEEP_SPEC,
    write_json,
    write_parquet,
)
from ..run.identity import code_digest, scenario_digest
from ..sumo.networks import resolve_network
from .interrupts import interrupt_once, raise_if_stop_requested
from .pool import ExecutorFactory
from .runs_table import CorruptResult, as_text, normalise, read_runs, read_summary, write_runs
from .sweep_checks import check_runs
from .sweep_guard import check_owner, folder_lock, runs_digest, sweep_identity


def content_key(scenario: Scenario, block: str = "") -> str:
    """A run's key: its resolved scenario, block and package version (``run_key``) and the
    content of its input files (network, route files; ``run.identity``), so an edited base
    file, network or route file never reuses results."""
    net = resolve_network(scenario.network, scenario.base_dir)
    return run_key(scenario, block, extra=scenario_digest(scenario, net))


def load_checked_sweep(
    path: str | Path, progress: Callable[[int, int], None] | None = None
) -> Sweep:
    """A sweep file expanded with content keys and every combination checked up front
    (once per distinct input set, ``sweep_checks``); ``progress(done, total)`` while checking."""
    loaded: dict[str, Scenario] = {}

    def key_of(scenario: Scenario, block: str) -> str:
        raise_if_stop_requested()  # expanding a big sweep takes long: a Ctrl-C stops it
        key = content_key(scenario, block)
        loaded[key] = scenario  # each run is loaded once, for its key and its check
        return key

    sweep = load_sweep(path, key_of=key_of)
    check_runs(sweep, progress, loaded)
    return sweep


def is_complete(run_dir: Path) -> bool:
    """A run folder with a readable summary.json."""
    return _finished(run_dir) is not None


def execute_run(spec: RunSpec, run_dir: str) -> dict[str, Any]:
    """Run one spec into ``run_dir`` (in a worker process). Never raises for a failed
    simulation: returns a row with ``status`` and ``error`` instead, and leaves
    ``error.json`` (the runner's, with SUMO's log tail, plus the traceback)."""
    out = Path(run_dir)
    (out / ERROR).unlink(missing_ok=True)
    try:
        summary = run(prepare_run(load_scenario(spec.base, spec.overrides())), out)
        return {"status": "done", **_row(spec, summary.to_dict())}
    except Exception as exc:  # noqa: BLE001 - any failure of one run is recorded, not fatal
        out.mkdir(parents=True, exist_ok=True)
        error = f"{type(exc).__name__}: {exc}"
        try:  # the runner's own record of a failed simulation
            record = json.loads((out / ERROR).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            record = {"error": error}
        write_json(out / ERROR, {**record, "traceback": traceback.format_exc()})
        return {"status": "failed", "error": error, **_row(spec, {})}


def _row(spec: RunSpec, summary: dict[str, Any]) -> dict[str, Any]:
    flat = {k: v for k, v in summary.items() if not isinstance(v, (dict, list))}
    return {
        "key": spec.key,
        "block": spec.block,
        # lists and mappings as their JSON text: table cells that group and compare
        **{
            f"param.{k}": as_text(v) if isinstance(v, (dict, list)) else v
            for k, v in spec.params.items()
        },
        "seed": spec.seed,
        **flat,
    }


def run_sweep(
    sweep: Sweep,
    out_dir: Path,
    executor_factory: ExecutorFactory,
    resume: bool = False,
    progress: Callable[[int, int, int], None] | None = None,
    force: bool = False,
    keep_other_code: bool = False,
    on_note: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """Execute every run not already complete (with ``resume``), then write
    ``runs.parquet`` and ``auctions.parquet``; returns the runs table.

    The folder is the sweep's alone (``sweep_guard``): FolderInUse (a ScenarioError) when
    another sweep runs there now, or when it holds another sweep (or, without ``resume``,
    this one) unless ``force``. With ``resume``, a run is complete if its folder has a
    readable ``summary.json`` (a corrupt one is run again), or if it has no folder and an
    earlier ``runs.parquet`` (say, a committed one) lists it as done, and it was made by
    this code (``code_digest``; with ``keep_other_code`` also by other code: e.g. runs
    without a controller, which a controller change leaves alone); ``on_note`` hears how
    many were made by other code. While runs go on,
    ``runs.parquet`` is rewritten (atomically) every ``CHECKPOINT_S`` with the runs finished
    so far; on Ctrl-C or SIGTERM (however often repeated) it is written before the workers
    are stopped. ``progress(done, failed, total)`` is called after each run. A worker that
    dies takes only its run with it: the executor is rebuilt and the rest go on.
    ``auctions.parquet`` gathers the runs whose folders are present.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    with folder_lock(out_dir):
        check_owner(out_dir, sweep, resume, force)
        with interrupt_once():
            return _run_sweep(
                sweep, out_dir, executor_factory, resume, progress, keep_other_code, on_note
            )


def _run_sweep(
    sweep: Sweep,
    out_dir: Path,
    executor_factory: ExecutorFactory,
    resume: bool,
    progress: Callable[[int, int, int], None] | None,
    keep_other_code: bool = False,
    on_note: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    runs_dir = out_dir / "runs"
    write_json(
        out_dir / SWEEP_SPEC,
        {
            "name": sweep.name,
            "base": sweep.base,
            "axes": sweep.axes,
            "identity": sweep_identity(sweep),
            "runs_digest": runs_digest(sweep),
            "runs": [
                {"key": r.key, "block": r.block, "base": r.base, "params": r.params, "seed": r.seed}
                for r in sweep.runs
            ],
        },
    )
    rows: dict[str, dict[str, Any]] = {}
    earlier = _earlier_rows(out_dir) if resume else {}
    todo = []
    here, other_code = code_digest(), 0
    for spec in sweep.runs:
        run_dir = runs_dir / spec.key
        summary = _finished(run_dir) if resume else None
        row = None
        if summary is not None:
            row = {"status": "done", **_row(spec, summary)}
        elif spec.key in earlier and not run_dir.exists():  # e.g. a fresh clone of the results
            row = earlier[spec.key]
        if row is not None and row.get("code_digest") != here:
            other_code += 1  # made by other code (or before the digest was recorded)
            if not keep_other_code:
                (run_dir / SUMMARY).unlink(missing_ok=True)  # not complete until re-run
                row = None
        if row is None:
            todo.append(spec)
        else:
            rows[spec.key] = row
    if other_code and on_note:
        on_note(
            f"{other_code} finished runs were made by other code: "
            + ("kept (--keep-other-code)" if keep_other_code else "run again")
        )
    failed = 0
    last_checkpoint = time.monotonic()

    def report() -> None:
        nonlocal last_checkpoint
        if progress:
            progress(len(rows), failed, len(sweep.runs))
        if time.monotonic() - last_checkpoint > CHECKPOINT_S:
            write_runs(out_dir / SWEEP_RUNS, _table(rows, sweep))
            last_checkpoint = time.monotonic()

    attempts: dict[str, int] = {}
    executor = None
    try:
        report()
        while todo:
            futures: dict[Future, RunSpec] = {}
            executor = executor_factory()
            for spec in todo:
                futures[executor.submit(execute_run, spec, str(runs_dir / spec.key))] = spec
            todo = []
            pending = set(futures)
            while pending:
                # polled: a stop request whose KeyboardInterrupt was swallowed still stops
                finished, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
                raise_if_stop_requested()
                for fut in finished:
                    spec = futures[fut]
                    row = _outcome(fut, spec, attempts)
                    if row is None:  # its worker died: once more
                        todo.append(spec)
                        continue
                    rows[spec.key] = row
                    failed += row["status"] == "failed"
                    report()
            executor.shutdown(wait=True)
            executor = None
            todo += [s for s in futures.values() if s.key not in rows and s not in todo]
    except KeyboardInterrupt:
        # the table first: later interrupts are ignored (interrupt_once) until it is written
        write_runs(out_dir / SWEEP_RUNS, _table(rows, sweep))
        if executor is not None:
            stop_executor(executor)
        raise SweepInterrupted(len(rows), len(sweep.runs)) from None
    table = _table(rows, sweep)
    write_runs(out_dir / SWEEP_RUNS, table)
    auctions = [
        pd.read_parquet(runs_dir / s.key / AUCTIONS).assign(key=s.key)
        for s in sweep.runs
        if rows[s.key]["status"] == "done" and (runs_dir / s.key / AUCTIONS).is_file()
    ]
    if auctions:
        write_parquet(out_dir / SWEEP_AUCTIONS, pd.concat(auctions, ignore_index=True))
    return normalise(table)


def _outcome(fut: Future, spec: RunSpec, attempts: dict[str, int]) -> dict[str, Any] | None:
    """A finished run's row; None when its worker died (killed, out of memory) for the
    first time (it runs again), a failed row the second time (``attempts`` counts)."""
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001 - the worker died, not the run
        attempts[spec.key] = attempts.get(spec.key, 0) + 1
        if attempts[spec.key] < 2:
            return None
        return {
            "status": "failed",
            "error": f"worker died: {type(exc).__name__}: {exc}",
            **_row(spec, {}),
        }


def _finished(run_dir: Path) -> dict[str, Any] | None:
    """A run folder's summary, or None when it has none or a corrupt one (run it again)."""
    try:
        return read_summary(run_dir / SUMMARY)
    except (FileNotFoundError, CorruptResult):
        return None


#: How often an unfinished sweep saves the runs finished so far [s].
CHECKPOINT_S = 30.0


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C: pending runs were cancelled, the runs finished so far are in runs.parquet."""

    def __init__(self, finished: int, total: int) -> None:
        super().__init__(f"interrupted: {finished} of {total} runs finished")
        self.finished, self.total = finished, total


def stop_executor(executor: Any) -> None:
    """Cancel what has not started and end the workers now (a run in flight is left
    without its summary.json, so ``--resume`` runs it again)."""
    processes = list(getattr(executor, "_processes", {}).values() or [])
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5)


def _table(rows: dict[str, dict[str, Any]], sweep: Sweep) -> pd.DataFrame:
    """The runs finished so far, in the sweep's order, key and parameters first."""
    table = pd.DataFrame([rows[s.key] for s in sweep.runs if s.key in rows])
    if table.empty:
        return table
    head = [
        "key",
        "block",
        "status",
        *(["error"] if "error" in table else []),
        *[c for c in table.columns if c.startswith("param.")],
        "seed",
    ]
    return table[head + sorted(c for c in table.columns if c not in head)]


def _earlier_rows(out_dir: Path) -> dict[str, dict[str, Any]]:
    """Runs an earlier ``runs.parquet`` in ``out_dir`` lists as done, by key."""
    path = out_dir / SWEEP_RUNS
    if not path.is_file():
        return {}
    try:
        table = read_runs(path)
    except CorruptResult:  # keep it aside; the run folders say what is done
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        os.replace(path, out_dir / f"runs.corrupt-{stamp}.parquet")
        return {}
    if "status" not in table:  # interrupted before any run finished
        return {}
    done = table[table["status"] == "done"]
    return {
        r["key"]: {k: v for k, v in r.items() if not (isinstance(v, float) and np.isnan(v))}
        for r in done.to_dict("records")
    }
