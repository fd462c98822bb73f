"""Batch sweeps: a base scenario plus axes, expanded to runs, executed on any executor.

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

Each run has a stable key (a hash of its overrides and seed) and its own folder
``DIR/runs/<key>/``, complete once its ``summary.json`` exists (written last, atomically).
The same loop drives a local process pool (one simulation per process: libsumo cannot
share one) or a Dask cluster (``Client.get_executor``): both are ``concurrent.futures``
executors. A run that raises is recorded as failed with its error and the sweep goes on.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, Future, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from .scenario import ScenarioError, load_scenario

SWEEP_SCHEMA_VERSION = 1
SWEEP_KEYS = {"schema_version", "name", "base", "set", "axes", "zip", "exclude", "seeds", "blocks"}
BLOCK_KEYS = {"name", "set", "axes", "zip", "exclude"}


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
        return [f"{k}={json.dumps(v)}" for k, v in self.params.items()] + [f"seed={self.seed}"]


@dataclass(frozen=True)
class Sweep:
    name: str
    base: str
    runs: list[RunSpec] = field(default_factory=list)
    axes: list[str] = field(default_factory=list)


def run_key(base: str, params: dict[str, Any], seed: int, block: str = "") -> str:
    """Stable id of a run: the same parameters and seed always give the same key."""
    doc = {"base": Path(base).name, "params": params, "seed": seed}
    if block:
        doc["block"] = block
    text = json.dumps(doc, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def load_sweep(path: str | Path) -> Sweep:
    """Read and expand a sweep file; every expanded scenario is validated (ScenarioError
    naming the key) before anything runs."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise ScenarioError(f"{path}: cannot read sweep file ({exc})") from None
    where = f"{path}: "
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}a sweep must be a mapping")
    unknown = sorted(set(raw) - SWEEP_KEYS)
    if unknown:
        raise ScenarioError(
            f"{where}{unknown[0]}: unknown key (known: {', '.join(sorted(SWEEP_KEYS))})"
        )
    if raw.get("schema_version") != SWEEP_SCHEMA_VERSION:
        raise ScenarioError(
            f"{where}schema_version: this version reads sweep schema {SWEEP_SCHEMA_VERSION}"
        )
    if "base" not in raw:
        raise ScenarioError(f"{where}base: required key is missing")
    base = _resolve_base(str(raw["base"]), path.parent)
    seeds = raw.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds >= 1:
        seeds = list(range(1, seeds + 1))
    elif not (isinstance(seeds, list) and seeds and all(isinstance(s, int) for s in seeds)):
        raise ScenarioError(f"{where}seeds: a count >= 1 or a list of integers")
    blocks = raw.get("blocks") or [{}]
    if not isinstance(blocks, list) or not all(isinstance(b, dict) for b in blocks):
        raise ScenarioError(f"{where}blocks: give a list of mappings")
    runs, all_axes = [], []
    for k, block in enumerate(blocks):
        unknown = sorted(set(block) - BLOCK_KEYS)
        if unknown:
            raise ScenarioError(f"{where}blocks[{k}].{unknown[0]}: unknown key")
        name = str(block.get("name", f"block{k}")) if raw.get("blocks") else ""
        merged = {
            "set": {
                **_mapping(raw.get("set"), "set", where),
                **_mapping(block.get("set"), "set", where),
            },
            "axes": {
                **_mapping(raw.get("axes"), "axes", where),
                **_mapping(block.get("axes"), "axes", where),
            },
            "zip": [*(raw.get("zip") or []), *(block.get("zip") or [])],
            "exclude": [*(raw.get("exclude") or []), *(block.get("exclude") or [])],
        }
        combos = _grid(merged, where)
        all_axes += [a for a in merged["axes"] if a not in all_axes]
        for combo in combos:
            params = {**merged["set"], **combo}
            for seed in seeds:
                spec = RunSpec(run_key(base, params, seed, name), base, params, seed, name)
                try:
                    load_scenario(base, spec.overrides())
                except ScenarioError as exc:
                    label = f"{name}: " if name else ""
                    raise ScenarioError(
                        f"{where}run {label}{_describe(combo)} seed {seed}: {exc}"
                    ) from None
                runs.append(spec)
    return Sweep(str(raw.get("name") or path.stem), base, runs, all_axes)


def _grid(spec: dict[str, Any], where: str) -> list[dict[str, Any]]:
    """The combinations of one grid: axes, zipped groups, minus the excluded ones."""
    axes = spec["axes"]
    for name, values in axes.items():
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"{where}axes.{name}: give a non-empty list of values")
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


def _describe(combo: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in combo.items()) or "(base)"


def _mapping(value: Any, key: str, where: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(f"{where}{key}: expected a mapping")
    return {str(k): v for k, v in value.items()}


def _resolve_base(base: str, folder: Path) -> str:
    from .networks import package_data_dir

    for candidate in (folder / base, Path(base), package_data_dir("scenarios") / f"{base}.yaml"):
        if candidate.is_file():
            return str(candidate.resolve())
    raise ScenarioError(f"base: no scenario file or bundled scenario {base!r}")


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


# ---------------------------------------------------------------------------
# Execution


def is_complete(run_dir: Path) -> bool:
    return (run_dir / "summary.json").is_file()


def execute_run(spec: RunSpec, run_dir: str) -> dict[str, Any]:
    """Run one spec into ``run_dir`` (in a worker process). Never raises for a failed
    simulation: returns a row with ``status`` and ``error`` instead."""
    from .runner import prepare_run, run

    out = Path(run_dir)
    try:
        summary = run(prepare_run(load_scenario(spec.base, spec.overrides())), out)
        return {"status": "done", **_row(spec, summary)}
    except Exception as exc:  # noqa: BLE001 - any failure of one run is recorded, not fatal
        out.mkdir(parents=True, exist_ok=True)
        error = f"{type(exc).__name__}: {exc}"
        (out / "error.json").write_text(
            json.dumps({"error": error, "traceback": traceback.format_exc()})
        )
        return {"status": "failed", "error": error, **_row(spec, {})}


def _row(spec: RunSpec, summary: dict[str, Any]) -> dict[str, Any]:
    flat = {k: v for k, v in summary.items() if not isinstance(v, (dict, list))}
    return {
        "key": spec.key,
        "block": spec.block,
        **{f"param.{k}": v for k, v in spec.params.items()},
        "seed": spec.seed,
        **flat,
    }


def run_sweep(
    sweep: Sweep,
    out_dir: Path,
    executor_factory: Callable[[], Executor],
    resume: bool = False,
    progress: Callable[[int, int, int], None] | None = None,
) -> pd.DataFrame:
    """Execute every run not already complete (with ``resume``), then write
    ``runs.parquet`` and ``auctions.parquet``; returns the runs table.

    ``progress(done, failed, total)`` is called after each run. A worker that dies takes
    only its run with it: the executor is rebuilt and the rest go on.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    runs_dir = out_dir / "runs"
    (out_dir / "sweep.json").write_text(
        json.dumps(
            {
                "name": sweep.name,
                "base": sweep.base,
                "axes": sweep.axes,
                "runs": [
                    {"key": r.key, "block": r.block, "params": r.params, "seed": r.seed}
                    for r in sweep.runs
                ],
            },
            indent=1,
        )
    )
    rows: dict[str, dict[str, Any]] = {}
    todo = []
    for spec in sweep.runs:
        run_dir = runs_dir / spec.key
        if resume and is_complete(run_dir):
            summary = json.loads((run_dir / "summary.json").read_text())
            rows[spec.key] = {"status": "done", **_row(spec, summary)}
        else:
            todo.append(spec)
    failed = 0

    def report() -> None:
        if progress:
            progress(len(rows), failed, len(sweep.runs))

    report()
    attempts: dict[str, int] = {}
    while todo:
        executor = executor_factory()
        futures: dict[Future, RunSpec] = {
            executor.submit(execute_run, spec, str(runs_dir / spec.key)): spec for spec in todo
        }
        todo = []
        try:
            for fut in as_completed(futures):
                spec = futures[fut]
                try:
                    row = fut.result()
                except Exception as exc:  # noqa: BLE001 - the worker died (killed, out of memory)
                    attempts[spec.key] = attempts.get(spec.key, 0) + 1
                    if attempts[spec.key] < 2:
                        todo.append(spec)
                        continue
                    row = {
                        "status": "failed",
                        "error": f"worker died: {type(exc).__name__}: {exc}",
                        **_row(spec, {}),
                    }
                rows[spec.key] = row
                failed += row["status"] == "failed"
                report()
        finally:
            executor.shutdown(wait=True)
        todo += [s for s in futures.values() if s.key not in rows and s not in todo]
    table = pd.DataFrame([rows[s.key] for s in sweep.runs])
    head = [
        "key",
        "block",
        "status",
        *(["error"] if "error" in table else []),
        *[c for c in table.columns if c.startswith("param.")],
        "seed",
    ]
    table = table[head + sorted(c for c in table.columns if c not in head)]
    _write_parquet(table, out_dir / "runs.parquet")
    auctions = [
        pd.read_parquet(runs_dir / s.key / "auctions.parquet").assign(key=s.key)
        for s in sweep.runs
        if rows[s.key]["status"] == "done" and (runs_dir / s.key / "auctions.parquet").is_file()
    ]
    if auctions:
        _write_parquet(pd.concat(auctions, ignore_index=True), out_dir / "auctions.parquet")
    return table


def _write_parquet(df: pd.DataFrame, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    df.to_parquet(tmp, index=False)
    os.replace(tmp, path)


def local_executor(workers: int) -> Callable[[], Executor]:
    """A process pool of ``workers`` fresh processes (spawn: no inherited simulation)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("spawn")
    return lambda: ProcessPoolExecutor(workers, mp_context=ctx)


def dask_executor(address: str, retries: int = 2) -> Callable[[], Executor]:
    """A Dask cluster's executor (workers must run one thread each: ``--nthreads 1``).
    ``pure=False``: identical runs must not be merged; a run whose worker dies is retried."""

    class DaskExecutor(Executor):
        def __init__(self) -> None:
            from distributed import Client

            self.client = Client(address)
            self.inner = self.client.get_executor(pure=False, retries=retries)

        def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
            return self.inner.submit(fn, *args, **kwargs)

        def shutdown(self, wait: bool = True, **_: Any) -> None:
            self.inner.shutdown(wait=wait)
            self.client.close()

    return DaskExecutor
