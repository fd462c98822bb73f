"""Areas in worker processes (``area_processes: true``): each area's controller lives in a
process of its own, so a heavy area's work (reading its batches, its profile's steps) never
holds the interpreter that other areas' requests need. The service process keeps the
owners, leases and metrics; :class:`AreaProcess` stands for the area there, with the same
methods the API calls on an in-process :class:`~gameplan_sumo.service.state.Area`, and a
mirror of what the API shows of it (its clock, tracked vehicles, failure)."""

from __future__ import annotations

import asyncio
import logging
import multiprocessing
import os

from .building import NetworkReader, build_area
from .errors import ServiceError
from .schema import DefectionReport, Registration
from .settings import ServiceSettings
from .warmup import warm_up

log = logging.getLogger("gameplan_sumo.service")
#: Seconds to wait for a new worker to build its area.
START_S = 60.0
#: A worker whose batches reach this many vehicles lowers its own CPU priority by
#: ``HEAVY_NICE`` (once): on a busy machine light areas then get the cores first.
HEAVY_VEHICLES = 500
HEAVY_NICE = 10


def _worker(conn, settings_json: str, reg_json: str, area_id: str, reader) -> None:
    """The worker process: build the area, then answer calls until the pipe closes."""
    settings = ServiceSettings.model_validate_json(settings_json)
    try:
        area = build_area(Registration.model_validate_json(reg_json), area_id, settings, reader)
    except ServiceError as exc:
        conn.send(("error", (exc.status, exc.field, exc.message, exc.code)))
        return
    warm_up()  # its first decision then pays no deferred import
    lanes = {jid: list(j.incoming_lanes) for jid, j in area.junctions.items()}
    conn.send(("ok", lanes))
    niced = False
    while True:
        try:
            op, args = conn.recv()
        except (EOFError, OSError):
            return
        try:
            if op == "observe":
                result = area.observe_body(*args)
                if not niced and result[1] >= HEAVY_VEHICLES and hasattr(os, "nice"):
                    os.nice(HEAVY_NICE)
                    niced = True
            elif op == "defect":
                result = area.defect(DefectionReport.model_validate_json(args[0]))
            else:
                result = area.read_junction(*args)
            conn.send(("ok", result, len(area.vehicles), area.last_time_s, area.failed))
        except ServiceError as exc:
            status = (exc.status, exc.field, exc.message, exc.code)
            conn.send(("error", status, len(area.vehicles), area.last_time_s, area.failed))
        except Exception:  # a read that failed (decisions fail their area in ``state``)
            log.exception("area %r: %s failed", area_id, op)
            status = (500, "area", "the service failed (see its log)", "internal")
            conn.send(("error", status, len(area.vehicles), area.last_time_s, area.failed))


class _Junction:
    """What the service process knows of a worker's junction (its approaches)."""

    def __init__(self, incoming_lanes: list[str]) -> None:
        self.incoming_lanes = tuple(incoming_lanes)


class AreaProcess:
    """An area whose controller runs in a worker process."""

    def __init__(
        self, area_id: str, reg: Registration, settings: ServiceSettings, reader: NetworkReader
    ):
        self.id, self.strategy = area_id, reg.strategy
        context = multiprocessing.get_context("spawn")
        self.conn, child = context.Pipe()
        self.proc = context.Process(
            target=_worker,
            args=(child, settings.model_dump_json(), reg.model_dump_json(), area_id, reader),
            daemon=True,
        )
        self.proc.start()
        child.close()
        self.turn = asyncio.Lock()
        self._failed: str | None = None
        self.last_time_s: float | None = None
        self.vehicles: range = range(0)  # stands for the tracked vehicles (their count)
        if not self.conn.poll(START_S):
            self.close()
            raise ServiceError(500, "area", "its worker process did not start", "internal")
        reply = self.conn.recv()
        if reply[0] == "error":
            self.close()
            raise ServiceError(*reply[1])
        self.junctions = {jid: _Junction(lanes) for jid, lanes in reply[1].items()}

    @property
    def failed(self) -> str | None:
        """Why the area failed (its controller raised, or its worker ended); None if not."""
        if self._failed is None and not self.proc.is_alive():
            self._failed = "failed: its worker process ended"
            log.error("area %r: its worker ended (exit code %s)", self.id, self.proc.exitcode)
        return self._failed

    def _call(self, op: str, *args):
        if self.failed and op != "junction":
            raise ServiceError(
                409, "area", f"{self.id!r} {self.failed}; its owner may reset it", "area-failed"
            )
        try:
            self.conn.send((op, args))
            kind, payload, tracked, self.last_time_s, failed = self.conn.recv()
        except (EOFError, OSError):
            self.proc.join(1)
            if self.failed is None:  # the pipe broke while the worker lives on
                self._failed = "failed: its worker does not answer"
            raise ServiceError(
                500, "area", "the area's worker ended; it is marked failed"
            ) from None
        self.vehicles, self._failed = range(tracked), failed
        if kind == "error":
            raise ServiceError(*payload)
        return payload

    def observe_body(self, body: bytes, max_vehicles: int) -> tuple[dict, int]:
        return self._call("observe", body, max_vehicles)

    def defect(self, report: DefectionReport) -> dict:
        return self._call("defect", report.model_dump_json())

    def read_junction(self, jid: str, vehicle: str | None = None) -> dict:
        return self._call("junction", jid, vehicle)

    def close(self) -> None:
        self.conn.close()
        if self.proc.is_alive():
            self.proc.terminate()
        self.proc.join(5)
