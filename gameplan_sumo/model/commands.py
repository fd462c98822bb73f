"""What may be asked of a vehicle: plain command objects, carried out by a backend.

A controller returns these from what it saw in a :class:`~gameplan_sumo.model.snapshot.Snapshot`;
the SUMO adapter (or any other) applies them and reports each one it could not carry out as
a :class:`CommandRefused`. No command holds a connection, so the same decisions can be
applied to SUMO, another simulator or a roadside unit.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from enum import IntFlag


class SpeedMode(IntFlag):
    """Bits of SUMO's ``vehicle.setSpeedMode`` (TraCI docs, "speed mode")."""

    SAFE_SPEED = 1
    MAX_ACCEL = 2
    MAX_DECEL = 4
    RIGHT_OF_WAY = 8  # yield to approaching foes (outside the junction)
    RED_LIGHT_BRAKE = 16
    IGNORE_FOES_INSIDE_JUNCTION = 32  # set = drive through foes already on the junction

    @classmethod
    @functools.cache  # flag arithmetic is slow; these are asked for on every release
    def default(cls) -> SpeedMode:
        """SUMO's default, 31: every check on."""
        return (
            cls.SAFE_SPEED | cls.MAX_ACCEL | cls.MAX_DECEL | cls.RIGHT_OF_WAY | cls.RED_LIGHT_BRAKE
        )

    @classmethod
    @functools.cache  # flag arithmetic is slow; these are asked for on every release
    def released(cls) -> SpeedMode:
        """23: a vehicle the controller released goes regardless of approaching foes, but
        respects vehicles already inside the junction."""
        return cls.default() & ~cls.RIGHT_OF_WAY

    @classmethod
    @functools.cache  # flag arithmetic is slow; these are asked for on every release
    def defector(cls) -> SpeedMode:
        """55: a driver who breaks form also ignores vehicles inside the junction."""
        return cls.released() | cls.IGNORE_FOES_INSIDE_JUNCTION


@dataclass(frozen=True)
class HoldAtStopLine:
    """Stop ``vehicle`` on ``edge``/``lane_index`` at ``pos_m`` from the lane start, until released."""

    vehicle: str
    edge: str
    lane_index: int
    pos_m: float


@dataclass(frozen=True)
class Release:
    """Let a held vehicle go."""

    vehicle: str


@dataclass(frozen=True)
class SetSpeed:
    """Target speed [m/s]; a negative value hands speed control back to SUMO."""

    vehicle: str
    speed_m_s: float


@dataclass(frozen=True)
class SetSpeedMode:
    vehicle: str
    mode: SpeedMode


@dataclass(frozen=True)
class SetJunctionRisk:
    """Simulated-driver side only: a driver's junction-model risk taking, in its own vType
    (``jmIgnoreFoeProb``, ``jmIgnoreJunctionFoeProb``) and its impatience. A controller
    never sends this: it cannot change how a human drives."""

    vehicle: str
    vtype: str
    ignore_foe_prob: float
    ignore_junction_foe_prob: float
    impatience: float


@dataclass(frozen=True)
class SetSpeedFactor:
    """Simulated-driver side only: a driver's own speed factor (its desired speed over the
    limit), e.g. a strategic driver speeding on the approach. A controller never sends this."""

    vehicle: str
    factor: float


Command = HoldAtStopLine | Release | SetSpeed | SetSpeedMode | SetJunctionRisk | SetSpeedFactor


@dataclass(frozen=True)
class CommandRefused:
    """A command the simulator would not carry out (e.g. a stop "too close to brake")."""

    command: Command
    #: The simulator's own message.
    reason: str
