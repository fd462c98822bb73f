"""One simulation run: prepared scenario -> SUMO -> step loop -> results in a folder.

Each step: the backend reads a snapshot; the deadlock detector and any observers see it;
the controller (if the strategy has one) decides; the simulated drivers react; the backend
applies the commands. ``summary.json`` is written last and atomically, so a folder without
it is an incomplete run (``error.json`` says why when the run failed).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import pandas as pd

from .. import __version__
from ..behavior import context_for
from ..control import StrategyContext, strategy_factory
from ..control.deadlock import DeadlockDetector
from ..control.events import RefusalAware, TurnOrderControl
from ..control.registry import Controller
from ..drivers.advice import AdviceFollowing
from ..drivers.demand import ground_truth_frame
from ..drivers.reactions import Deployment, Drivers
from ..model.agents import ActiveAgentIndex
from ..model.commands import CommandRefused
from ..model.snapshot import Snapshot
from ..sumo.backend import Backend, SumoStartError, make_backend
from ..sumo.binaries import sumo_version
from ..sumo.geometry import read_geometry
from ..sumo.outputs import (
    junction_crossings,
    read_collisions,
    read_edge_entered,
    read_teleports,
    read_tripinfo,
    unique_pairs,
)
from .attach import attach_backend, wait_for_outputs
from .console import console_to, few_collections, raise_logged_errors
from .files import (
    ATTACH_CONFIG,
    AUCTIONS,
    COLLISIONS,
    CONFLICTS,
    CONSOLE_LOG,
    EDGEDATA,
    ERROR,
    JUNCTIONS,
    RUN_FILES,
    SSM,
    STATISTICS,
    SUMMARY,
    SUMO_LOG,
    TRIPINFO,
    VEHICLES,
    log_tail,
    write_json,
    write_parquet,
)
from .identity import code_digest, scenario_digest
from .junctions import collisions_at_observed, conflicts_at_junctions, junction_table
from .platform_id import platform_id
from .prepare import PreparedRun, write_inputs
from .records import auction_records, control_figures
from .ssm import read_conflicts, safety_figures, serious
from .stops import StopCounter
from .summary import EpisodeFigures, RunSummary, TripFigures, per_1000, service_section

ProgressCallback = Callable[[float, float], None]
#: Builds a run's controller from the strategy name and its context (None: SUMO's own rules).
#: The default builds the registered strategy in process; the decision service's client
#: builds one that asks a remote service instead.
ControllerFactory = Callable[[str, StrategyContext], Controller | None]


def in_process_controller(strategy: str, context: StrategyContext) -> Controller | None:
    return strategy_factory(strategy)(context)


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
    make_controller: ControllerFactory = in_process_controller,
    attach_timeout_s: float = 60.0,
    on_wait: Callable[[float], None] | None = None,
) -> RunSummary:
    """Simulate ``prep`` and write its results into ``out_dir``; return the summary.

    ``progress(sim_time_s, end_s)`` is called now and then; ``on_ready(config_path)`` once
    the inputs are written (with ``attach_port``: the absolute path of ``attach.sumocfg``,
    the moment to start sumo-gui on it; then ``on_wait(seconds_left)`` about once a second
    until SUMO answers, for ``attach_timeout_s`` at most); each of ``observers`` sees every
    step's snapshot; ``make_controller`` builds the controller (default: the scenario's
    strategy, in this process). Raises SumoRunError if SUMO logs an error.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in RUN_FILES:  # stale results of an earlier run in the same folder
        (out_dir / name).unlink(missing_ok=True)
    args = write_inputs(prep, out_dir, attach=attach_port is not None)
    if on_ready is not None:
        on_ready((out_dir / ATTACH_CONFIG).resolve() if attach_port is not None else out_dir)
    started = time.perf_counter()
    try:
        if attach_port is not None:
            if backend != "traci":
                raise SumoStartError("--attach needs --backend traci")
            sim = attach_backend(attach_port, attach_timeout_s, on_wait)
        else:
            sim = make_backend(backend)
        try:
            with console_to(out_dir / CONSOLE_LOG), few_collections():
                if attach_port is None:
                    sim.start(args, gui=gui)
                state = _simulate(prep, sim, progress, observers, make_controller)
        finally:
            sim.close()  # also flushes SUMO's output files
        if attach_port is not None:
            wait_for_outputs(
                out_dir / f for f in (TRIPINFO, STATISTICS, SSM) if f != SSM or prep.ssm
            )
        raise_logged_errors(out_dir / SUMO_LOG)
        summary = _summarise(prep, out_dir, backend, state, time.perf_counter() - started)
    except BaseException as exc:
        write_json(
            out_dir / ERROR,
            {"error": f"{type(exc).__name__}: {exc}", "sumo_log": log_tail(out_dir / SUMO_LOG)},
        )
        raise
    write_json(out_dir / SUMMARY, summary.to_dict())
    return summary


def _conflicts_at_junctions(conflicts: pd.DataFrame, net_path: Path) -> dict[str, int]:
    if not serious(conflicts).any():
        return {}
    return conflicts_at_junctions(conflicts, read_geometry(net_path))


@dataclass
class RunState:
    """What the step loop leaves for the evaluation."""

    detector: DeadlockDetector
    sim_end_s: float
    controller: Controller | None = None
    drivers: Drivers | None = None
    refused: list[CommandRefused] = field(default_factory=list)
    stops: StopCounter = field(default_factory=StopCounter)


def _build_controller(
    prep: PreparedRun, make_controller: ControllerFactory, zones: ActiveAgentIndex
) -> tuple[Controller | None, Drivers | None]:
    """The strategy's controller (None: SUMO's own rules) and, when it orders turns, the
    simulated drivers who react to it (seeing the junctions through ``zones``)."""
    s = prep.scenario
    context = StrategyContext(
        network=prep.network,
        control=s.control,
        concurrent=s.concurrent,
        behavior=s.behavior,
        profile_context=context_for(prep.network, s.step_length_s, s.speed_limit_m_s),
        rng=s.seeds.rng("control"),
        zones=zones,
    )
    controller = make_controller(s.strategy, context)
    if not isinstance(controller, TurnOrderControl):
        return controller, None
    drivers = Drivers(
        {v.id: v.driver for v in prep.vehicles if v.driver is not None},
        s.incentive,
        s.seeds.rng("humans"),
        s.step_length_s,
        zones,
        defect=s.compliance == "incentive",
        strategic_range_m=s.drivers.strategic_range_m,
        advice=AdviceFollowing(
            s.drivers.advice_lag_s, s.drivers.advice_speed_noise, s.seeds.rng("advice")
        ),
    )
    drivers.connect(controller)  # hands hidden valuations to the labelled oracle ablation only
    return controller, drivers


def _simulate(
    prep: PreparedRun,
    sim: Backend,
    progress: ProgressCallback | None,
    observers: Sequence[Observer],
    make_controller: ControllerFactory,
) -> RunState:
    """The step loop: observe, detect deadlocks, let the controller act and the simulated
    drivers react."""
    s = prep.scenario
    if s.speed_limit_m_s is not None:
        sim.set_speed_limit(prep.network.normal_edges, s.speed_limit_m_s)
    zones = ActiveAgentIndex(prep.network.junctions.values(), s.control.zone_length_m)
    controller, drivers = _build_controller(prep, make_controller, zones)
    deployment = Deployment.of(prep.vehicles)  # who the controller sees but cannot command
    detector = DeadlockDetector(
        prep.network.junctions,
        s.deadlock_standstill_s,
        s.deadlock.speed_threshold_m_s,
        s.control.zone_length_m,
        index=zones,
        exit_room_m=s.control.exit_room_m,
        exit_slow_m_s=s.control.exit_slow_m_s,
    )
    state = RunState(detector, 0.0, controller, drivers)
    last_depart = max((v.depart_s for v in prep.vehicles), default=0.0)
    end_s = prep.end_s
    step = 0
    while True:
        sim.step()
        step += 1
        snap = sim.snapshot()  # with routes: deadlocks record which exit lanes they wait for
        detector.update(snap)
        state.stops.observe(snap)
        for observer in observers:
            observer.observe(snap)
        if controller is not None:
            commands, withheld = deployment.split(controller.decide(snap))
            if drivers is not None and isinstance(controller, TurnOrderControl):
                commands = drivers.follow(commands, snap) + drivers.step(snap, controller)
            refused = sim.apply(commands)
            if (refused or withheld) and isinstance(controller, RefusalAware):
                controller.note_refused(refused + withheld, snap.time_s)
            state.refused += refused
        t = snap.time_s
        if progress is not None and step % 200 == 0:
            progress(t, end_s)
        if t >= end_s - 1e-9:
            break
        if t > last_depart and sim.vehicles_expected() == 0:
            break
    if progress is not None:
        progress(end_s, end_s)
    state.sim_end_s = t
    return state


def _summarise(
    prep: PreparedRun, out_dir: Path, backend: str, state: RunState, wall_s: float
) -> RunSummary:
    """Read SUMO's outputs, write ``vehicles.parquet`` (and ``auctions.parquet``), and build
    the run's summary."""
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
    vehicles["stops"] = vehicles["vehicle_id"].map(state.stops.stops).fillna(0).astype(int)
    write_parquet(out_dir / VEHICLES, vehicles)

    control = None
    controller = state.controller
    turns = controller if isinstance(controller, TurnOrderControl) else None
    conflicts = read_conflicts(out_dir / SSM) if prep.ssm else None
    table = junction_table(
        prep.network,
        s.strategy,
        crossings,
        sim_hours,
        pairs,
        detector.events,
        turns.events if turns else None,
        None if conflicts is None else _conflicts_at_junctions(conflicts, prep.net_path),
    )
    write_parquet(out_dir / JUNCTIONS, table)
    if isinstance(controller, TurnOrderControl):
        defections = state.drivers.defections if state.drivers else []
        auctions = auction_records(
            controller.events, defections, controller.junction_ids, truth, pairs, detector.events
        )
        write_parquet(out_dir / AUCTIONS, auctions)
        valuations = dict(zip(truth["vehicle_id"], truth["valuation"], strict=True))
        control = control_figures(
            auctions, controller.events, len(defections), len(state.refused), len(pairs), valuations
        )
    departed = int(vehicles["departed"].sum())
    arrived = int(vehicles["arrived"].sum())
    safety = None
    if conflicts is not None:
        write_parquet(out_dir / CONFLICTS, conflicts)
        safety = safety_figures(conflicts, departed)
    return RunSummary(
        scenario=s.name,
        network=s.network,
        net_file=prep.net_path.name,
        junctions=sorted(prep.network.junctions),
        strategy=s.strategy,
        seed=s.seed,
        backend=backend,
        sumo_version=sumo_version(),
        gameplan_sumo_version=__version__,
        platform=platform_id(),
        code_digest=code_digest(),
        sumo_options=prep.sumo_options(),
        step_length_s=s.step_length_s,
        duration_s=s.duration_s,
        sim_end_s=sim_end_s,
        demand_mode=s.demand.mode,
        aggressive_share=s.drivers.aggressive_share,
        aggressive_count=s.drivers.aggressive_count,
        speed_limit_m_s=s.speed_limit_m_s,
        vehicles_planned=len(prep.vehicles),
        vehicles_aggressive=int(truth["aggressive"].sum()),
        vehicles_departed=departed,
        vehicles_arrived=arrived,
        collisions=len(pairs),
        collisions_junction=sum(1 for c in pairs if c.kind == "junction"),
        collisions_controlled=collisions_at_observed(table),
        collisions_per_1000_veh=per_1000(len(pairs), departed),
        deadlocks=len(detector.events),
        deadlocks_unresolved=len(detector.unresolved),
        deadlocks_spillback=sum(1 for e in detector.events if e.waits_for),
        deadlocks_in_cycles=len(detector.in_cycles),
        deadlock_events=tuple(detector.events),
        teleports=read_teleports(out_dir / STATISTICS),
        throughput_veh_h=round(arrived / sim_hours, 4),
        throughput_per_junction_veh_h={
            j: round(n / sim_hours, 4) for j, n in sorted(crossings.items())
        },
        crossings_per_junction=dict(sorted(crossings.items())),
        wall_s=round(wall_s, 3),
        trips=TripFigures.from_trips(trips, vehicles, sim_end_s),
        episodes=EpisodeFigures.from_run(vehicles, pairs, detector.events)
        if s.demand.mode == "episode"
        else None,
        control=control,
        safety=safety,
        scenario_digest=scenario_digest(s, prep.net_path),
        service=service_section(controller),
    )
