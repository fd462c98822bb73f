"""The simulation's side of the decision service: a controller that asks a remote service.

``gameplan-sumo run … --decision-service URL`` passes :class:`ServiceControllerFactory` to the
run loop as its ``make_controller``. The factory registers the run's junctions (the explicit
model the run read from its ``.net.xml``, its settings and seed); the controller it returns
posts each step's snapshot as a ``complete`` observation batch and hands back the answer's
commands as the package's own command objects. It also mirrors the answer's turn orders,
holds and events, so the simulated drivers and the evaluation see it as they see the
in-process :class:`~gameplan_sumo.control.turns.TurnController`.

Standard library only (``http.client``, one keep-alive connection).
"""

from __future__ import annotations

import dataclasses
import http.client
import json
import os
import weakref
from urllib.parse import urlsplit

from ..control import StrategyContext
from ..control.events import ControllerEvents
from ..model.commands import Command
from ..model.network import NetworkModel
from ..model.seeds import SeedPlan
from ..model.snapshot import Snapshot
from .wire import (
    auction_from_json,
    command_from_json,
    entry_from_json,
    junction_to_json,
    release_from_json,
    snapshot_to_vehicles,
)

#: Environment variable holding the bearer token for a service started with --token-file.
TOKEN_ENV = "GAMEPLAN_SUMO_SERVICE_TOKEN"
_RETRYABLE = (http.client.RemoteDisconnected, BrokenPipeError, ConnectionResetError)


class ServiceCallError(RuntimeError):
    """The service refused a request (its status and message) or could not be reached."""


class ServiceClient:
    """JSON over one persistent HTTP connection to the service at ``url``."""

    def __init__(self, url: str, token: str | None = None, timeout_s: float = 30.0) -> None:
        parts = urlsplit(url)
        if parts.scheme != "http" or not parts.hostname:
            raise ValueError(f"decision service URL must be http://HOST:PORT, got {url!r}")
        self.host, self.port = parts.hostname, parts.port or 80
        self.prefix = parts.path.rstrip("/")
        self.timeout_s = timeout_s
        token = token if token is not None else os.environ.get(TOKEN_ENV)
        self.headers = {"Content-Type": "application/json"}
        if token:
            self.headers["Authorization"] = f"Bearer {token}"
        self._conn: http.client.HTTPConnection | None = None

    def _connection(self) -> http.client.HTTPConnection:
        if self._conn is None:
            self._conn = http.client.HTTPConnection(self.host, self.port, timeout=self.timeout_s)
        return self._conn

    def call(self, method: str, path: str, body: dict | None = None) -> tuple[int, dict]:
        """(status, decoded JSON); reconnects once if the server had closed an idle connection."""
        data = json.dumps(body).encode() if body is not None else None
        for attempt in (0, 1):
            conn = self._connection()
            try:
                conn.request(method, self.prefix + path, body=data, headers=self.headers)
                response = conn.getresponse()
                raw = response.read()
                break
            except _RETRYABLE:
                self.close()
                if attempt:
                    raise
            except OSError as exc:
                self.close()
                raise ServiceCallError(f"decision service {self.host}:{self.port}: {exc}") from exc
        try:
            decoded = json.loads(raw) if raw else {}
        except ValueError:
            decoded = {"error": raw[:200].decode(errors="replace")}
        return response.status, decoded

    def post(self, path: str, body: dict) -> dict:
        status, answer = self.call("POST", path, body)
        if status >= 300:
            raise ServiceCallError(f"POST {path}: {status} {answer.get('error', answer)}")
        return answer

    def close(self) -> None:
        if self._conn is not None:
            self._conn.close()
            self._conn = None


class RemoteTurnController:
    """A turn controller whose decisions come from the service (``TurnOrderControl``)."""

    def __init__(self, client: ServiceClient, area: str, network: NetworkModel) -> None:
        self.client, self.area, self.network = client, area, network
        # the run loop has no end-of-run hook: close the connection with the controller
        weakref.finalize(self, client.close)
        self.events = ControllerEvents()
        self.controlled_lanes = frozenset(
            lane for j in network.junctions.values() for lane in j.incoming_lanes
        )
        self._state: dict[str, dict] = {}

    @property
    def junction_ids(self) -> tuple[str, ...]:
        return tuple(self.network.junctions)

    def decide(self, snapshot: Snapshot) -> list[Command]:
        answer = self.client.post(
            "/v1/observations",
            {
                "area": self.area,
                "time_s": snapshot.time_s,
                "complete": True,
                "vehicles": snapshot_to_vehicles(snapshot),
            },
        )
        self._state = answer["junctions"]
        self.events.auctions += [auction_from_json(a) for a in answer["auctions"]]
        self.events.releases += [release_from_json(r) for r in answer["releases"]]
        self.events.entries += [entry_from_json(e) for e in answer["entries"]]
        return [command_from_json(c) for c in answer["commands"]]

    def turn_order(self, junction: str) -> tuple[str, ...]:
        return tuple(self._state.get(junction, {}).get("turn_order", ()))

    def held_agents(self, junction: str) -> list[str]:
        return list(self._state.get(junction, {}).get("held_agents", ()))

    def auction_of(self, junction: str) -> int:
        return int(self._state.get(junction, {}).get("auction_id", -1))

    def movement(self, junction: str, lane: str, next_edge: str) -> int | None:
        link = self.network.junctions[junction].link_for(lane, next_edge)
        return link.index if link else None

    def note_defection(self, vehicle: str, junction: str, link: int | None, now_s: float) -> None:
        answer = self.client.post(
            "/v1/defections",
            {
                "area": self.area,
                "junction": junction,
                "vehicle": vehicle,
                "link": link,
                "time_s": now_s,
            },
        )
        self._state[junction] = answer["state"]
        self.events.entries += [entry_from_json(e) for e in answer["entries"]]


def registration_for(strategy: str, context: StrategyContext, seed: int, area: str) -> dict:
    """The registration of a run's junctions: its explicit model, settings and seed."""
    profile = context.profile_context
    return {
        "area": area,
        "replace": True,
        "strategy": strategy,
        "seed": seed,
        "step_length_s": profile.step_length_s,
        "concurrent": context.concurrent,
        "control": dataclasses.asdict(context.control),
        "behavior": dataclasses.asdict(context.behavior),
        "junctions": [junction_to_json(j) for j in context.network.junctions.values()],
        "lane_speed_m_s": dict(profile.lane_speed_m_s),
    }


class ServiceControllerFactory:
    """``make_controller`` for the run loop: the strategy's controller, on the service."""

    def __init__(
        self, url: str, seed: int, area: str = "sumo-run", token: str | None = None
    ) -> None:
        self.url, self.seed, self.area, self.token = url, seed, area, token

    def __call__(self, strategy: str, context: StrategyContext) -> RemoteTurnController | None:
        if strategy == "sumo":
            return None  # SUMO's own right of way: nothing to ask
        expected = SeedPlan(self.seed).rng("control").bit_generator.state
        if context.rng.bit_generator.state != expected:
            raise ValueError(
                "the run's control stream is not seed "
                f"{self.seed}'s: the service would draw other numbers"
            )
        client = ServiceClient(self.url, self.token)
        answer = client.post(
            "/v1/junctions", registration_for(strategy, context, self.seed, self.area)
        )
        return RemoteTurnController(client, answer["area"], context.network)
