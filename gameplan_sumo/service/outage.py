"""What a run records about its decision service: how often it could not be reached, and
for how long (the run goes on without it and registers its area again when it is back)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable


@dataclass(frozen=True)
class ServiceOutage:
    """A ``run --decision-service`` run's record (keys of ``summary.json``)."""

    #: Times the service became unreachable (connection lost, refused, or the area gone).
    service_outages: int
    #: Simulation steps decided without the service (no commands: holds stay as they were).
    service_steps_without: int
    #: Wall time without the service [s].
    service_outage_s: float
    #: Times the run registered its area again (after a restart or a lost lease).
    service_reregistrations: int


@runtime_checkable
class ReportsOutage(Protocol):
    def outage(self) -> ServiceOutage: ...
