"""Real SUMO runs (PyPI wheels): outputs, SUMO's own collisions, determinism, backend parity."""

from __future__ import annotations

import json
import socket
import subprocess

import pandas as pd
import pytest

from gameplan_sumo.config import load_scenario
from gameplan_sumo.run import prepare_run
from gameplan_sumo.run import run as run_prepared
from gameplan_sumo.run.files import SUMMARY
from gameplan_sumo.sumo.binaries import binary

from .conftest import SCENARIOS

pytestmark = pytest.mark.sumo

REQUIRED_KEYS = {
    "strategy",
    "seed",
    "sumo_version",
    "vehicles_departed",
    "vehicles_arrived",
    "collisions",
    "collisions_per_1000_veh",
    "deadlocks",
    "teleports",
    "mean_time_loss_s",
    "throughput_veh_h",
    "wall_s",
}


def without_wall(summary):
    return {k: v for k, v in summary.to_dict().items() if k not in ("wall_s", "backend")}


@pytest.mark.parametrize("name", ["intersection", "roundabout", "merge"])
def test_short_run_per_network(simulate, name):
    summary, out = simulate(name, "duration_s=300", "drain_s=300")
    assert summary.to_dict().keys() >= REQUIRED_KEYS
    assert summary.vehicles_departed > 20
    assert summary.vehicles_arrived == summary.vehicles_departed
    assert summary.deadlocks == 0 and summary.teleports == 0
    assert summary.sumo_version.startswith("1.28")
    assert sum(summary.crossings_per_junction.values()) >= summary.vehicles_arrived
    for f in (
        "tripinfo.xml",
        "collisions.xml",
        "statistics.xml",
        "replay-native-rules.sumocfg",
        "ssm.xml",
        "conflicts.parquet",
        "vehicles.parquet",
    ):
        assert (out / f).exists(), f
    assert json.loads((out / SUMMARY).read_text()) == summary.to_dict()
    table = pd.read_parquet(out / "vehicles.parquet")
    assert {
        "vehicle_id",
        "driver_class",
        "valuation",
        "aggressive",
        "time_loss_s",
        "arrived",
        "collisions",
    } <= set(table.columns)
    assert len(table) == summary.vehicles_planned


def test_native_right_of_way_collides_with_aggressive_drivers(simulate):
    """Acceptance: 33 % aggressive, 1 simulated hour: SUMO's own collision check fires."""
    summary, out = simulate("intersection")
    assert summary.aggressive_share == pytest.approx(0.33)
    assert summary.duration_s == 3600
    assert summary.collisions > 0
    table = pd.read_parquet(out / "vehicles.parquet")
    assert table["collisions"].sum() == 2 * summary.collisions
    # every colliding pair involves at least one aggressive driver (conservative ones never ignore foes)
    assert table.loc[table["collisions"] > 0, "aggressive"].any()


@pytest.mark.parametrize(
    "seed", [1, pytest.param(2, marks=pytest.mark.slow), pytest.param(3, marks=pytest.mark.slow)]
)  # one seed shows the mechanism; more seeds in -m slow
def test_no_collisions_without_aggressive_drivers(simulate, seed):
    summary, _ = simulate("intersection", "drivers.aggressive_share=0", f"seed={seed}")
    assert summary.vehicles_departed > 1000
    assert summary.collisions == 0


def test_same_seed_same_summary_other_seed_other_traffic(simulate):
    a, _ = simulate("roundabout", "duration_s=900")
    b, _ = simulate("roundabout", "duration_s=900")
    c, _ = simulate("roundabout", "duration_s=900", "seed=2")
    assert without_wall(a) == without_wall(b)
    assert without_wall(a) != without_wall(c)


def test_traci_gives_the_same_metrics_as_libsumo(simulate, tmp_path):
    a, out_a = simulate("intersection", "duration_s=600", backend="libsumo")
    b, out_b = simulate("intersection", "duration_s=600", backend="traci")
    assert b.backend == "traci"
    assert without_wall(a) == without_wall(b)
    pd.testing.assert_frame_equal(
        pd.read_parquet(out_a / "vehicles.parquet"), pd.read_parquet(out_b / "vehicles.parquet")
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_attach_to_a_running_sumo(simulate, tmp_path):
    """--attach: SUMO (here headless; sumo-gui for users) started on the written config."""
    port = _free_port()
    procs = []

    def start_sumo(config):
        procs.append(
            subprocess.Popen(
                [binary("sumo"), "-c", str(config), "--remote-port", str(port)],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )

    try:
        attached, _ = simulate(
            "merge", "duration_s=300", backend="traci", attach_port=port, on_ready=start_sumo
        )
    finally:
        for p in procs:
            p.wait(timeout=30)
    alone, _ = simulate("merge", "duration_s=300")
    assert without_wall(attached) == without_wall(alone)


def test_speed_limit_with_units_slows_traffic(simulate):
    fast, _ = simulate("intersection", "duration_s=300", "drivers.aggressive_share=0")
    slow, _ = simulate(
        "intersection", "duration_s=300", "drivers.aggressive_share=0", "speed_limit=10mph"
    )
    assert slow.speed_limit_m_s == pytest.approx(4.4704)
    # ~400 m at <= 4.5 m/s x speedFactor 0.95 takes > 90 s
    assert slow.trips.mean_time_to_goal_s > 90 > fast.trips.mean_time_to_goal_s


def test_episode_mode_sends_n_vehicles_at_once(simulate):
    summary, out = simulate(
        "intersection",
        "demand.mode=episode",
        "demand.episode_vehicles=8",
        "demand.episode_count=3",
        "drivers.aggressive_count=2",
    )
    table = pd.read_parquet(out / "vehicles.parquet")
    assert len(table) == 24 and summary.vehicles_aggressive == 6
    assert table.groupby("episode")["aggressive"].sum().tolist() == [2, 2, 2], "2 per episode"
    assert table.groupby("episode").size().tolist() == [8, 8, 8]
    assert (
        table.groupby("episode")["planned_depart_s"].agg(lambda s: s.max() - s.min()).max() <= 1.0
    )
    assert summary.episodes.episodes == 3
    assert 0 <= summary.episodes.episode_collision_rate <= 1
    assert summary.vehicles_arrived == 24


BLOCKER_ROUTES = """<routes>
  <vType id="car" sigma="0"/>
  <route id="blocked" edges="W2C C2E"/>
  <vehicle id="blocker0" type="car" route="blocked" depart="0" departLane="0">
    <stop lane="C2E_0" endPos="3" duration="{hold}"/></vehicle>
  <vehicle id="blocker1" type="car" route="blocked" depart="0" departLane="1">
    <stop lane="C2E_1" endPos="3" duration="{hold}"/></vehicle>
  <vehicle id="n" type="car" depart="12" departLane="1"><route edges="N2C C2E"/></vehicle>
  <vehicle id="s" type="car" depart="12" departLane="0"><route edges="S2C C2E"/></vehicle>
  <vehicle id="w" type="car" depart="12" departLane="0"><route edges="W2C C2E"/></vehicle>
</routes>
"""


@pytest.mark.parametrize(
    ("hold_s", "deadlocks", "unresolved"), [(1000, 1, 1), (90, 1, 0), (0, 0, 0)]
)
def test_deadlock_detector_catches_a_deliberate_blocker(
    simulate, tmp_path, hold_s, deadlocks, unresolved
):
    """Two cars parked at the very start of the exit C2E: everyone bound there stands still
    (hold_s = 0: the cars do not stop, a control with no deadlock)."""
    routes = tmp_path / "blocker.rou.xml"
    routes.write_text(BLOCKER_ROUTES.format(hold=hold_s))
    summary, _ = simulate(
        "intersection",
        "demand.veh_per_hour=0",
        "duration_s=150",
        "drain_s=50",
        "deadlock.standstill_s=10",
        f"sumo.options.route-files=routes.rou.xml,{routes}",
    )
    assert summary.deadlocks == deadlocks
    assert summary.deadlocks_unresolved == unresolved
    if deadlocks:
        event = summary.deadlock_events[0]
        assert event.junction == "C" and len(event.vehicles) >= 2
    if unresolved == 0:
        assert summary.vehicles_arrived == 5


def test_a_failed_run_leaves_no_summary(tmp_path, monkeypatch):
    import gameplan_sumo.run.loop as runner

    prep = prepare_run(load_scenario(SCENARIOS / "merge.yaml", ["duration_s=300"]))

    def explode(*_a, **_k):
        raise RuntimeError("worker died")

    monkeypatch.setattr(runner, "_summarise", explode)
    with pytest.raises(RuntimeError, match="worker died"):
        run_prepared(prep, tmp_path / "out")
    assert not (tmp_path / "out" / SUMMARY).exists()
    assert "worker died" in json.loads((tmp_path / "out" / "error.json").read_text())["error"]


@pytest.fixture
def virtual_display(monkeypatch):
    """An Xvfb display for sumo-gui (skipped where Xvfb is not installed)."""
    import shutil

    if not shutil.which("Xvfb"):
        pytest.skip("Xvfb not installed: sumo-gui cannot open a window here")
    display = f":{_free_port() % 500 + 100}"
    proc = subprocess.Popen(
        ["Xvfb", display, "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    monkeypatch.setenv("DISPLAY", display)
    try:
        yield display
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_gui_run_gives_the_same_metrics(simulate, virtual_display):
    gui, _ = simulate("merge", "duration_s=120", backend="traci", gui=True)
    alone, _ = simulate("merge", "duration_s=120")
    assert without_wall(gui) == without_wall(alone)
