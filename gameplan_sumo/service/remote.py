"""The simulation's side of the decision service: a controller that asks a remote service.

``gameplan-sumo run … --decision-service URL`` passes :class:`ServiceControllerFactory` to the
run loop as its ``make_controller``. The factory creates an area of its own (a unique id, the
run's explicit junction model, settings and seed) and keeps the area's key; the controller
posts each step's snapshot as a ``complete`` observation batch and hands back the answer's
commands as the package's own command objects. It mirrors the answer's turn orders, holds
and events, so the simulated drivers and the evaluation see it as they see the in-process
:class:`~gameplan_sumo.control.turns.TurnController`.

When the service cannot be reached (or has lost the area: restarted, lease ended) the
session retries with backoff for ``retry_s``, registers the area again and carries on;
past that the step goes without the service (no commands) and later steps try again now
and then. The run's summary records the outage (:class:`ServiceOutage`). The factory's
:meth:`~ServiceControllerFactory.close` deletes the run's areas.
"""

from __future__ import annotations

import dataclasses
import secrets
import time
import weakref

from ..control import StrategyContext
from ..control.events import ControllerEvents
from ..model.commands import Command
from ..model.network import NetworkModel
from ..model.seeds import SeedPlan
from ..model.snapshot import Snapshot
from .client import ServiceCallError, ServiceClient, ServiceUnreachable, refusal
from .outage import ServiceOutage
from .wire import (
    auction_from_json,
    command_from_json,
    entry_from_json,
    junction_to_json,
    release_from_json,
    snapshot_to_vehicles,
)

#: First and longest wait between retries [s].
BACKOFF_S = (0.05, 1.0)


class AreaSession:
    """One area on the service: created, posted to with retries, created again when lost."""

    def __init__(self, client: ServiceClient, registration: dict, retry_s: float = 10.0):
        self.client, self.registration, self.retry_s = client, registration, retry_s
        self.area: str = registration["area"]
        self.key: str | None = None
        self.outages = self.steps_without = self.reregistrations = 0
        self.outage_s = 0.0
        self._down_since: float | None = None
        self._next_try = 0.0
        self._wait = BACKOFF_S[0]

    def create(self) -> None:
        answer = self.client.post("/v1/areas", self.registration)
        self.area, self.key = answer["area"], answer["key"]

    def post(self, path: str, body: dict) -> dict | None:
        """The service's answer (after retries, re-creating a lost area), or None when it
        stays unreachable (recorded as an outage). Other refusals raise ServiceCallError."""
        now = time.monotonic()
        if self._down_since is not None and now < self._next_try:
            self.steps_without += 1
            return None
        deadline = now + (self.retry_s if self._down_since is None else 0.0)
        while True:
            try:
                status, answer, headers = self.client.call("POST", path, body, self.key)
                if status == 404 and answer.get("field") == "area":
                    self._lost()
                    self.create()
                    self.reregistrations += 1
                    continue
                if status == 503:
                    raise ServiceUnreachable(f"busy: {answer.get('detail', '')}")
                if status >= 300:
                    raise refusal(self.client.url, "POST", path, status, answer)
                self._back()
                return answer
            except ServiceUnreachable:
                self._lost()
                if time.monotonic() + self._wait > deadline:
                    break
                time.sleep(self._wait)
                self._wait = min(2 * self._wait, BACKOFF_S[1])
        self._next_try = time.monotonic() + self._wait
        self.steps_without += 1
        return None

    def _lost(self) -> None:
        if self._down_since is None:
            self._down_since = time.monotonic()
            self.outages += 1

    def _back(self) -> None:
        if self._down_since is not None:
            self.outage_s += time.monotonic() - self._down_since
            self._down_since = None
        self._wait = BACKOFF_S[0]

    def outage(self) -> ServiceOutage:
        down = time.monotonic() - self._down_since if self._down_since is not None else 0.0
        return ServiceOutage(
            self.outages, self.steps_without, round(self.outage_s + down, 3), self.reregistrations
        )

    def delete(self) -> None:
        """Drop the area (best effort: a service that is gone has dropped it already)."""
        try:
            if self.key is not None:
                self.client.call("DELETE", f"/v1/areas/{self.area}", key=self.key)
        except ServiceUnreachable:
            pass
        finally:
            self.key = None
            self.client.close()


class RemoteTurnController:
    """A turn controller whose decisions come from the service (``TurnOrderControl``)."""

    def __init__(self, session: AreaSession, network: NetworkModel) -> None:
        self.session, self.network = session, network
        self.events = ControllerEvents()
        self.controlled_lanes = frozenset(
            lane for j in network.junctions.values() for lane in j.incoming_lanes
        )
        self._state: dict[str, dict] = {}

    @property
    def junction_ids(self) -> tuple[str, ...]:
        return tuple(self.network.junctions)

    def outage(self) -> ServiceOutage:
        return self.session.outage()

    def decide(self, snapshot: Snapshot) -> list[Command]:
        answer = self.session.post(
            "/v1/observations",
            {
                "area": self.session.area,
                "time_s": snapshot.time_s,
                "complete": True,
                "vehicles": snapshot_to_vehicles(snapshot),
            },
        )
        if answer is None:  # no service: nothing changes (holds stay, orders as last told)
            return []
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
        report = {
            "area": self.session.area,
            "junction": junction,
            "vehicle": vehicle,
            "link": link,
            "time_s": now_s,
        }
        try:
            answer = self.session.post("/v1/defections", report)
        except ServiceCallError as exc:
            if exc.code != "not-found":  # re-created since: it never saw the vehicle
                raise
            return
        if answer is not None:
            self._state[junction] = answer["state"]
            self.events.entries += [entry_from_json(e) for e in answer["entries"]]


def registration_for(strategy: str, context: StrategyContext, seed: int, area: str) -> dict:
    """The registration of a run's junctions: its explicit model, settings and seed."""
    profile = context.profile_context
    return {
        "area": area,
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
    """``make_controller`` for the run loop: the strategy's controller, on the service, in
    an area of the run's own (``run-<random>``); :meth:`close` deletes it."""

    def __init__(
        self, url: str, seed: int, token: str | None = None, retry_s: float = 10.0
    ) -> None:
        self.url, self.seed, self.token, self.retry_s = url, seed, token, retry_s
        self.sessions: list[AreaSession] = []

    def __call__(self, strategy: str, context: StrategyContext) -> RemoteTurnController | None:
        if strategy == "sumo":
            return None  # SUMO's own right of way: nothing to ask
        expected = SeedPlan(self.seed).rng("control").bit_generator.state
        if context.rng.bit_generator.state != expected:
            raise ValueError(
                "the run's control stream is not seed "
                f"{self.seed}'s: the service would draw other numbers"
            )
        area = f"run-{secrets.token_hex(6)}"
        session = AreaSession(
            ServiceClient(self.url, self.token),
            registration_for(strategy, context, self.seed, area),
            self.retry_s,
        )
        session.create()
        self.sessions.append(session)
        controller = RemoteTurnController(session, context.network)
        weakref.finalize(controller, session.client.close)
        return controller

    def close(self) -> None:
        """Delete every area this factory created (call when the run is over)."""
        for session in self.sessions:
            session.delete()
        self.sessions.clear()
