"""One simulation run: scenario -> SUMO inputs -> step loop (with the controller seam) -> results.

Everything that can be wrong with the input is checked by :func:`prepare_run` before a
file is written. A run writes into its output folder; ``summary.json`` is written last
and atomically, so a folder without it is an incomplete run (``error.json`` says why
when the run failed).
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pandas as pd

from . import __version__
from .backend import SumoStartError, apply_commands, make_backend
from .controller import Controller
from .deadlock import DeadlockDetector
from .demand import PlannedVehicle, ground_truth_frame, plan_vehicles, write_routes
from .humans import Drivers
from .junctions import NetworkModel, load_network_model
from .metrics import (
    junction_crossings,
    per_1000,
    read_collisions,
    read_edge_entered,
    read_teleports,
    read_tripinfo,
    trip_metrics,
    unique_pairs,
)
from .networks import resolve_network
from .observation import Snapshot
from .records import auction_metrics, auction_records
from .scenario import Scenario
from .strategies import StrategyContext, strategy_factory
from .sumo_tools import binary, sumo_version

#: Files a run writes into its folder (SUMO's outputs are the source of truth).
ROUTES = "routes.rou.xml"
ADDITIONAL = "edgedata.add.xml"
CONFIG = "run.sumocfg"
TRIPINFO = "tripinfo.xml"
COLLISIONS = "collisions.xml"
STATISTICS = "statistics.xml"
EDGEDATA = "edgedata.xml"
SUMO_LOG = "sumo.log"
#: SUMO also prints every warning to the console (stderr); during a run that goes here.
CONSOLE_LOG = "sumo.console.log"
VEHICLES = "vehicles.parquet"
AUCTIONS = "auctions.parquet"
SUMMARY = "summary.json"
ERROR = "error.json"
RUN_FILES = (
    ROUTES,
    ADDITIONAL,
    CONFIG,
    TRIPINFO,
    COLLISIONS,
    STATISTICS,
    EDGEDATA,
    SUMO_LOG,
    CONSOLE_LOG,
    VEHICLES,
    AUCTIONS,
    SUMMARY,
    ERROR,
)


@dataclass(frozen=True)
class PreparedRun:
    """A checked scenario with its network, junctions and planned vehicles."""

    scenario: Scenario
    net_path: Path
    network: NetworkModel
    vehicles: list[PlannedVehicle]

    @property
    def end_s(self) -> float:
        return self.scenario.duration_s + self.scenario.drain_s

    def sumo_options(self) -> dict[str, str]:
        """Every SUMO option of the run; output files are relative to the run folder."""
        s = self.scenario
        options = {
            "net-file": str(self.net_path),
            "route-files": ROUTES,
            "additional-files": ADDITIONAL,
            "begin": "0",
            "end": f"{self.end_s:g}",
            "step-length": f"{s.step_length_s:g}",
            "seed": str(s.seed),
            "collision.check-junctions": "true",
            "collision.action": "warn",
            "collision.mingap-factor": "0",
            "collision-output": COLLISIONS,
            "tripinfo-output": TRIPINFO,
            "tripinfo-output.write-unfinished": "true",
            "statistic-output": STATISTICS,
            "time-to-teleport": "-1",
            "log": SUMO_LOG,
            "no-step-log": "true",
        }
        for key, value in s.sumo.options.items():
            options[key] = str(value).lower() if isinstance(value, bool) else str(value)
        return options


def prepare_run(scenario: Scenario) -> PreparedRun:
    """Check a scenario against its network (and SUMO's option parser) without simulating.

    Raises ScenarioError (bad scenario or network) or SumoStartError (SUMO rejects an option).
    """
    net_path = resolve_network(scenario)
    network = load_network_model(net_path, scenario.junctions)
    vehicles = plan_vehicles(scenario, network)
    prep = PreparedRun(scenario, net_path, network, vehicles)
    with tempfile.TemporaryDirectory(prefix="gameplan-sumo-check-") as tmp:
        _save_sumo_config(prep, Path(tmp))
    return prep


def _option_args(options: dict[str, str]) -> list[str]:
    return [item for key, value in options.items() for item in (f"--{key}", value)]


def _save_sumo_config(prep: PreparedRun, folder: Path) -> Path:
    """Write ``run.sumocfg`` with SUMO itself, which also checks every option."""
    cmd = [binary("sumo"), *_option_args(prep.sumo_options()), "--save-configuration", CONFIG]
    proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
        errors = [ln for ln in lines if ln.startswith("Error")] or lines or ["unknown error"]
        raise SumoStartError("SUMO rejected the options: " + " ".join(errors[:2]))
    return folder / CONFIG


def _write_inputs(prep: PreparedRun, folder: Path) -> Path:
    write_routes(prep.vehicles, folder / ROUTES)
    (folder / ADDITIONAL).write_text(
        f'<additional>\n    <edgeData id="crossings" file="{EDGEDATA}" excludeEmpty="true"/>\n</additional>\n',
        encoding="utf-8",
    )
    return _save_sumo_config(prep, folder)


def _write_json_atomic(path: Path, data: Any) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(
        json.dumps(data, indent=2, sort_keys=True, default=_json_default) + "\n", encoding="utf-8"
    )
    os.replace(tmp, path)


def _json_default(value: Any) -> Any:
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {value!r}")


ProgressCallback = Callable[[float, float], None]


class Observer(Protocol):
    """Something that watches every step's snapshot (e.g. a profile evaluation)."""

    def observe(self, snapshot: Snapshot) -> None: ...


def run(
    prep: PreparedRun,
    out_dir: Path,
    backend: str = "libsumo",
    attach_port: int | None = None,
    gui: bool = False,
    progress: ProgressCallback | None = None,
    on_ready: Callable[[Path], None] | None = None,
    observers: Sequence[Observer] = (),
) -> dict[str, Any]:
    """Simulate ``prep`` and write its results into ``out_dir``; return the summary.

    ``progress(sim_time_s, end_s)`` is called now and then; ``on_ready(config_path)`` once
    the inputs are written (with ``attach_port``: the moment to start sumo-gui on them);
    each of ``observers`` sees every step's snapshot.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in RUN_FILES:  # stale results of an earlier run in the same folder
        (out_dir / name).unlink(missing_ok=True)
    config = _write_inputs(prep, out_dir)
    if on_ready is not None:
        on_ready(config)
    started = time.perf_counter()
    sim = make_backend(backend, attach_port)
    try:
        try:
            with _console_to(out_dir / CONSOLE_LOG):
                sim.start(["--configuration-file", str(config.resolve())], gui=gui)
                state = _simulate(prep, sim, progress, observers)
        finally:
            sim.close()  # also flushes SUMO's output files
        wall_s = time.perf_counter() - started
        summary = _summarise(prep, out_dir, backend, state, wall_s)
    except BaseException as exc:
        _write_json_atomic(
            out_dir / ERROR,
            {"error": f"{type(exc).__name__}: {exc}", "sumo_log": _log_tail(out_dir / SUMO_LOG)},
        )
        raise
    _write_json_atomic(out_dir / SUMMARY, summary)
    return summary


@contextlib.contextmanager
def _console_to(path: Path) -> Iterator[None]:
    """Send this process's stderr (file descriptor 2, where libsumo and a SUMO child
    process print their warnings) to ``path`` for the duration of the block."""
    sys.stderr.flush()
    saved = os.dup(2)
    with open(path, "ab") as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)


def _log_tail(path: Path, lines: int = 20) -> list[str]:
    try:
        return path.read_text(encoding="utf-8", errors="replace").splitlines()[-lines:]
    except OSError:
        return []


@dataclass
class RunState:
    """What the step loop leaves for the evaluation."""

    detector: DeadlockDetector
    sim_end_s: float
    controller: Any = None
    drivers: Drivers | None = None
    refused_commands: int = 0


def _simulate(
    prep: PreparedRun, sim: Any, progress: ProgressCallback | None, observers: Sequence[Observer]
) -> RunState:
    """The step loop: observe, detect deadlocks, let the controller act and the simulated
    drivers react."""
    s = prep.scenario
    api = sim.api
    if s.speed_limit_m_s is not None:
        for edge in prep.network.normal_edges:
            api.edge.setMaxSpeed(edge, s.speed_limit_m_s)
    _, _, control_seed, drivers_seed = np.random.SeedSequence(s.seed).spawn(4)
    context = StrategyContext(prep.network, s, np.random.default_rng(control_seed))
    controller: Controller | None = strategy_factory(s.strategy)(context)
    drivers = None
    if controller is not None and hasattr(controller, "turn_order"):
        drivers = Drivers(
            {v.id: v.driver.valuation for v in prep.vehicles},
            s.incentive,
            np.random.default_rng(drivers_seed),
            s.step_length_s,
            defect=s.compliance == "incentive",
        )
    detector = DeadlockDetector(
        prep.network.junctions,
        s.deadlock_standstill_s,
        s.deadlock.speed_threshold_m_s,
        s.deadlock.zone_length_m,
    )
    state = RunState(detector, 0.0, controller, drivers)
    last_depart = max((v.depart_s for v in prep.vehicles), default=0.0)
    end_s = prep.end_s
    step = 0
    while True:
        sim.step()
        step += 1
        snap = sim.snapshot(with_routes=controller is not None)
        detector.update(snap)
        for observer in observers:
            observer.observe(snap)
        if controller is not None:
            commands = controller.decide(snap)
            if drivers is not None:
                commands += drivers.step(snap, controller)
            state.refused_commands += len(apply_commands(api, commands))
        t = snap.time_s
        if progress is not None and step % 200 == 0:
            progress(t, end_s)
        if t >= end_s - 1e-9:
            break
        if t > last_depart and api.simulation.getMinExpectedNumber() == 0:
            break
    if progress is not None:
        progress(end_s, end_s)
    state.sim_end_s = t
    return state


def _summarise(
    prep: PreparedRun, out_dir: Path, backend: str, state: RunState, wall_s: float
) -> dict[str, Any]:
    s = prep.scenario
    detector, sim_end_s = state.detector, state.sim_end_s
    trips = read_tripinfo(out_dir / TRIPINFO)
    pairs = unique_pairs(read_collisions(out_dir / COLLISIONS))
    crossings = junction_crossings(prep.network.junctions, read_edge_entered(out_dir / EDGEDATA))
    sim_hours = sim_end_s / 3600.0 if sim_end_s > 0 else float("nan")

    truth = ground_truth_frame(prep.vehicles)
    # outer: vehicles from extra route files (sumo.options) count too, without ground truth
    vehicles = truth.merge(trips, on="vehicle_id", how="outer", sort=False)
    vehicles["departed"] = vehicles["depart_s"].notna()
    vehicles["arrived"] = vehicles["arrived"].astype("boolean").fillna(False).astype(bool)
    hits: dict[str, int] = {}
    for c in pairs:
        for vid in c.pair:
            hits[vid] = hits.get(vid, 0) + 1
    vehicles["collisions"] = vehicles["vehicle_id"].map(hits).fillna(0).astype(int)
    tmp = out_dir / f".{VEHICLES}.tmp"
    vehicles.to_parquet(tmp, index=False)
    os.replace(tmp, out_dir / VEHICLES)

    departed = int(vehicles["departed"].sum())
    arrived = int(vehicles["arrived"].sum())
    summary: dict[str, Any] = {
        "scenario": s.name,
        "network": s.network,
        "net_file": str(prep.net_path),
        "junctions": sorted(prep.network.junctions),
        "strategy": s.strategy,
        "seed": s.seed,
        "backend": backend,
        "sumo_version": sumo_version(),
        "gameplan_sumo_version": __version__,
        "sumo_options": prep.sumo_options(),
        "step_length_s": s.step_length_s,
        "duration_s": s.duration_s,
        "sim_end_s": sim_end_s,
        "demand_mode": s.demand.mode,
        "aggressive_share": s.drivers.aggressive_share,
        "aggressive_count": s.drivers.aggressive_count,
        "speed_limit_m_s": s.speed_limit_m_s,
        "vehicles_planned": len(prep.vehicles),
        "vehicles_aggressive": int(truth["aggressive"].sum()),
        "vehicles_departed": departed,
        "vehicles_arrived": arrived,
        "collisions": len(pairs),
        "collisions_junction": sum(1 for c in pairs if c.kind == "junction"),
        "collisions_per_1000_veh": per_1000(len(pairs), departed),
        "deadlocks": len(detector.events),
        "deadlocks_unresolved": len(detector.unresolved),
        "deadlock_events": [
            {
                "junction": e.junction,
                "start_s": e.start_s,
                "detected_s": e.detected_s,
                "end_s": e.end_s,
                "vehicles": list(e.vehicles),
            }
            for e in detector.events
        ],
        "teleports": read_teleports(out_dir / STATISTICS),
        "throughput_veh_h": round(arrived / sim_hours, 4),
        "throughput_per_junction_veh_h": {
            j: round(n / sim_hours, 4) for j, n in sorted(crossings.items())
        },
        "crossings_per_junction": dict(sorted(crossings.items())),
        "wall_s": round(wall_s, 3),
    }
    summary.update(trip_metrics(trips))
    if s.demand.mode == "episode":
        summary.update(_episode_metrics(vehicles, pairs, detector))
    if state.controller is not None and hasattr(state.controller, "auction_log"):
        auctions = auction_records(state.controller, state.drivers, truth, pairs, detector.events)
        tmp = out_dir / f".{AUCTIONS}.tmp"
        auctions.to_parquet(tmp, index=False)
        os.replace(tmp, out_dir / AUCTIONS)
        valuations = dict(zip(truth["vehicle_id"], truth["valuation"], strict=True))
        summary.update(auction_metrics(auctions, state, len(pairs), valuations))
    return summary


def _episode_metrics(
    vehicles: pd.DataFrame, pairs: list, detector: DeadlockDetector
) -> dict[str, Any]:
    """Per-episode rates, as the paper reports them (% of episodes with a collision)."""
    episode_of = dict(zip(vehicles["vehicle_id"], vehicles["episode"], strict=True))
    n = int(vehicles["episode"].max()) + 1 if len(vehicles) else 0
    collided = {episode_of[v] for c in pairs for v in c.pair if v in episode_of}
    deadlocked = {episode_of[v] for e in detector.events for v in e.vehicles if v in episode_of}
    unfinished = set(vehicles.loc[~vehicles["arrived"], "episode"].dropna().astype(int))
    failed = collided | deadlocked | unfinished
    return {
        "episodes": n,
        "episodes_with_collision": len(collided),
        "episodes_with_deadlock": len(deadlocked),
        "episode_collision_rate": round(len(collided) / n, 4) if n else None,
        "episode_deadlock_rate": round(len(deadlocked) / n, 4) if n else None,
        # success: every vehicle of the episode arrived, no collision, no deadlock
        "episode_success_rate": round(1 - len(failed) / n, 4) if n else None,
    }
