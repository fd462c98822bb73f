"""SUMO behind one small interface: libsumo (in-process, default) or TraCI (a SUMO process).

The runner talks only to :class:`Backend`: start, step, read a snapshot, apply commands,
set speed limits, ask whether vehicles are still expected. libsumo and traci expose the
same domain API (``vehicle``, ``simulation``, ``edge``, ...), so both backends share
:class:`_SumoApi`, which holds the libsumo module or a ``traci.Connection`` privately.
Reading the state of all vehicles is the backend's business: plain getters with libsumo
(measured fastest there), subscriptions with TraCI (essential there, one call is ~150 us).
A command SUMO refuses comes back as a :class:`CommandRefused`, never as a swallowed error.
"""

from __future__ import annotations

import contextlib
import functools
import io
import itertools
import subprocess
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Protocol

import libsumo
import numpy as np
import traci
import traci.constants as tc

from ..model.commands import (
    Command,
    CommandRefused,
    HoldAtStopLine,
    Release,
    SetJunctionRisk,
    SetSpeed,
    SetSpeedFactor,
    SetSpeedMode,
)
from ..model.snapshot import Snapshot
from .binaries import binary
from .errors import SumoStartError

#: Duration of a controller hold [s]: until released.
HOLD_DURATION_S = 1.0e6


class Backend(Protocol):
    """What the runner needs of a SUMO connection."""

    name: str

    def start(self, sumo_args: list[str], gui: bool = False) -> None: ...
    def step(self) -> None: ...
    def time_s(self) -> float: ...
    def snapshot(self, with_routes: bool = True) -> Snapshot: ...
    def apply(self, commands: Sequence[Command]) -> list[CommandRefused]:
        """Carry out ``commands`` in order; return the ones SUMO refused."""
        ...

    def set_speed_limit(self, edges: Iterable[str], speed_m_s: float) -> None: ...
    def vehicles_expected(self) -> int:
        """Vehicles still running or yet to depart (0: the simulation has nothing left)."""
        ...

    def close(self) -> None: ...


class _SumoApi:
    """Commands and queries that libsumo and TraCI share (one domain API, held in ``_api``)."""

    _api: Any
    #: The exception type SUMO raises for a command it refuses.
    _refusal: type[Exception]

    def apply(self, commands: Sequence[Command]) -> list[CommandRefused]:
        refused = []
        for cmd in _without_moot_holds(commands):
            handler = self._handlers.get(type(cmd))
            if handler is None:
                raise TypeError(f"not a vehicle command: {cmd!r}")
            try:
                handler(cmd)
            except self._refusal as exc:
                refused.append(CommandRefused(cmd, str(exc)))
        return refused

    @functools.cached_property
    def _handlers(self) -> dict[type, Callable[[Any], None]]:
        return {
            HoldAtStopLine: self._hold,
            Release: self._release,
            SetSpeed: lambda c: self._api.vehicle.setSpeed(c.vehicle, c.speed_m_s),
            SetSpeedMode: lambda c: self._api.vehicle.setSpeedMode(c.vehicle, int(c.mode)),
            SetJunctionRisk: self._junction_risk,
            SetSpeedFactor: lambda c: self._api.vehicle.setSpeedFactor(c.vehicle, c.factor),
        }

    def _hold(self, cmd: HoldAtStopLine) -> None:
        self._api.vehicle.setStop(
            cmd.vehicle, cmd.edge, pos=cmd.pos_m, laneIndex=cmd.lane_index, duration=HOLD_DURATION_S
        )

    def _release(self, cmd: Release) -> None:
        """Resume a vehicle waiting at its hold; one still driving up to it has the pending
        stop removed instead. The hold is found among the vehicle's stops by its duration
        (a bus keeps its own stops)."""
        vehicle = self._api.vehicle
        stops = vehicle.getStops(cmd.vehicle, 8)
        ours = [k for k, st in enumerate(stops) if st.duration >= HOLD_DURATION_S * 0.999]
        if not ours:
            return  # nothing of ours left (SUMO dropped it, or it was never placed)
        k = ours[0]
        if k == 0 and vehicle.isStopped(cmd.vehicle):
            vehicle.resume(cmd.vehicle)
        else:
            vehicle.replaceStop(cmd.vehicle, k, "")

    def _junction_risk(self, cmd: SetJunctionRisk) -> None:
        t = self._api.vehicletype
        t.setParameter(cmd.vtype, "junctionModel.jmIgnoreFoeProb", f"{cmd.ignore_foe_prob:g}")
        t.setParameter(
            cmd.vtype,
            "junctionModel.jmIgnoreJunctionFoeProb",
            f"{cmd.ignore_junction_foe_prob:g}",
        )
        self._api.vehicle.setImpatience(cmd.vehicle, cmd.impatience)

    def set_speed_limit(self, edges: Iterable[str], speed_m_s: float) -> None:
        for edge in edges:
            self._api.edge.setMaxSpeed(edge, speed_m_s)

    def vehicles_expected(self) -> int:
        return int(self._api.simulation.getMinExpectedNumber())

    def time_s(self) -> float:
        return self._api.simulation.getTime()


def _without_moot_holds(commands: Sequence[Command]) -> Sequence[Command]:
    """A vehicle held and released in the same batch (first seen with its way clear) needs
    neither: SUMO would refuse a hold it is too close to brake for, and then the release."""
    held = {c.vehicle for c in commands if isinstance(c, HoldAtStopLine)}
    moot = held and held & {c.vehicle for c in commands if isinstance(c, Release)}
    if not moot:
        return commands
    return [
        c for c in commands if not (isinstance(c, HoldAtStopLine | Release) and c.vehicle in moot)
    ]


def _snapshot_from_rows(time_s: float, ids: list[str], rows: list[tuple]) -> Snapshot:
    """rows: (x, y, speed, angle, lane, lane_pos, next_edge, after_next_edge, length) per
    vehicle, aligned with ``ids``."""
    if not ids:
        return Snapshot.empty(time_s)
    x, y, speed, angle, lane, pos, nxt, after, length = zip(*rows, strict=True)
    return Snapshot(
        time_s,
        tuple(ids),
        np.asarray(x),
        np.asarray(y),
        np.asarray(speed),
        np.asarray(angle),
        tuple(lane),
        np.asarray(pos),
        tuple(nxt),
        tuple(after),
        np.asarray(length, dtype=float),
    )


class _Routes:
    """Each vehicle's route and length, read once when it is first seen (neither changes
    here)."""

    def __init__(self, api: Any) -> None:
        self._api = api
        self._routes: dict[str, tuple[str, ...]] = {}
        self._lengths: dict[str, float] = {}
        #: vehicle -> (lane, next edge, the edge after) when last read: on the same lane,
        #: the same edges ahead.
        self._on_lane: dict[str, tuple[str, str, str]] = {}

    def edges_ahead(self, ids: Sequence[str], lanes: Sequence[str]) -> list[tuple[str, str]]:
        """The next edge of each vehicle on its lane and the one after (its route index read
        only when it has changed lanes since the last call)."""
        out, known, route_index = [], self._on_lane, self._api.vehicle.getRouteIndex
        for vid, lane in zip(ids, lanes, strict=True):
            hit = known.get(vid)
            if hit is None or hit[0] != lane:
                hit = known[vid] = (lane, *self.ahead(vid, route_index(vid)))
            out.append(hit[1:])
        return out

    def ahead(self, vid: str, route_index: int) -> tuple[str, str]:
        """The edges after route position ``route_index`` of ``vid`` ('' past the end)."""
        route = self._routes.get(vid)
        if route is None:
            route = self._routes[vid] = tuple(self._api.vehicle.getRoute(vid))
        k = route_index + 1
        if not 0 < k < len(route):
            return "", ""
        return route[k], route[k + 1] if k + 1 < len(route) else ""

    def length(self, vid: str) -> float:
        found = self._lengths.get(vid)
        if found is None:
            found = self._lengths[vid] = float(self._api.vehicle.getLength(vid))
        return found

    def forget(self, ids: Any) -> None:
        for vid in ids:
            self._routes.pop(vid, None)
            self._lengths.pop(vid, None)
            self._on_lane.pop(vid, None)


class LibsumoBackend(_SumoApi):
    """In-process SUMO. One simulation per process (libsumo is not thread-safe)."""

    name = "libsumo"
    _refusal = libsumo.TraCIException

    def __init__(self) -> None:
        self._api = libsumo

    def start(self, sumo_args: list[str], gui: bool = False) -> None:
        if gui:
            raise SumoStartError("--gui needs the traci backend (sumo-gui runs as its own process)")
        try:
            self._api.start([binary("sumo"), *sumo_args])
        except self._api.TraCIException as exc:
            raise SumoStartError(f"SUMO did not start: {exc}") from None
        self._routes = _Routes(self._api)

    def step(self) -> None:
        self._api.simulationStep()
        self._routes.forget(self._api.simulation.getArrivedIDList())

    def snapshot(self, with_routes: bool = True) -> Snapshot:
        """All vehicles, one getter per variable over all of them (measured fastest with
        libsumo); ``next_edge`` only ``with_routes``."""
        v = self._api.vehicle
        ids = tuple(v.getIDList())
        if not ids:
            return Snapshot.empty(self.time_s())
        position, lane_pos = v.getPosition, v.getLanePosition
        xy = np.array([position(i) for i in ids], dtype=float).reshape(-1, 2)
        lanes = tuple(map(v.getLaneID, ids))
        ahead = self._routes.edges_ahead(ids, lanes) if with_routes else [("", "")] * len(ids)
        return Snapshot(
            self.time_s(),
            ids,
            xy[:, 0].copy(),
            xy[:, 1].copy(),
            np.array(list(map(v.getSpeed, ids)), dtype=float),
            np.array(list(map(v.getAngle, ids)), dtype=float),
            lanes,
            np.array([lane_pos(i) for i in ids], dtype=float),
            tuple(a[0] for a in ahead),
            tuple(a[1] for a in ahead),
            np.array(list(map(self._routes.length, ids)), dtype=float),
        )

    def close(self) -> None:
        with contextlib.suppress(Exception):  # closing a simulation that failed to start
            self._api.close()


class TraciBackend(_SumoApi):
    """SUMO in its own process over TraCI: started here, or attached to (``--attach PORT``)."""

    name = "traci"
    _labels = itertools.count()
    _refusal = traci.TraCIException

    def __init__(self, attach_port: int | None = None, connect_retries: int = 60) -> None:
        self._traci = traci
        self._vars = (
            tc.VAR_POSITION,
            tc.VAR_SPEED,
            tc.VAR_ANGLE,
            tc.VAR_LANE_ID,
            tc.VAR_LANEPOSITION,
            tc.VAR_ROUTE_INDEX,
        )
        self._attach_port = attach_port
        self._retries = connect_retries
        self._label = f"gameplan-sumo-{next(self._labels)}"
        self._api: Any = None

    def start(self, sumo_args: list[str], gui: bool = False) -> None:
        t = self._traci
        try:
            if self._attach_port is not None:
                self._api = t.connect(
                    port=self._attach_port, numRetries=self._retries, label=self._label
                )
            else:
                cmd = [binary("sumo-gui" if gui else "sumo"), *sumo_args]
                if gui:
                    cmd += ["--start", "--quit-on-end"]
                with contextlib.redirect_stdout(io.StringIO()):  # traci prints its retries
                    t.start(cmd, label=self._label, doSwitch=False, stdout=subprocess.DEVNULL)
                self._api = t.getConnection(self._label)
        except (t.TraCIException, t.FatalTraCIError) as exc:
            raise SumoStartError(f"SUMO did not start or could not be reached: {exc}") from None
        self._routes = _Routes(self._api)
        self._subscribe(self._api.vehicle.getIDList())

    def _subscribe(self, ids: Any) -> None:
        for vid in ids:
            self._api.vehicle.subscribe(vid, self._vars)

    def step(self) -> None:
        self._api.simulationStep()
        self._subscribe(self._api.simulation.getDepartedIDList())
        self._routes.forget(self._api.simulation.getArrivedIDList())

    def snapshot(self, with_routes: bool = True) -> Snapshot:
        results = self._api.vehicle.getAllSubscriptionResults()
        ids = sorted(results, key=self._order_key())
        p, s, a, ln, lp, ri = self._vars
        ahead, length = self._routes.ahead, self._routes.length
        rows = [
            (
                *results[i][p],
                results[i][s],
                results[i][a],
                results[i][ln],
                results[i][lp],
                *(ahead(i, results[i][ri]) if with_routes else ("", "")),
                length(i),
            )
            for i in ids
        ]
        return _snapshot_from_rows(self.time_s(), ids, rows)

    def _order_key(self):
        # the same vehicle order as libsumo's getIDList (insertion order), so both
        # backends give identical snapshots
        order = {vid: k for k, vid in enumerate(self._api.vehicle.getIDList())}
        return order.__getitem__

    def close(self) -> None:
        if self._api is not None:
            with contextlib.suppress(Exception):  # the SUMO process may already be gone
                self._api.close()
            self._api = None


def make_backend(name: str, attach_port: int | None = None) -> Backend:
    if attach_port is not None and name != "traci":
        raise SumoStartError("--attach needs --backend traci")
    if name == "libsumo":
        return LibsumoBackend()
    if name == "traci":
        return TraciBackend(attach_port)
    raise SumoStartError(f"unknown backend {name!r} (libsumo or traci)")
