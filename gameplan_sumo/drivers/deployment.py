"""Partial deployment: vehicles the controller sees but cannot command.

A share of vehicles (``drivers.commandable_share``) has no connection to the controller:
its sensors see them as any other, but what it tells them never reaches them, so they
drive by SUMO's rules with their own junction risk. Their commands are withheld where the
run applies commands and reported back to the controller as refused, so it treats them as
uncontrolled arrivals, as it does a vehicle whose hold SUMO refused.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ..model.commands import Command, CommandRefused
from .demand import PlannedVehicle

#: The reason a withheld command is reported with.
NOT_COMMANDABLE = "not commandable (partial deployment: drivers.commandable_share)"


@dataclass(frozen=True)
class Deployment:
    """Which vehicles the controller cannot command (by id)."""

    uncommandable: frozenset[str] = frozenset()

    @classmethod
    def of(cls, vehicles: Iterable[PlannedVehicle]) -> Deployment:
        """From a run's planned vehicles (a vehicle without a simulated driver is commandable)."""
        return cls(
            frozenset(v.id for v in vehicles if v.driver is not None and not v.driver.commandable)
        )

    def split(self, commands: Sequence[Command]) -> tuple[list[Command], list[CommandRefused]]:
        """The commands that reach their vehicles, and the withheld ones as refusals."""
        if not self.uncommandable:
            return list(commands), []
        kept, withheld = [], []
        for c in commands:
            if c.vehicle in self.uncommandable:
                withheld.append(CommandRefused(c, NOT_COMMANDABLE))
            else:
                kept.append(c)
        return kept, withheld
