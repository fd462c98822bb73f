"""Stop-free turns (``control.pacing: advisory``): a held vehicle still on its way to the stop
line is slowed early so that it gets there about when its turn can come, instead of stopping
there and starting again (pure).

Its *slot* is the earliest time its movement can be free: every conflicting vehicle on the
junction past it, and every conflicting vehicle ahead of it in the turn order through it
(time bounds of ``control/timing.py``), plus ``pacing_margin_s``. Lane leads beyond the
control zone, within ``pacing_lookahead_m``, come after the whole turn order. A vehicle that
would reach its stop line before its slot is given a plan, made again every step: brake at
``pacing_decel_m_s2`` to the crossing speed that brings it there at the slot and keep that
speed (it is never told to speed up; the braking goes on from what it was told last, so a
driver slow to follow gets the same ramp, late); where no such plan exists (too close, too
fast) it brakes at that deceleration all the same. A vehicle that would have to go below
``pacing_min_speed_m_s`` is not paced (it stops at its hold, as without pacing); one already
paced keeps that speed. The hold stays where it is: pacing only spares a stop where the
slot comes in time, and the release rules still decide who goes.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from ..model.commands import Command, SetSpeed
from ..model.network import JunctionModel
from ..model.snapshot import Snapshot
from .network import ControlledNetwork
from .rules import NEAR_STOP_LINE_M, Candidate
from .settings import ControlConfig
from .state import JunctionState, Taken
from .timing import earliest_s, latest_s

#: Speed advice changes by less than this (or half a step's gentle braking) are not sent
#: [m/s].
ADVICE_STEP_M_S = 0.3


#: (earlier movement, later movement, earlier vehicle's length [m], its path's speed limit
#: [m/s]) -> the most time the earlier one needs from its stop line to clear the later one's
#: path [s] (None: they do not conflict). Fixed for a junction: worth keeping between steps.
CrossingTimes = dict[tuple[int | None, int | None, float, float], float | None]


def slots_s(
    model: JunctionModel,
    order: list[Candidate],
    taken: list[Taken],
    margin_s: float,
    crossing: CrossingTimes | None = None,
) -> dict[str, float]:
    """Vehicle -> the earliest time from now its movement can be free [s] (0: free now; inf:
    not known), for ``order`` (first to go first) given the movements ``taken`` on the
    junction. Each vehicle is assumed to reach its stop line at its slot, at no more than
    its speed, and to cross at the pace of ``timing.latest_s``. ``crossing``: the crossing
    times of this junction found so far (filled in here)."""
    crossing = {} if crossing is None else crossing
    out: dict[str, float] = {}
    through: list[tuple[Candidate, float]] = []  # earlier ones and when they get there
    after_taken: dict[int | None, float] = {}  # movement -> when those on the junction let it
    for c in order:
        free = after_taken.get(c.link)
        if free is None:
            free = after_taken[c.link] = _free_of_taken_s(model, c.link, taken)
        for e, at_line_s in through:
            key = (e.link, c.link, e.length_m, e.box_speed_m_s)
            if key not in crossing:
                crossing[key] = _crossing_s(model, e, c.link)
            cross = crossing[key]
            if cross is not None:
                free = max(free, at_line_s + cross)
        slot = free + margin_s if free > 0.0 else 0.0
        out[c.vehicle] = slot
        soonest = earliest_s(c.to_stop_line_m - NEAR_STOP_LINE_M, c.speed_m_s)
        through.append((c, max(slot, soonest)))
    return out


def _free_of_taken_s(model: JunctionModel, link: int | None, taken: list[Taken]) -> float:
    """When the vehicles on the junction (``taken``) leave movement ``link`` free [s] (inf:
    not known)."""
    if link is None:
        return math.inf
    free = 0.0
    for a, rear, length, speed in taken:
        if a is None or rear == -math.inf:
            if a is None or model.conflict(a, link):
                return math.inf  # where it is, or what it takes, is not known
            continue
        if not model.blocks(a, link, rear, length):
            continue
        clear = model.clear_after_m(a, link)
        past = clear if clear is not None else model.path_length_of_m(a) - length
        free = max(free, latest_s(past - rear, speed, length, model.box_speed_m_s(a)))
    return free


def _crossing_s(model: JunctionModel, e: Candidate, link: int | None) -> float | None:
    """The most time ``e`` needs from standstill at its stop line until its rear has cleared
    movement ``link``'s path [s] (None: their movements do not conflict)."""
    if e.link is not None and link is not None and not model.conflict(e.link, link):
        return None
    clear = model.clear_after_m(e.link, link) if e.link is not None and link is not None else None
    past = clear if clear is not None else model.path_length_of_m(e.link)
    return latest_s(past + e.length_m, 0.0, e.length_m, e.box_speed_m_s)


def crossing_speed_m_s(
    distance_m: float, speed_m_s: float, in_s: float, decel_m_s2: float
) -> float | None:
    """The speed ``u`` [m/s] that a vehicle at ``speed_m_s`` braking at ``decel_m_s2`` down
    to ``u`` and keeping it covers ``distance_m`` in ``in_s``: ``(v - u)^2 / (2 b) + u t =
    d``, braking no longer than ``t``; None: braking so all the way it still gets there
    early (too close, too fast)."""
    v, b, t, d = speed_m_s, decel_m_s2, in_s, distance_m
    disc = (b * t) ** 2 - 2.0 * b * (v * t - d)
    if disc < 0.0:
        return None
    return v - (b * t - math.sqrt(disc))


class Pacer:
    """Speed advice for the held vehicles approaching each junction."""

    def __init__(self, settings: ControlConfig, network: ControlledNetwork) -> None:
        self.settings = settings
        self.network = network
        #: The simulation step [s]: the least gap between two steps it was asked in (0.5 s,
        #: the default step, until it has seen one).
        self._step_s = 0.5
        self._now_s = -math.inf
        #: junction -> its crossing times found so far (see ``slots_s``)
        self._crossing: dict[str, CrossingTimes] = {}

    def advise(
        self,
        j: JunctionState,
        snap: Snapshot,
        held: list[Candidate],
        on_lanes: dict[str, list[int]],
        taken: list[Taken],
        now_s: float,
    ) -> list[Command]:
        """Commands for the held agents ``held`` at ``j`` (first to go first) and the held lane
        leads beyond the zone: a target speed for each that would be early, SUMO's own speed
        back for each no longer paced."""
        s = self.settings
        order = held + self._beyond_zone(j, snap, on_lanes, {c.vehicle for c in held})
        if now_s > self._now_s:
            if math.isfinite(self._now_s):  # not called every step: the least gap is one
                self._step_s = min(self._step_s, now_s - self._now_s)
            self._now_s = now_s
        crossing = self._crossing.setdefault(j.model.id, {})
        slots = slots_s(j.model, order, taken, s.pacing_margin_s, crossing)
        cmds: list[Command] = []
        advised: dict[str, float] = {}
        # a gentle braking step is always sent (or the vehicle would keep its last speed)
        resend = min(ADVICE_STEP_M_S, 0.5 * s.pacing_decel_m_s2 * self._step_s)
        for c in order:
            target = self._target(c, slots[c.vehicle], j.paced.get(c.vehicle))
            if target is None:
                continue
            last = j.paced.get(c.vehicle)
            if last is None or abs(last - target) >= resend:
                cmds.append(SetSpeed(c.vehicle, target))
                advised[c.vehicle] = target
            else:
                advised[c.vehicle] = last
        cmds += self.restore(j, (v for v in j.paced if v not in advised))
        j.paced.update(advised)
        return cmds

    def _beyond_zone(
        self, j: JunctionState, snap: Snapshot, on_lanes: dict[str, list[int]], agents: set[str]
    ) -> list[Candidate]:
        """Held lane leads between the control zone and ``pacing_lookahead_m``, nearest first."""
        net, model, pos = self.network, j.model, snap.lane_pos_m
        leads = net.index.traffic(snap)[model.id].leads  # computed once this step
        out = []
        for lane in on_lanes:
            i = leads[lane]
            v = snap.ids[i]
            if v in agents or v not in j.held:
                continue
            to_line = net.stop_line_m[lane] - float(pos[i])
            if net.zone_length_m < to_line <= self.settings.pacing_lookahead_m:
                move = net.movement_of(model.id, snap, i)
                out.append(Candidate.of(v, i, snap, model, move, net.stop_line_m))
        return sorted(out, key=lambda c: c.to_stop_line_m)

    def _target(self, c: Candidate, slot_s: float, last: float | None = None) -> float | None:
        """This step's speed for ``c`` [m/s] on a plan that brings it near its stop line at
        ``slot_s``: brake at ``pacing_decel_m_s2`` to a crossing speed (see
        :func:`crossing_speed_m_s`) and keep it, lowered by at most that deceleration in a
        step (from the speed it was told ``last``, if it is faster: None, not paced yet).
        Where no such plan exists (too close, too fast) it brakes at that deceleration all
        the same (its hold stops it if need be). A plan below ``pacing_min_speed_m_s``: one
        not paced yet is left to its hold, one paced keeps that speed (not handed back to
        speed up and brake again). None: no advice (it would not be early, the slot is not
        known, it is at the line, or it is left to its hold)."""
        s = self.settings
        to_line = c.to_stop_line_m - NEAR_STOP_LINE_M
        if c.link is None or not math.isfinite(slot_s) or slot_s <= 0.0 or to_line <= 0.0:
            return None
        v = c.speed_m_s
        if to_line / max(v, 0.1) >= slot_s:
            return None  # it gets there after its slot anyway
        # a step of gentle braking from its speed, or from the speed it was told last if
        # it is faster (a driver slow to follow gets the same ramp, late, not a flat one)
        base = v if last is None else min(v, last)
        least, gentle = s.pacing_min_speed_m_s, base - s.pacing_decel_m_s2 * self._step_s
        u = crossing_speed_m_s(to_line, v, slot_s, s.pacing_decel_m_s2)
        if u is not None and u >= least:
            return max(u, gentle)
        if u is None and gentle >= least:
            return gentle  # no plan (too close, too fast): it brakes gently all the same
        return max(least, gentle) if last is not None and v >= least else None

    @staticmethod
    def restore(j: JunctionState, vehicles: Iterable[str]) -> list[Command]:
        """SUMO's own speed back for ``vehicles`` (paced ones: others are left alone)."""
        cmds: list[Command] = []
        for v in list(vehicles):
            if j.paced.pop(v, None) is not None:
                cmds.append(SetSpeed(v, -1.0))
        return cmds
