"""How the simulated humans follow speed advice (``control.pacing: advisory``): late and not
exactly (drivers' side; the controller never sees any of it).

A driver knows only what it is told: a hold at its stop line (``HoldAtStopLine``) until it is
let go (``Release``) or is past the hold's edge (a hold that failed). A target speed told
to a held driver is *speed advice* (the pacer's);
one told to a driver who is not held (flowing traffic slowed to open a gap) is carried out
as before. A driver follows each advised speed

- ``drivers.advice_lag_s`` later (the time to notice a new advised speed and act on it;
  rounded up to whole steps), in the order it was told, and
- at its own share of it: the advised speed times ``1 + advice_speed_noise * z``, ``z`` drawn
  once per driver from a standard normal clipped to [-3, 3] (some drive a little faster
  than told, some a little slower, throughout).

Being handed back its own speed (advice withdrawn, or let go) takes effect at once and drops
any advice not yet acted on: it needs no reading of a display. The hold itself is never
delayed or changed: whatever the driver makes of the advice, it still stops at its line
until it is let go.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np

from ..model.commands import Command, HoldAtStopLine, Release, SetSpeed
from ..model.network import Lane
from ..model.snapshot import Snapshot

#: A driver's share of the advised speed is 1 + noise * z with z clipped to this many
#: standard deviations.
NOISE_CLIP_SD = 3.0


class AdviceFollowing:
    """Turns the controller's speed advice into what the drivers do with it."""

    def __init__(self, lag_s: float, speed_noise: float, rng: np.random.Generator) -> None:
        self.lag_s = lag_s
        self.speed_noise = speed_noise
        self.rng = rng
        #: Drivers told to hold at their stop line and not let go yet -> the edge of the hold.
        self.held: dict[str, str] = {}
        #: driver -> its share of an advised speed (drawn at its first advice)
        self.share: dict[str, float] = {}
        #: driver -> advice it has not acted on yet: (when it will [s], the speed [m/s])
        self._pending: dict[str, deque[tuple[float, float]]] = {}

    @property
    def exact(self) -> bool:
        """Advice is followed at once and exactly (no lag, no noise)."""
        return self.lag_s == 0.0 and self.speed_noise == 0.0

    def follow(self, commands: Sequence[Command], snap: Snapshot) -> list[Command]:
        """``commands`` as the drivers carry them out in the step of ``snap``: speed advice
        to held drivers is kept back until they act on it (and then scaled by their share),
        with the advice whose time has come added; everything else passes unchanged."""
        now_s = snap.time_s
        if len(self.held) > 4 * max(len(snap.ids), 64):  # forget vehicles that left
            present = set(snap.ids)
            self.held = {v: e for v, e in self.held.items() if v in present}
        out: list[Command] = []
        where: dict[str, int] | None = None
        for c in commands:
            v = c.vehicle
            if isinstance(c, HoldAtStopLine):
                self.held[v] = c.edge
            elif isinstance(c, Release):
                self.forget(v)
            elif isinstance(c, SetSpeed) and v in self.held:
                if where is None:
                    where = {u: i for i, u in enumerate(snap.ids)}
                i = where.get(v)
                if i is None or Lane.of(snap.lane[i]).edge != self.held[v]:
                    self.forget(v)  # past its hold's edge (a hold that failed): not held
                    out.append(c)
                    continue
                if c.speed_m_s < 0.0:
                    self._pending.pop(v, None)  # its own speed back: at once
                elif not self.exact:
                    self._pending.setdefault(v, deque()).append((now_s + self.lag_s, c.speed_m_s))
                    continue
            out.append(c)
        return (out + self._due(now_s, snap)) if self._pending else out

    def forget(self, vehicle: str) -> None:
        """``vehicle`` is let go (released, or it broke form): it is not held, and advice it
        has not acted on yet is dropped."""
        self.held.pop(vehicle, None)
        self._pending.pop(vehicle, None)

    def _due(self, now_s: float, snap: Snapshot) -> list[Command]:
        """Advice whose time has come, as the driver follows it (for drivers still here)."""
        out: list[Command] = []
        present = set(snap.ids)
        for v in list(self._pending):
            queue = self._pending[v]
            if v not in present:
                del self._pending[v]
                continue
            while queue and queue[0][0] <= now_s + 1e-9:
                _, speed = queue.popleft()
                out.append(SetSpeed(v, speed * self._share_of(v)))
            if not queue:
                del self._pending[v]
        return out

    def _share_of(self, vehicle: str) -> float:
        share = self.share.get(vehicle)
        if share is None:
            z = 0.0
            if self.speed_noise > 0.0:
                z = float(np.clip(self.rng.standard_normal(), -NOISE_CLIP_SD, NOISE_CLIP_SD))
            share = self.share[vehicle] = max(0.0, 1.0 + self.speed_noise * z)
        return share
