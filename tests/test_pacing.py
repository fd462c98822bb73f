"""Stop-free turns (``control.pacing: advisory``): slots from the turn order and speed advice
without SUMO; in real SUMO, a paced car crosses without stopping where the holds-only
controller stops it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import pytest

from gameplan_sumo.control import ControlConfig
from gameplan_sumo.control.pacing import Pacer, crossing_speed_m_s, slots_s
from gameplan_sumo.control.rules import Candidate
from gameplan_sumo.control.state import JunctionState
from gameplan_sumo.control.timing import latest_s
from gameplan_sumo.model.commands import Release, SetSpeed

from .test_release_rules import BOX

#: On BOX, movement 0 (W->E) and 1 (S->N) cross: 0 blocks 1 until its rear is 10 m in.
STANDING = Candidate("a", "W_0", 0, "E_0", to_stop_line_m=1.0, speed_m_s=0.0)
COMING = Candidate("b", "S_0", 1, "N_0", to_stop_line_m=80.0, speed_m_s=12.0)


def test_a_slot_opens_after_every_conflicting_vehicle_ahead_in_the_order_has_crossed():
    slots = slots_s(BOX, [STANDING, COMING], [], margin_s=1.0)
    assert slots["a"] == 0.0, "first in the order, nothing on the junction: free now"
    crossing = latest_s(BOX.clear_after_m(0, 1) + 5.0, 0.0, 5.0)  # from standstill
    assert slots["b"] == pytest.approx(crossing + 1.0), "after a has crossed, with the margin"
    # the order is kept: b later in the order never delays a
    assert slots_s(BOX, [COMING, STANDING], [], 1.0)["b"] == 0.0
    # a vehicle on the junction whose rear has not cleared b's path delays b too
    on_it = [(0, 2.0, 5.0, 4.0)]  # rear 2 m along at 4 m/s: 8 m to clear
    assert slots_s(BOX, [COMING], on_it, 1.0)["b"] == pytest.approx(latest_s(8.0, 4.0, 5.0) + 1.0)
    assert math.isinf(slots_s(BOX, [COMING], [(None, -math.inf, 5.0, 0.0)], 1.0)["b"])


def test_advice_brings_an_early_vehicle_to_its_slot_within_comfort_limits():
    pacer = Pacer(ControlConfig(pacing="advisory", pacing_decel_m_s2=1.5), network=None)
    j = JunctionState(BOX)
    pacer._step_s = 0.5
    # b would be at the line in ~6.3 s but its slot is in 10 s: braking at 1.5 m/s2 to u
    # and keeping u covers its 75 m in 10 s where (12 - u)^2 / 3 + 10 u = 75: u = 6.49 m/s,
    # reached by 0.75 m/s a step (1.5 m/s2 over 0.5 s)
    assert crossing_speed_m_s(75.0, 12.0, 10.0, 1.5) == pytest.approx(12.0 - 15.0 + 90**0.5)
    assert pacer._target(COMING, 10.0) == pytest.approx(12.0 - 0.75)
    slow = Candidate("b", "S_0", 1, "N_0", to_stop_line_m=80.0, speed_m_s=8.0)
    u = crossing_speed_m_s(75.0, 8.0, 10.0, 1.5)
    assert pacer._target(slow, 10.0) == pytest.approx(u) and 7.4 < u < 7.5, "a step from u"
    fast = Candidate("b", "S_0", 1, "N_0", to_stop_line_m=30.0, speed_m_s=14.0)
    assert crossing_speed_m_s(25.0, 14.0, 6.0, 1.5) is None, "too close to make it gently"
    assert pacer._target(fast, 6.0) == pytest.approx(14.0 - 0.75), "it brakes gently anyway"
    crawling = Candidate("b", "S_0", 1, "N_0", to_stop_line_m=30.0, speed_m_s=3.2)
    assert pacer._target(crawling, 30.0) is None, "not paced yet: left to its hold"
    assert pacer._target(crawling, 30.0, last=3.2) == 3.0, "paced: kept at the minimum"
    # a driver slow to follow (still at 12 m/s, told 11.25 last): the ramp goes on from
    # what it was told, so it brakes as gently as told once it follows
    assert pacer._target(COMING, 10.0, last=11.25) == pytest.approx(11.25 - 0.75)
    assert pacer._target(slow, 10.0, last=9.0) == pytest.approx(u), "slower than told"
    assert pacer._target(COMING, 40.0) is None, "below the minimum speed: it is held instead"
    assert pacer._target(COMING, 3.0) is None, "not early: no advice"
    assert pacer._target(STANDING, 5.0) is None, "at the line: the hold decides"
    j.paced["b"] = 7.5
    assert [c.speed_m_s for c in Pacer.restore(j, ["b", "x"])] == [-1.0]
    assert j.paced == {}


#: The crossing of ``test_real_mechanisms``: a slow 20 m truck crosses J first (first into the
#: zone: FIFO); the car from the north would reach its stop line while the truck is still
#: across its path.
CROSSING_ROUTES = """<routes>
  <vType id="truck" vClass="truck" length="20" accel="0.5" sigma="0"/>
  <vType id="car" sigma="0"/>
  <vehicle id="truck" type="truck" depart="0" departPos="60" departSpeed="0">
    <route edges="WJ JE"/></vehicle>
  <vehicle id="car" type="car" depart="7" departPos="base" departSpeed="max">
    <route edges="NJ JS"/></vehicle>
</routes>
"""
STEP_S = 0.5
DECEL_M_S2 = 1.5  # pacing_decel_m_s2's default


@dataclass
class Advised:
    """Builds the run's controller and records its commands and every step's snapshot;
    from ``ignore_from_s`` on, the car's driver ignores speed advice (drives at its own
    speed again: a plan that fails)."""

    ignore_from_s: float = math.inf
    commands: list[tuple[float, object]] = field(default_factory=list)
    rows: list[tuple[float, str, str, float, float]] = field(default_factory=list)

    def make_controller(self, strategy, context):
        from gameplan_sumo.run.loop import in_process_controller

        ctl = in_process_controller(strategy, context)
        decide = ctl.decide

        def deciding(snap):
            cmds = decide(snap)
            self.commands += [(snap.time_s, c) for c in cmds]
            if snap.time_s < self.ignore_from_s:
                return cmds
            return [
                SetSpeed("car", -1.0) if isinstance(c, SetSpeed) and c.vehicle == "car" else c
                for c in cmds
            ] + ([SetSpeed("car", -1.0)] if "car" in snap.ids else [])

        ctl.decide = deciding
        return ctl

    def observe(self, snap) -> None:
        for i, v in enumerate(snap.ids):
            self.rows.append(
                (snap.time_s, v, snap.lane[i], float(snap.lane_pos_m[i]), float(snap.speed_m_s[i]))
            )

    def frame(self, vehicle: str) -> pd.DataFrame:
        rows = pd.DataFrame(self.rows, columns=["t", "vehicle", "lane", "pos", "speed"])
        return rows[rows["vehicle"] == vehicle].set_index("t")

    def advice(self, vehicle: str) -> dict[float, float]:
        """When the controller advised ``vehicle`` a speed [s] -> that speed [m/s]."""
        return {
            t: c.speed_m_s
            for t, c in self.commands
            if isinstance(c, SetSpeed) and c.vehicle == vehicle and c.speed_m_s >= 0
        }

    def released(self, vehicle: str) -> float:
        """When the controller released ``vehicle`` [s]."""
        return min(t for t, c in self.commands if isinstance(c, Release) and c.vehicle == vehicle)


#: Drivers of one style who follow advice at once and exactly (``drivers/advice.py``).
EXACT = (
    "{aggressive_share: 0, style_noise: 0, speed_dev: 0, advice_lag_s: 0, advice_speed_noise: 0}"
)


def _crossing(
    tmp_path: Path, pacing: str, advised: Advised, drivers: str = EXACT
) -> dict[str, int]:
    """Run ``fifo`` on the crossing with ``pacing`` and ``drivers`` (the section's YAML);
    stops per vehicle (and no collision)."""
    from gameplan_sumo.config.loading import load_scenario
    from gameplan_sumo.run.loop import run
    from gameplan_sumo.run.prepare import prepare_run

    from .test_real_mechanisms import CROSS_EDGES, CROSS_NODES, _netconvert

    net = _netconvert(tmp_path, "cross", CROSS_NODES, CROSS_EDGES)
    (tmp_path / "r.rou.xml").write_text(CROSSING_ROUTES)
    (tmp_path / "s.yaml").write_text(
        f"schema_version: 1\nnetwork: {net}\nstrategy: fifo\nduration_s: 60\ndrain_s: 0\n"
        f"step_length_s: {STEP_S}\ndemand: {{mode: routes, route_files: [r.rou.xml]}}\n"
        + f"drivers: {drivers}\ncontrol: {{pacing: {pacing}}}\n"
    )
    out = tmp_path / pacing
    summary = run(
        prepare_run(load_scenario(tmp_path / "s.yaml", ())),
        out,
        observers=[advised],
        make_controller=advised.make_controller,
    )
    assert summary.collisions == 0 and summary.vehicles_arrived == 2, "SUMO finds no collision"
    vehicles = pd.read_parquet(out / "vehicles.parquet")
    return dict(zip(vehicles["vehicle_id"], vehicles["stops"], strict=True))


@pytest.mark.sumo
def test_a_paced_car_crosses_without_stopping_where_holds_alone_stop_it(tmp_path):
    assert _crossing(tmp_path, "off", Advised())["car"] == 1, "held: it stops and starts again"
    paced = Advised()
    assert _crossing(tmp_path, "advisory", paced)["car"] == 0, "paced: it comes as the truck clears"
    car = paced.frame("car")
    advice = paced.advice("car")
    braking = -car["speed"].diff().loc[min(advice) + STEP_S : max(advice) + STEP_S]
    assert braking.max() > 0.5 * DECEL_M_S2 * STEP_S, "it is slowed down..."
    assert braking.max() <= DECEL_M_S2 * STEP_S + 0.05, "...no harder than the comfort limit"


@pytest.mark.sumo
def test_a_plan_that_fails_is_caught_by_the_hold(tmp_path):
    # the car is paced from about 15 s; at 16 s its driver stops following the advice and
    # speeds up again: it would reach the junction while the truck is still across its path
    ignoring = Advised(ignore_from_s=16.0)
    stops = _crossing(tmp_path, "advisory", ignoring)  # (asserts SUMO finds no collision)
    assert min(ignoring.advice("car")) < 16.0, "it was paced"
    car, truck = ignoring.frame("car"), ignoring.frame("truck")
    told = ignoring.advice("car")
    assert (car["speed"].loc[16.5:17.5] > told[16.0] + 1.0).all(), "it goes faster than told"
    assert stops["car"] == 1, "its hold, left in place, stops it at the line"
    released = ignoring.released("car")
    stopped = car[(car["speed"] < 0.1) & (car.index <= released)]
    assert len(stopped) and (stopped["lane"] == "NJ_0").all(), "it waits at its stop line"
    # it enters the box once the truck's rear is out of it (its front 20 m onto its exit)
    entered = car.index[car["lane"].str.startswith(":")].min()
    assert truck.loc[entered, "lane"] == "JE_0" and truck.loc[entered, "pos"] >= 20.0
