"""Partial deployment: vehicles the controller sees but cannot command never receive a
command (real SUMO), and the controller treats them as uncontrolled arrivals."""

from __future__ import annotations

import pandas as pd
import pytest

from gameplan_sumo.drivers.deployment import NOT_COMMANDABLE, Deployment
from gameplan_sumo.model.commands import HoldAtStopLine, Release, SetSpeed


def test_split_withholds_every_command_to_an_uncommandable_vehicle():
    d = Deployment(frozenset({"u"}))
    cmds = [HoldAtStopLine("u", "N2C", 0, 99.0), Release("a"), SetSpeed("u", 3.0)]
    kept, withheld = d.split(cmds)
    assert kept == [Release("a")]
    assert [w.command for w in withheld] == [cmds[0], cmds[2]]
    assert {w.reason for w in withheld} == {NOT_COMMANDABLE}
    assert Deployment().split(cmds) == (cmds, [])


@pytest.mark.sumo
def test_uncommandable_vehicles_never_receive_a_command(tmp_path, monkeypatch):
    import libsumo

    from gameplan_sumo.config import load_scenario
    from gameplan_sumo.run import loop, prepare_run, run

    sent: list = []
    real = loop.make_backend

    def spying(name):
        backend = real(name)
        apply = backend.apply

        def record(commands):
            sent.extend(commands)
            return apply(commands)

        backend.apply = record
        return backend

    monkeypatch.setattr(loop, "make_backend", spying)
    built = []

    def keep(name, ctx):
        built.append(loop.in_process_controller(name, ctx))
        return built[-1]

    class Stops:  # what SUMO holds for each vehicle: stops and speed mode
        stopped: set[str] = set()
        modes: set[tuple[str, int]] = set()

        def observe(self, snap):
            for v in snap.ids:
                if libsumo.vehicle.getStops(v):
                    self.stopped.add(v)
                self.modes.add((v, libsumo.vehicle.getSpeedMode(v)))

    prep = prepare_run(
        load_scenario(
            "intersection",
            [
                "strategy=fifo",
                "duration_s=120",
                "drain_s=60",
                "demand.veh_per_hour=500",
                "drivers.aggressive_share=0.33",
                "drivers.commandable_share=0.5",
                "seed=3",
            ],
        ),
        ssm=False,
    )
    stops = Stops()
    run(prep, tmp_path, observers=[stops], make_controller=keep)
    truth = pd.read_parquet(tmp_path / "vehicles.parquet").set_index("vehicle_id")
    unc = set(truth.index[~truth["commandable"].astype(bool)])
    assert 0.3 < len(unc) / len(truth) < 0.7 and len(unc) >= 20
    commanded = {c.vehicle for c in sent}
    assert commanded & unc == set(), "a command reached an uncommandable vehicle"
    assert stops.stopped & unc == set(), "SUMO held an uncommandable vehicle"
    assert {m for v, m in stops.modes if v in unc} == {31}, "SUMO's own checks all along"
    held = {c.vehicle for c in sent if isinstance(c, HoldAtStopLine)}
    assert len(held) >= 10 and stops.stopped, "the commandable ones were held"
    entries = built[0].events.entries
    how = {e.vehicle: e.how for e in entries if e.vehicle in unc}
    assert how and set(how.values()) == {"unheld"}, "uncontrolled arrivals to the controller"
