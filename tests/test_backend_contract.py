"""One contract for both SUMO backends: every command does the same on libsumo and TraCI,
refusals come back typed, and a controlled run gives identical results on both."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from gameplan_sumo.config import load_scenario
from gameplan_sumo.model.commands import (
    CommandRefused,
    HoldAtStopLine,
    Release,
    SetJunctionRisk,
    SetSpeed,
    SetSpeedMode,
    SpeedMode,
)
from gameplan_sumo.run import prepare_run
from gameplan_sumo.run.prepare import write_inputs
from gameplan_sumo.sumo.backend import make_backend

pytestmark = pytest.mark.sumo

BACKENDS = ["libsumo", "traci"]


@pytest.fixture(params=BACKENDS)
def sim(request, tmp_path):
    """A started backend on a quiet crossing (2 minutes of demand, no aggressive drivers)."""
    prep = prepare_run(
        load_scenario("intersection", ["duration_s=120", "drivers.aggressive_share=0"])
    )
    backend = make_backend(request.param)
    backend.start(write_inputs(prep, tmp_path))
    yield backend
    backend.close()


def _step_until(sim, condition, limit_s=120.0):
    while sim.time_s() < limit_s:
        sim.step()
        snap = sim.snapshot()
        found = condition(snap)
        if found is not None:
            return snap, found
    raise AssertionError("condition never met")


def _first_on(lane_prefix):
    def find(snap):
        hits = [
            i
            for i, lane in enumerate(snap.lane)
            if lane.startswith(lane_prefix) and snap.lane_pos_m[i] < 60
        ]
        return hits[0] if hits else None

    return find


def _where(sim, vehicle):
    snap = sim.snapshot()
    i = snap.ids.index(vehicle) if vehicle in snap.ids else None
    return (snap.lane[i], snap.lane_pos_m[i], snap.speed_m_s[i]) if i is not None else None


def test_hold_waits_at_the_stop_line_and_release_lets_go(sim):
    snap, i = _step_until(sim, _first_on("W2C_"))
    vehicle, lane = snap.ids[i], snap.lane[i]
    stop_at = 150.0
    assert sim.apply([HoldAtStopLine(vehicle, "W2C", int(lane[-1]), stop_at)]) == []
    for _ in range(120):
        sim.step()
    lane_now, pos, speed = _where(sim, vehicle)
    assert lane_now == lane and abs(pos - stop_at) < 1.0 and speed < 0.1
    assert sim.apply([Release(vehicle), SetSpeedMode(vehicle, SpeedMode.released())]) == []
    for _ in range(20):
        sim.step()
    where = _where(sim, vehicle)
    assert where is None or where[0] != lane, "a released vehicle drives on"


def test_release_before_the_vehicle_has_stopped_removes_the_pending_hold(sim):
    snap, i = _step_until(sim, _first_on("W2C_"))
    vehicle, lane = snap.ids[i], snap.lane[i]
    stop_at = 150.0
    assert sim.apply([HoldAtStopLine(vehicle, "W2C", int(lane[-1]), stop_at)]) == []
    sim.step()
    assert sim.apply([Release(vehicle)]) == [], "still driving up to its hold"
    passed = False
    for _ in range(60):
        sim.step()
        where = _where(sim, vehicle)
        passed = passed or where is None or where[0] != lane or where[1] > stop_at + 2.0
    assert passed, "the hold was cancelled: the vehicle drove past where it would have stopped"


def test_a_hold_and_a_release_in_one_batch_are_neither_sent(sim):
    """First seen with its way clear: held and released at once; SUMO is asked nothing (a
    hold too close to brake would be refused, and then the release)."""
    snap, i = _step_until(sim, _first_on("W2C_"))
    vehicle, lane = snap.ids[i], snap.lane[i]
    hold = HoldAtStopLine(vehicle, "W2C", int(lane[-1]), snap.lane_pos_m[i] + 0.5)
    assert sim.apply([hold, Release(vehicle), SetSpeedMode(vehicle, SpeedMode.released())]) == []
    for _ in range(20):
        sim.step()
    where = _where(sim, vehicle)
    assert where is None or where[0] != lane or where[1] > hold.pos_m + 2.0, "it drove on"


def test_speed_and_junction_risk_commands_are_carried_out(sim):
    snap, i = _step_until(sim, _first_on("N2C_"))
    vehicle = snap.ids[i]
    commands = [
        SetSpeed(vehicle, 2.0),
        SetJunctionRisk(vehicle, f"t_{vehicle}", 0.0, 0.0, 0.0),
    ]
    assert sim.apply(commands) == []
    for _ in range(12):
        sim.step()
    assert _where(sim, vehicle)[2] == pytest.approx(2.0, abs=0.3)
    assert sim.apply([SetSpeed(vehicle, -1.0)]) == []


def test_refused_commands_come_back_typed(sim):
    snap, i = _step_until(sim, _first_on("W2C_"))
    vehicle = snap.ids[i]
    off_route = HoldAtStopLine(vehicle, "E2C", 0, 10.0)  # not on its route
    ghost = Release("no-such-vehicle")
    refused = sim.apply([off_route, ghost, SetSpeed(vehicle, 5.0)])
    assert [r.command for r in refused] == [off_route, ghost]
    assert all(isinstance(r, CommandRefused) and r.reason for r in refused)
    with pytest.raises(TypeError):
        sim.apply(["not a command"])


def test_speed_limit_and_expected_vehicles(sim):
    sim.set_speed_limit(["W2C"], 3.0)
    snap, i = _step_until(sim, _first_on("W2C_"))
    for _ in range(20):
        sim.step()
    assert 0 < _where(sim, snap.ids[i])[2] <= 3.0 + 1e-6
    assert sim.vehicles_expected() > 0


CONTROLLED = [
    ("intersection", "strategy=gameplan"),
    ("roundabout", "strategy=economic"),
    ("merge", "strategy=fifo"),
]


@pytest.mark.parametrize(("scenario", "strategy"), CONTROLLED)
def test_controlled_run_is_identical_on_both_backends(simulate, scenario, strategy):
    """Holds, releases, speed modes, slowed flowing traffic and junction risk, over TraCI too."""
    common = (strategy, "compliance=incentive", "duration_s=600", "seed=4")
    results = {b: simulate(scenario, *common, backend=b) for b in BACKENDS}
    (a, out_a), (b, out_b) = results["libsumo"], results["traci"]
    assert a.control.auctions > 50 and a.control.refused_commands == 0
    assert a.vehicles_arrived == a.vehicles_departed

    def comparable(summary):
        return {k: v for k, v in summary.to_dict().items() if k not in ("wall_s", "backend")}

    assert comparable(a) == comparable(b)
    for table in ("vehicles.parquet", "auctions.parquet"):
        pd.testing.assert_frame_equal(
            pd.read_parquet(out_a / table), pd.read_parquet(out_b / table)
        )
    assert not math.isnan(a.trips.mean_time_loss_s)
