"""Stops per vehicle (counted from every step's speeds) and fuel / emissions per trip (SUMO's
emission device): the counter without SUMO, the figures from a real run."""

from __future__ import annotations

import pandas as pd

from gameplan_sumo.run.stops import StopCounter

from .conftest import make_snapshot


def test_a_stop_counts_once_per_standstill_after_moving():
    counter = StopCounter()
    speeds = {
        "a": [0.0, 5.0, 0.05, 0.0, 0.5, 0.05, 3.0, 0.0],  # 0 at insertion: no stop; then 2
        "b": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],  # never moved: no stop
        "c": [9.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0],
    }
    for t in range(8):
        counter.observe(make_snapshot(t, [(v, "L_0", 0.0, s[t]) for v, s in speeds.items()]))
    assert counter.stops == {"a": 2}, "creeping at 0.5 m/s in a queue is not a new start"


def test_a_run_reports_fuel_emissions_and_stops_including_a_controllers_holds(tmp_path):
    from gameplan_sumo.config.loading import load_scenario
    from gameplan_sumo.run.loop import run
    from gameplan_sumo.run.prepare import prepare_run

    prep = prepare_run(
        load_scenario("intersection", ["strategy=gameplan", "duration_s=240", "drain_s=60"])
    )
    summary = run(prep, tmp_path / "run").to_dict()
    vehicles = pd.read_parquet(tmp_path / "run" / "vehicles.parquet")
    done = vehicles[vehicles["arrived"]]
    assert (done["fuel_g"] > 0).all() and (done["co2_g"] > done["fuel_g"]).all()
    assert (done["nox_g"] > 0).all()
    held = done[done["stop_time_s"] >= 5.0]  # held at the stop line for 5 s or more
    assert len(held) and (held["stops"] >= 1).all(), "a hold is a stop"
    assert summary["mean_stops"] == round(float(done["stops"].mean()), 4)
    assert summary["fuel_total_kg"] >= summary["mean_fuel_g"] * len(done) / 1000 - 1e-3
