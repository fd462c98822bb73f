"""A run before it starts: the scenario checked against its network and SUMO's own option
parser, its vehicles planned, its SUMO inputs written.

Everything that can be wrong with the input is found by :func:`prepare_run` before a file
is written into the result folder.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..config.checks import check_planned_vehicles
from ..config.schema import Scenario
from ..drivers.demand import PlannedVehicle, approach_rates, plan_vehicles
from ..model.errors import ScenarioError
from ..model.network import NetworkModel
from ..sumo.netread import load_network_model
from ..sumo.networks import cache_dir, resolve_network
from ..sumo.routefiles import read_route_files, resolve_route_files
from ..sumo.routes import write_routes
from ..sumo.signals import apply_signals, frozen_signals
from .files import (
    ADDITIONAL,
    ATTACH_CONFIG,
    CONSOLE_LOG,
    REPLAY_CONFIG,
    REPLAY_PREFIX,
    ROUTES,
    WATCH_CONFIG,
    write_atomic,
    write_text,
)
from .options import (
    APPENDED,
    EMISSION_OPTIONS,
    SSM_OPTIONS,
    absolute,
    check_options,
    outputs,
    replay_additional_text,
    replay_options,
    save_config,
    watch_options,
)


@dataclass(frozen=True)
class PreparedRun:
    """A checked scenario with its network, junctions and planned vehicles, and what the
    run records besides the essentials: SUMO's surrogate safety measures (``ssm``),
    trajectories for replay (``fcd``)."""

    scenario: Scenario
    net_path: Path
    network: NetworkModel
    vehicles: list[PlannedVehicle]
    ssm: bool = True
    fcd: bool = False
    allow_option_override: bool = False
    #: Extra route / additional files a scenario's ``sumo.options`` names (copied in).
    extra_files: tuple[Path, ...] = ()

    #: Kept signals whose program holds a phase longer than the run -> that phase [s].
    frozen_signals: tuple[tuple[str, float], ...] = ()

    @property
    def notes(self) -> list[str]:
        """What a user should know about the run that is not an error."""
        notes = []
        if self.frozen_signals:
            (tl, phase_s), more = self.frozen_signals[0], len(self.frozen_signals) - 1
            notes.append(
                f"signals: keep: signal {tl!r}{f' and {more} more' if more else ''} holds a "
                f"phase for {phase_s:g} s, longer than the run ({self.end_s:g} s; a game's or "
                "a manual program): it never changes and may lock its approaches; "
                "signals: actuated gives every signal SUMO's actuated program"
            )
        if self.network.junctions or self.scenario.strategy == "sumo":
            return notes
        left = len(self.network.skipped_junctions)
        why = next(iter(self.network.skipped_junctions.values()), "none has two approaches")
        return [
            *notes,
            f"network: {self.net_path.name} has no junction the controller can take over "
            f"({left} left to SUMO, e.g. {why}): strategy {self.scenario.strategy} controls "
            "nothing, SUMO's own rules and signals run",
        ]

    @property
    def end_s(self) -> float:
        return self.scenario.duration_s + self.scenario.drain_s

    def our_options(self) -> dict[str, str]:
        """The options every run sets, file names relative to the run folder."""
        s = self.scenario
        options = {
            "net-file": self.net_path.name,
            "route-files": ROUTES,
            "additional-files": ADDITIONAL,
            "begin": "0",
            "end": f"{self.end_s:.10g}",  # :g keeps 6 digits: 1209600 became 1.2096e+06
            "step-length": f"{s.step_length_s:.10g}",
            "seed": str(s.seed),
            "collision.check-junctions": "true",
            "collision.action": "warn",
            "collision.mingap-factor": "0",
            "tripinfo-output.write-unfinished": "true",
            "time-to-teleport": "-1",
            "no-step-log": "true",
            **outputs(ssm=self.ssm, fcd=self.fcd),
            **EMISSION_OPTIONS,
        }
        if self.ssm:
            options.update(SSM_OPTIONS)
        return options

    def user_options(self) -> dict[str, str]:
        """The scenario's ``sumo.options`` as SUMO strings, extra files by their copied name."""
        out = {}
        for key, value in self.scenario.sumo.options.items():
            text = str(value).lower() if isinstance(value, bool) else str(value)
            if key in APPENDED:
                text = ",".join(Path(p).name for p in _extra_names(text))
                if not text:
                    continue
            out[key] = text
        return out

    def sumo_options(self) -> dict[str, str]:
        """Every SUMO option of the run; file names relative to the run folder."""
        merged = dict(self.our_options())
        for key, value in self.user_options().items():
            merged[key] = f"{merged[key]},{value}" if key in APPENDED and key in merged else value
        return merged


def prepare_run(
    scenario: Scenario,
    *,
    ssm: bool = True,
    fcd: bool = False,
    allow_option_override: bool = False,
) -> PreparedRun:
    """Check a scenario against its network (and SUMO's option parser) without simulating.

    Raises ScenarioError (bad scenario, network or protected option) or SumoStartError
    (SUMO rejects an option; the message names it).
    """
    s = scenario
    net_path = resolve_network(s.network, s.base_dir)
    net_path = apply_signals(net_path, s.signals, s.signal_removal_type)
    network = load_network_model(net_path, s.junctions)
    given = []
    extra = _extra_files(s)
    if s.demand.mode == "routes":
        files = resolve_route_files(s.demand.route_files, s.base_dir)
        given = read_route_files(
            files, net_path, _option_files(s, "additional-files"), s.duration_s
        )
    _check_planned(s, network, given)
    try:
        vehicles = plan_vehicles(s.demand, s.drivers, s.duration_s, network, s.seeds, given)
    except ValueError as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise ScenarioError(f"drivers.aggressive_count: {exc}") from None
    if not vehicles and not any(k == "route-files" for k in s.sumo.options):
        raise ScenarioError(
            "demand.veh_per_hour: no vehicle is planned (every flow is 0 veh/h); "
            "give a flow > 0 or more time (duration_s)"
        )
    kept = s.signals == "keep" or isinstance(s.signals, list)  # some or all left as they are
    frozen = frozen_signals(net_path, s.duration_s + s.drain_s) if kept else {}
    prep = PreparedRun(
        s,
        net_path,
        network,
        vehicles,
        ssm,
        fcd,
        allow_option_override,
        extra,
        tuple(sorted(frozen.items())),
    )
    with tempfile.TemporaryDirectory(prefix="gameplan-sumo-check-") as tmp:
        check_options(prep.our_options(), prep.user_options(), Path(tmp), allow_option_override)
    return prep


def _check_planned(s: Scenario, network: NetworkModel, given: list) -> None:
    """Refuse a run that would plan more than MAX_PLANNED_VEHICLES, before planning any."""
    if s.demand.mode == "routes":
        check_planned_vehicles(len(given), "demand.route_files", "the given route files")
    elif s.demand.mode == "flow":
        per_hour = sum(approach_rates(s.demand, network).values())
        check_planned_vehicles(
            per_hour * s.duration_s / 3600.0,
            "demand.veh_per_hour",
            f"{per_hour:g} veh/h over all approaches for {s.duration_s:g} s",
        )


def _extra_files(s: Scenario) -> tuple[Path, ...]:
    """Route / additional files named in ``sumo.options`` (relative to the scenario's folder)."""
    return tuple(path for key in APPENDED for path in _option_files(s, key))


def _option_files(s: Scenario, key: str) -> list[Path]:
    """The files of one of the ``sumo.options`` ``route-files`` / ``additional-files``."""
    value = s.sumo.options.get(key)
    found = []
    for name in _extra_names(str(value)) if value is not None else []:
        path = Path(name).expanduser()
        if not path.is_absolute() and s.base_dir:
            path = Path(s.base_dir) / path
        if not path.is_file():
            raise ScenarioError(f"sumo.options.{key}: no such file {name!r}")
        found.append(path.resolve())
    return found


def _link_or_copy(source: Path, target: Path) -> None:
    """A hard link to a cached network build (large for a city; never changed in place)
    where the file system allows, else a copy (always for the user's own files)."""
    if cache_dir().resolve() in source.resolve().parents:
        try:
            os.link(source, target)
            return
        except OSError:
            pass
    shutil.copyfile(source, target)


def _extra_names(value: str) -> list[str]:
    """The files of a route-files / additional-files option beyond the run's own ones."""
    return [n.strip() for n in value.split(",") if n.strip() and n.strip() not in OWN_INPUTS]


#: Inputs every run has already; naming them in sumo.options adds nothing.
OWN_INPUTS = (ROUTES, ADDITIONAL)


def write_inputs(prep: PreparedRun, folder: Path, attach: bool = False) -> list[str]:
    """Copy the network (and extra files) in, write the routes, the edgeData additionals,
    the run's notes (into the console log) and ``replay-native-rules.sumocfg`` (plus ``attach.sumocfg`` with ``attach``, and
    ``watch-fcd.sumocfg`` with fcd); return the run's SUMO arguments (absolute paths)."""
    folder = Path(folder)
    for source in (prep.net_path, *prep.extra_files):
        write_atomic(folder / source.name, lambda p, src=source: _link_or_copy(src, p))
    speed_dev = prep.scenario.drivers.speed_dev
    write_atomic(folder / ROUTES, lambda p: write_routes(prep.vehicles, p, speed_dev))
    write_text(folder / ADDITIONAL, replay_additional_text())
    if prep.notes:  # the run's console log starts with them (SUMO's own lines follow)
        write_text(folder / CONSOLE_LOG, "".join(f"gameplan-sumo note: {n}\n" for n in prep.notes))
    write_text(folder / (REPLAY_PREFIX + ADDITIONAL), replay_additional_text(REPLAY_PREFIX))
    options = prep.sumo_options()
    save_config(replay_options(options), folder, REPLAY_CONFIG)
    if attach:
        save_config(options, folder, ATTACH_CONFIG)
    if prep.fcd:
        save_config(watch_options(options), folder, WATCH_CONFIG)
    return [
        item
        for key, value in absolute(options, folder.resolve()).items()
        for item in (f"--{key}", value)
    ]
