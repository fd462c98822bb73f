"""The controller seam in real SUMO: a controller's commands reach the vehicles."""

from __future__ import annotations

import pandas as pd
import pytest

from gameplan_sumo.control import register_strategy
from gameplan_sumo.model.commands import HoldAtStopLine, Release, SpeedMode

pytestmark = pytest.mark.sumo

RELEASE_AT_S = 120.0


class HoldWestUntil:
    """Holds the first vehicle of each W2C lane at its stop line until RELEASE_AT_S
    (the ones behind queue up naturally)."""

    def __init__(self, ctx):
        junctions = ctx.network.junctions
        lanes = dict(
            zip(junctions["C"].incoming_lanes, junctions["C"].incoming_lane_length_m, strict=True)
        )
        self.stop_pos = {lane: length - 1.0 for lane, length in lanes.items()}
        self.held: dict[str, str] = {}  # lane -> vehicle
        self.released = False

    def decide(self, snapshot):
        commands = []
        if snapshot.time_s >= RELEASE_AT_S and not self.released:
            self.released = True
            return [Release(v) for v in sorted(self.held.values())]
        for vid, lane, pos in zip(snapshot.ids, snapshot.lane, snapshot.lane_pos_m, strict=True):
            if not self.released and lane.startswith("W2C_") and lane not in self.held and pos < 50:
                self.held[lane] = vid
                commands.append(HoldAtStopLine(vid, "W2C", int(lane[-1]), self.stop_pos[lane]))
        return commands


register_strategy("test-hold-west")(HoldWestUntil)


def test_speed_mode_bits_match_sumo_numbers():
    assert SpeedMode.default() == 31
    assert SpeedMode.released() == 23
    assert SpeedMode.defector() == 55


def test_held_vehicles_wait_until_released(simulate):
    summary, out = simulate(
        "intersection", "strategy=test-hold-west", "duration_s=100", "drivers.aggressive_share=0"
    )
    table = pd.read_parquet(out / "vehicles.parquet")
    west = table[table["approach"] == "W2C"]
    others = table[table["approach"] != "W2C"]
    assert len(west) > 3
    assert (west["arrival_s"] > RELEASE_AT_S).all(), "a held vehicle left before its release"
    assert (others["arrival_s"] < RELEASE_AT_S).any()
    assert summary.vehicles_arrived == summary.vehicles_departed, "released vehicles must finish"
