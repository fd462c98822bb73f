"""SUMO behind one small interface: libsumo (in-process, default) or TraCI (a SUMO process).

libsumo and traci expose the same domain API (``vehicle``, ``simulation``, ``edge``, ...),
so a backend holds ``api``: the libsumo module or a ``traci.Connection``. Reading the
state of all vehicles is the backend's business: plain getters with libsumo (measured
fastest there), subscriptions with TraCI (essential there, one call is ~150 us).
"""

from __future__ import annotations

import contextlib
import io
import itertools
import subprocess
from typing import Any, Protocol

import numpy as np

from .observation import Snapshot
from .sumo_tools import binary


class SumoStartError(RuntimeError):
    """SUMO refused to start (bad option, unreadable file); the message says why."""


class Backend(Protocol):
    """What the runner needs of a SUMO connection."""

    name: str
    #: libsumo module or traci.Connection (the same domain API).
    api: Any

    def start(self, sumo_args: list[str], gui: bool = False) -> None: ...
    def step(self) -> None: ...
    def time_s(self) -> float: ...
    def snapshot(self, with_routes: bool = True) -> Snapshot: ...
    def close(self) -> None: ...


def _snapshot_from_rows(time_s: float, ids: list[str], rows: list[tuple]) -> Snapshot:
    """rows: (x, y, speed, angle, lane, lane_pos, next_edge) per vehicle, aligned with ``ids``."""
    if not ids:
        return Snapshot.empty(time_s)
    x, y, speed, angle, lane, pos, nxt = zip(*rows, strict=True)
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
    )


class _Routes:
    """Each vehicle's route, read once when it is first seen (routes do not change here)."""

    def __init__(self, api: Any) -> None:
        self.api = api
        self._routes: dict[str, tuple[str, ...]] = {}

    def next_edge(self, vid: str, route_index: int) -> str:
        route = self._routes.get(vid)
        if route is None:
            route = self._routes[vid] = tuple(self.api.vehicle.getRoute(vid))
        return route[route_index + 1] if 0 <= route_index < len(route) - 1 else ""

    def forget(self, ids: Any) -> None:
        for vid in ids:
            self._routes.pop(vid, None)


class LibsumoBackend:
    """In-process SUMO. One simulation per process (libsumo is not thread-safe)."""

    name = "libsumo"

    def __init__(self) -> None:
        import libsumo

        self.api = libsumo

    def start(self, sumo_args: list[str], gui: bool = False) -> None:
        if gui:
            raise SumoStartError("--gui needs the traci backend (sumo-gui runs as its own process)")
        try:
            self.api.start([binary("sumo"), *sumo_args])
        except self.api.TraCIException as exc:
            raise SumoStartError(f"SUMO did not start: {exc}") from None
        self._routes = _Routes(self.api)

    def step(self) -> None:
        self.api.simulationStep()
        self._routes.forget(self.api.simulation.getArrivedIDList())

    def time_s(self) -> float:
        return self.api.simulation.getTime()

    def snapshot(self, with_routes: bool = True) -> Snapshot:
        """All vehicles; ``next_edge`` is read only ``with_routes`` (one more call each)."""
        v = self.api.vehicle
        ids = list(v.getIDList())
        nxt = self._routes.next_edge
        rows = [
            (
                *v.getPosition(i),
                v.getSpeed(i),
                v.getAngle(i),
                v.getLaneID(i),
                v.getLanePosition(i),
                nxt(i, v.getRouteIndex(i)) if with_routes else "",
            )
            for i in ids
        ]
        return _snapshot_from_rows(self.time_s(), ids, rows)

    def close(self) -> None:
        with contextlib.suppress(Exception):  # closing a simulation that failed to start
            self.api.close()


class TraciBackend:
    """SUMO in its own process over TraCI: started here, or attached to (``--attach PORT``)."""

    name = "traci"
    _labels = itertools.count()

    def __init__(self, attach_port: int | None = None, connect_retries: int = 60) -> None:
        import traci
        import traci.constants as tc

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
        self.api: Any = None

    def start(self, sumo_args: list[str], gui: bool = False) -> None:
        t = self._traci
        try:
            if self._attach_port is not None:
                self.api = t.connect(
                    port=self._attach_port, numRetries=self._retries, label=self._label
                )
            else:
                cmd = [binary("sumo-gui" if gui else "sumo"), *sumo_args]
                if gui:
                    cmd += ["--start", "--quit-on-end"]
                with contextlib.redirect_stdout(io.StringIO()):  # traci prints its retries
                    t.start(cmd, label=self._label, doSwitch=False, stdout=subprocess.DEVNULL)
                self.api = t.getConnection(self._label)
        except (t.TraCIException, t.FatalTraCIError) as exc:
            raise SumoStartError(f"SUMO did not start or could not be reached: {exc}") from None
        self._routes = _Routes(self.api)
        self._subscribe(self.api.vehicle.getIDList())

    def _subscribe(self, ids: Any) -> None:
        for vid in ids:
            self.api.vehicle.subscribe(vid, self._vars)

    def step(self) -> None:
        self.api.simulationStep()
        self._subscribe(self.api.simulation.getDepartedIDList())
        self._routes.forget(self.api.simulation.getArrivedIDList())

    def time_s(self) -> float:
        return self.api.simulation.getTime()

    def snapshot(self, with_routes: bool = True) -> Snapshot:
        results = self.api.vehicle.getAllSubscriptionResults()
        ids = sorted(results, key=self._order_key())
        p, s, a, ln, lp, ri = self._vars
        nxt = self._routes.next_edge
        rows = [
            (
                *results[i][p],
                results[i][s],
                results[i][a],
                results[i][ln],
                results[i][lp],
                nxt(i, results[i][ri]) if with_routes else "",
            )
            for i in ids
        ]
        return _snapshot_from_rows(self.time_s(), ids, rows)

    def _order_key(self):
        # the same vehicle order as libsumo's getIDList (insertion order), so both
        # backends give identical snapshots
        order = {vid: k for k, vid in enumerate(self.api.vehicle.getIDList())}
        return order.__getitem__

    def close(self) -> None:
        if self.api is not None:
            with contextlib.suppress(Exception):  # the SUMO process may already be gone
                self.api.close()
            self.api = None


def make_backend(name: str, attach_port: int | None = None) -> Backend:
    if attach_port is not None and name != "traci":
        raise SumoStartError("--attach needs --backend traci")
    if name == "libsumo":
        return LibsumoBackend()
    if name == "traci":
        return TraciBackend(attach_port)
    raise SumoStartError(f"unknown backend {name!r} (libsumo or traci)")


#: Duration of a controller hold [s]: until released.
HOLD_DURATION_S = 1.0e6


def _release(api: Any, vehicle: str) -> None:
    """Resume a vehicle waiting at its hold; one still driving up to it has the pending
    stop removed instead."""
    try:
        api.vehicle.resume(vehicle)
    except Exception:  # noqa: BLE001 - not stopped yet (libsumo and traci raise different types)
        api.vehicle.replaceStop(vehicle, 0, "")


def apply_commands(api: Any, commands: list) -> list[tuple[object, str]]:
    """Carry out controller commands; returns (command, error) for those SUMO refused
    (e.g. a stop "too close to brake"), so the controller can be told."""
    from .controller import HoldAtStopLine, Release, SetJunctionRisk, SetSpeed, SetSpeedMode

    refused = []
    for cmd in commands:
        try:
            if isinstance(cmd, HoldAtStopLine):
                api.vehicle.setStop(
                    cmd.vehicle,
                    cmd.edge,
                    pos=cmd.pos_m,
                    laneIndex=cmd.lane_index,
                    duration=HOLD_DURATION_S,
                )
            elif isinstance(cmd, Release):
                _release(api, cmd.vehicle)
            elif isinstance(cmd, SetSpeed):
                api.vehicle.setSpeed(cmd.vehicle, cmd.speed_m_s)
            elif isinstance(cmd, SetSpeedMode):
                api.vehicle.setSpeedMode(cmd.vehicle, int(cmd.mode))
            elif isinstance(cmd, SetJunctionRisk):
                t = api.vehicletype
                t.setParameter(
                    cmd.vtype, "junctionModel.jmIgnoreFoeProb", f"{cmd.ignore_foe_prob:g}"
                )
                t.setParameter(
                    cmd.vtype,
                    "junctionModel.jmIgnoreJunctionFoeProb",
                    f"{cmd.ignore_junction_foe_prob:g}",
                )
                api.vehicle.setImpatience(cmd.vehicle, cmd.impatience)
            else:
                raise TypeError(f"not a controller command: {cmd!r}")
        except TypeError:
            raise
        except Exception as exc:  # noqa: BLE001 - libsumo and traci raise different types
            refused.append((cmd, str(exc)))
    return refused
