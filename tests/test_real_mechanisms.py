"""The rebuilt junction controller's mechanisms in real SUMO, one tiny network each (built
with netconvert from plain XML in the test's folder): a feeder vehicle's movement read from
its route, no hold at a signal's stop line, a major road that is never held, a roundabout
entry's gap check across sub-metre ring approaches, and a long vehicle's rear blocking
crossing releases. The controller's commands are recorded as it issues them and every step's
snapshot is kept (positions as SUMO reports them); collisions come from SUMO's own check."""

from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gameplan_sumo.config import load_scenario
from gameplan_sumo.model.commands import HoldAtStopLine
from gameplan_sumo.run import prepare_run, run
from gameplan_sumo.run.loop import in_process_controller
from gameplan_sumo.sumo.binaries import binary
from gameplan_sumo.sumo.netread import load_network_model

pytestmark = pytest.mark.sumo

#: Drivers without noise: every vehicle drives its vType as written.
_PLAIN_DRIVERS = "drivers: {aggressive_share: 0, style_noise: 0, speed_dev: 0}\n"


def _netconvert(folder: Path, name: str, nodes: str, edges: str, *options: str) -> Path:
    (folder / f"{name}.nod.xml").write_text(nodes)
    (folder / f"{name}.edg.xml").write_text(edges)
    net = folder / f"{name}.net.xml"
    cmd = [binary("netconvert"), "-n", str(folder / f"{name}.nod.xml")]
    cmd += [
        "-e",
        str(folder / f"{name}.edg.xml"),
        "--no-turnarounds",
        "--offset.disable-normalization",
    ]
    cmd += list(options)
    subprocess.run([*cmd, "-o", str(net)], check=True, capture_output=True)
    return net


def _edges(rows: list[tuple[str, str, str, int]]) -> str:
    body = "".join(
        f'  <edge id="{e}" from="{a}" to="{b}" numLanes="1" speed="13.9" priority="{p}"/>\n'
        for e, a, b, p in rows
    )
    return f"<edges>\n{body}</edges>\n"


@dataclass
class Recorder:
    """Builds the run's controller (recording every command it issues, with the time) and
    observes every step's snapshot (one row per vehicle)."""

    controller: object = None
    commands: list[tuple[float, object]] = field(default_factory=list)
    rows: list[tuple] = field(default_factory=list)

    def make_controller(self, strategy, context):
        ctl = in_process_controller(strategy, context)
        decide = ctl.decide

        def recording(snap):
            cmds = decide(snap)
            self.commands += [(snap.time_s, c) for c in cmds]
            return cmds

        ctl.decide = recording
        self.controller = ctl
        return ctl

    def observe(self, snap) -> None:
        for i, v in enumerate(snap.ids):
            self.rows.append(
                (
                    snap.time_s,
                    v,
                    snap.lane[i],
                    float(snap.lane_pos_m[i]),
                    float(snap.speed_m_s[i]),
                    float(snap.x_m[i]),
                    float(snap.y_m[i]),
                    snap.next_edge[i] if snap.next_edge else "",
                )
            )

    def frames(self) -> pd.DataFrame:
        return pd.DataFrame(
            self.rows, columns=["t", "vehicle", "lane", "pos", "speed", "x", "y", "next_edge"]
        )

    def holds(self) -> list[tuple[float, HoldAtStopLine]]:
        return [(t, c) for t, c in self.commands if isinstance(c, HoldAtStopLine)]

    def released_at(self, junction: str) -> dict[str, float]:
        """vehicle -> when the controller released it at ``junction`` (first release)."""
        out: dict[str, float] = {}
        for r in self.controller.events.releases:
            if r.junction == junction:
                out.setdefault(r.vehicle, r.time_s)
        return out


def _run(tmp_path: Path, net: Path, routes: str, duration_s: float, extra: str = ""):
    """Run gameplan (full compliance) on ``net`` with the route file text ``routes``;
    return (summary, run folder, recorder)."""
    (tmp_path / "demand.rou.xml").write_text(routes)
    scenario = tmp_path / "scn.yaml"
    scenario.write_text(
        f"schema_version: 1\nnetwork: {net}\nstrategy: gameplan\nduration_s: {duration_s}\n"
        "drain_s: 0\ndemand: {mode: routes, route_files: [demand.rou.xml]}\n"
        + _PLAIN_DRIVERS
        + extra
    )
    rec = Recorder()
    out = tmp_path / "run"
    prep = prepare_run(load_scenario(scenario, ()))
    summary = run(prep, out, observers=[rec], make_controller=rec.make_controller)
    return summary, out, rec


# -- 1. a feeder vehicle's movement comes from its route ------------------------------------

FEEDER_NODES = """<nodes>
  <node id="W" x="-160" y="0"/> <node id="P" x="-10" y="0" type="priority"/>
  <node id="J" x="0" y="0" type="right_before_left"/> <node id="E" x="150" y="0"/>
  <node id="N" x="0" y="150"/> <node id="S" x="0" y="-150"/>
</nodes>
"""
FEEDER_EDGES = _edges(
    [
        ("WP", "W", "P", 1),
        ("PJ", "P", "J", 1),
        ("JE", "J", "E", 1),
        ("SJ", "S", "J", 1),
        ("JN", "J", "N", 1),
        ("JS", "J", "S", 1),
    ]
)


@pytest.mark.parametrize(("exit_edge", "together"), [("JS", True), ("JE", False)])
def test_a_feeder_vehicles_movement_comes_from_its_route(tmp_path, exit_edge, together):
    """J's west approach PJ is a few metres long; its feeder WP (150 m, from a plain node)
    carries f, which turns right onto JS (crossing nobody) or goes straight on to JE
    (crossing S->N). c stands on SJ going straight north. Both are agents at once: turning
    right, f's movement (the route's edge after next) does not conflict with c's, and both
    are released in the same step; going straight it does, and one waits for the other.
    An unknown movement would conflict with everything and make both cases sequential."""
    net = _netconvert(tmp_path, "feeder", FEEDER_NODES, FEEDER_EDGES)
    j = load_network_model(net).junctions["J"]
    (feeder,) = j.feeders
    assert (feeder.lane, feeder.feeds) == ("WP_0", "PJ_0")
    f_link = j.link_for("PJ_0", exit_edge)
    c_link = j.link_for("SJ_0", "JN")
    assert j.conflict(f_link.index, c_link.index) is not together, "the network as intended"
    sj = load_network_model(net).edge_length_m["SJ"]
    routes = f"""<routes>
  <vType id="car" sigma="0" speedFactor="1"/>
  <vehicle id="f" type="car" depart="0" departLane="0" departPos="{feeder.length_m - 20:.1f}"
           departSpeed="0"><route edges="WP PJ {exit_edge}"/></vehicle>
  <vehicle id="c" type="car" depart="0" departLane="0" departPos="{sj - 20:.1f}"
           departSpeed="0"><route edges="SJ JN"/></vehicle>
</routes>
"""
    summary, _, rec = _run(tmp_path, net, routes, 60)
    assert summary.collisions == 0 and summary.vehicles_arrived == 2
    f_holds = [h for _, h in rec.holds() if h.vehicle == "f"]
    assert f_holds and all(h.edge == "WP" for h in f_holds), "f is held at the feeder's end"
    released = rec.released_at("J")
    assert set(released) == {"f", "c"}
    assert (released["f"] == released["c"]) is together, released


# -- 2. a junction next to a signal never holds the signal's traffic ------------------------

SIGNAL_NODES = """<nodes>
  <node id="W" x="-160" y="0"/> <node id="S" x="-12" y="0" type="traffic_light"/>
  <node id="Sn" x="-12" y="150"/> <node id="Ss" x="-12" y="-150"/>
  <node id="J" x="0" y="0" type="{j_type}"/> <node id="E" x="150" y="0"/>
  <node id="Jn" x="0" y="150"/> <node id="Js" x="0" y="-150"/>
</nodes>
"""
SIGNAL_EDGES = _edges(
    [
        ("WS", "W", "S", 2),
        ("SsS", "Ss", "S", 1),
        ("SSn", "S", "Sn", 1),
        ("SJ", "S", "J", 2),
        ("JE", "J", "E", 2),
        ("JnJ", "Jn", "J", 1),
        ("JJs", "J", "Js", 1),
    ]
)
SIGNAL_ROUTES = """<routes>
  <vType id="car" sigma="0" speedFactor="1"/>
  <flow id="north" type="car" begin="0" end="150" vehsPerHour="300" departLane="0"
        departSpeed="max"><route edges="WS SSn"/></flow>
  <flow id="east" type="car" begin="0" end="150" vehsPerHour="300" departLane="0"
        departSpeed="max"><route edges="WS SJ JE"/></flow>
  <flow id="south" type="car" begin="0" end="150" vehsPerHour="300" departLane="0"
        departSpeed="max"><route edges="WS SJ JJs"/></flow>
  <flow id="side" type="car" begin="0" end="150" vehsPerHour="200" departLane="0"
        departSpeed="max"><route edges="SsS SSn"/></flow>
  <flow id="cross" type="car" begin="0" end="150" vehsPerHour="300" departLane="0"
        departSpeed="max"><route edges="JnJ JJs"/></flow>
</routes>
"""


@pytest.mark.parametrize("j_type", ["priority", "right_before_left"])
def test_a_junction_next_to_a_signal_never_holds_the_signals_traffic(tmp_path, j_type):
    """S is signalized; J (controlled) is 12 m east of it, so J's approach SJ is too short to
    stop on and the lane before it, WS, ends at S's stop line. WS is no feeder of J: the
    controller never places a hold on S's incoming lanes, whether a vehicle there is bound
    for J or for S's own exit north; J still runs its traffic."""
    net = _netconvert(tmp_path, "signal", SIGNAL_NODES.format(j_type=j_type), SIGNAL_EDGES)
    model = load_network_model(net)
    assert sorted(model.junctions) == ["J"] and model.skipped_junctions["S"].startswith("signal")
    j = model.junctions["J"]
    short = dict(zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True))["SJ_0"]
    assert short < 30.0 and j.feeders == ()
    summary, out, rec = _run(tmp_path, net, SIGNAL_ROUTES, 150)
    holds = rec.holds()
    assert holds, "J's other traffic was held"
    on_signal_lanes = [(t, h) for t, h in holds if h.edge in ("WS", "SsS")]
    assert on_signal_lanes == [], on_signal_lanes[:3]
    vehicles = pd.read_parquet(out / "vehicles.parquet")
    from_w = vehicles[vehicles["vehicle_id"].str.match(r"(east|south|north)\.")]
    done = from_w[from_w["arrived"]]
    assert (done["stop_time_s"] == 0).all(), "no SUMO stop (a hold) took effect on them"
    assert done["vehicle_id"].str.match(r"(east|south)\.").sum() > 10
    frames = rec.frames()
    standing = frames[(frames["speed"] < 0.1) & frames["lane"].str.match(r"(SJ_0|:S_)")]
    assert standing.empty, "nobody stood on J's short approach or in S's box"
    assert summary.collisions == 0 and summary.vehicles_arrived > 30


# -- 3. a major-road vehicle with no minor vehicle near never stops -------------------------

T_NODES = """<nodes>
  <node id="W" x="-200" y="0"/> <node id="J" x="0" y="0" type="priority"/>
  <node id="E" x="200" y="0"/> <node id="S" x="0" y="-200"/>
</nodes>
"""
T_EDGES = _edges(
    [
        ("WJ", "W", "J", 2),
        ("JE", "J", "E", 2),
        ("EJ", "E", "J", 2),
        ("JW", "J", "W", 2),
        ("SJ", "S", "J", 1),
        ("JS", "J", "S", 1),
    ]
)
T_ROUTES = """<routes>
  <vType id="car" sigma="0" speedFactor="1"/>
  <vehicle id="m" type="car" depart="0" departLane="0" departSpeed="max">
    <route edges="WJ JE"/></vehicle>
</routes>
"""


@pytest.mark.parametrize("priority", ["flow", "auction"])
def test_a_major_road_vehicle_alone_is_never_held(tmp_path, priority):
    """A priority T-junction, one vehicle on the major road (priority 2) and nobody on the
    minor one. With ``control.priority: flow`` it is never held and drives through at its
    cruising speed; with ``auction`` (every approach held: the contrast that shows the
    check can fail) it gets a hold."""
    net = _netconvert(tmp_path, "t", T_NODES, T_EDGES)
    j = load_network_model(net).junctions["J"]
    assert {"WJ_0", "EJ_0"} <= j.major_lanes and "SJ_0" not in j.major_lanes
    summary, _, rec = _run(tmp_path, net, T_ROUTES, 60, f"control: {{priority: {priority}}}\n")
    assert summary.collisions == 0 and summary.vehicles_arrived == 1
    held = [h for _, h in rec.holds() if h.vehicle == "m"]
    if priority == "auction":
        assert held, "every approach is held under auction"
        return
    assert held == [] and rec.controller.events.releases == []
    frames = rec.frames()
    # the driver's own speed noise: about +-3 % around its cruising speed
    cruising = frames[(frames["x"] > -180) & (frames["x"] < -100)]["speed"].median()
    near = frames[(frames["x"] > -80) & (frames["x"] < 40)]["speed"]
    assert cruising > 11.0 and len(near) > 10
    assert near.min() > 0.9 * cruising, "no slowing down at the junction"


# -- 4. a roundabout with sub-metre ring approaches -----------------------------------------

_RING = [("RE", "RN"), ("RN", "RW"), ("RW", "RS"), ("RS", "RE")]


def _roundabout(radius_m: float, arm_m: float = 150.0) -> tuple[str, str]:
    """Four ring nodes ``radius_m`` from the centre (straight ring edges, counter-clockwise,
    an explicit <roundabout>), each with an arm in and out."""
    ring = {"RE": (radius_m, 0), "RN": (0, radius_m), "RW": (-radius_m, 0), "RS": (0, -radius_m)}
    rows = [(f"{a}2{b}", a, b, 2) for a, b in _RING]
    nodes = "".join(
        f'  <node id="{n}" x="{x}" y="{y}" type="priority"/>\n' for n, (x, y) in ring.items()
    )
    for k in "NWSE":
        x, y = ring[f"R{k}"]
        nodes += f'  <node id="{k}" x="{x / radius_m * arm_m}" y="{y / radius_m * arm_m}"/>\n'
        rows += [(f"{k}2R{k}", k, f"R{k}", 1), (f"R{k}2{k}", f"R{k}", k, 1)]
    ring_ids = " ".join(e for e, *_ in rows[:4])
    roundabout = f'  <roundabout nodes="RN RW RS RE" edges="{ring_ids}"/>\n</edges>'
    return f"<nodes>\n{nodes}</nodes>\n", _edges(rows).replace("</edges>", roundabout)


def _ring_flows(veh_per_hour: int) -> str:
    """From every arm three quarters of the way round (the ring carries three flows at each
    entry) and one quarter (turning right)."""
    order = "ENWS"  # counter-clockwise
    flows = []
    for i, k in enumerate(order):
        far, near = order[(i + 3) % 4], order[(i + 1) % 4]
        ring_far = " ".join(f"R{order[(i + s) % 4]}2R{order[(i + s + 1) % 4]}" for s in range(3))
        for name, ring, out in ((f"{k}far", ring_far, far), (f"{k}near", f"R{k}2R{near}", near)):
            flows.append(
                f'  <flow id="{name}" type="car" begin="0" end="200" vehsPerHour="{veh_per_hour}"'
                f' departLane="0" departSpeed="max"><route edges="{k}2R{k} {ring} R{out}2{out}"/>'
                "</flow>\n"
            )
    return '<routes>\n  <vType id="car" sigma="0.5"/>\n' + "".join(flows) + "</routes>\n"


def test_a_roundabout_with_sub_metre_ring_approaches_never_releases_into_a_ring_vehicle(
    tmp_path,
):
    """A ring of radius 4.5 m: each entry's ring approach is 0.4 m long, so a ring vehicle
    about to cross the entry is still on the lanes of the entries upstream (their ring
    approaches and their boxes). The entry's gap check must see it there: under gameplan,
    with full compliance and heavy demand, SUMO's collision check finds no collision,
    while entries do go (the check can fail both ways)."""
    nodes, edges = _roundabout(4.5)
    net = _netconvert(tmp_path, "rb", nodes, edges)
    model = load_network_model(net)
    assert sorted(model.junctions) == ["RE", "RN", "RS", "RW"]
    for jid, j in model.junctions.items():
        (ring,) = j.flowing_lanes
        length = dict(zip(j.incoming_lanes, j.incoming_lane_length_m, strict=True))[ring]
        assert length < 1.0, (jid, ring, length)
        watched = {u.lane for u in j.upstream}
        assert any(lane.startswith(":") for lane in watched), "the boxes upstream are watched"
    demand = _ring_flows(200)
    summary, out, rec = _run(tmp_path, net, demand, 200)
    assert summary.collisions == 0, summary.collisions
    released = pd.DataFrame([vars(r) for r in rec.controller.events.releases])
    entries = released[~released["forced"]]
    # the ring's own flows starve the entries downstream of the busiest ones: a few each
    assert (entries.groupby("junction").size() >= 3).all(), "every entry let vehicles in"
    assert summary.vehicles_arrived > 50
    # a ring vehicle bound past an entry is within merge_gap_s (3 s) of it when on its 0.4 m
    # ring approach or in the box of the ring node before it (distances along the true lane
    # lengths); that is often so, but never when an entry is released
    lengths = {
        lane.get("id"): float(lane.get("length")) for lane in ET.parse(net).getroot().iter("lane")
    }
    routes = {
        flow.get("id"): flow.find("route").get("edges").split()
        for flow in ET.fromstring(demand).iter("flow")
    }
    frames = rec.frames()
    frames["route"] = frames["vehicle"].str.rsplit(".", n=1).str[0].map(routes)
    order = [a for a, _ in _RING]  # each node's ring predecessor is the one before it
    for k in order:
        before = order[order.index(k) - 1]
        approach, onward = f"{before}2{k}", f"{k}2{order[(order.index(k) + 1) % 4]}"
        bound = frames["route"].map(lambda r, e=onward: e in r)
        on_approach = (frames["lane"] == f"{approach}_0") & (frames["next_edge"] == onward)
        in_box = frames["lane"].str.startswith(f":{before}_") & (frames["next_edge"] == approach)
        to_go = (
            np.where(on_approach, 0.0, lengths[f"{approach}_0"])
            + frames["lane"].map(lengths)
            - frames["pos"]
        )
        near = frames[bound & (on_approach | in_box) & (to_go < 3.0 * frames["speed"].clip(0.1))]
        assert near["t"].nunique() >= 10, f"ring traffic passes {k}"
        went = entries[entries["junction"] == k]["time_s"]
        assert not near["t"].isin(went).any(), near[near["t"].isin(went)].head()


# -- 5. a long vehicle's rear in the box blocks crossing releases ---------------------------

CROSS_NODES = """<nodes>
  <node id="W" x="-150" y="0"/> <node id="J" x="0" y="0" type="right_before_left"/>
  <node id="E" x="150" y="0"/> <node id="N" x="0" y="150"/> <node id="S" x="0" y="-150"/>
</nodes>
"""
CROSS_EDGES = _edges(
    [("WJ", "W", "J", 1), ("JE", "J", "E", 1), ("NJ", "N", "J", 1), ("JS", "J", "S", 1)]
)
TRUCK = 20.0


def test_a_long_vehicles_rear_in_the_box_blocks_a_crossing_release(tmp_path):
    """A 20 m truck crosses J west to east (its own vType from the route file); a car
    stands at the north stop line to cross its path. The car is released only when the
    truck's rear will have passed the car's path (by more than the car's half width) before
    the car gets there, although the truck's front left the box earlier; SUMO finds no
    collision."""
    net = _netconvert(tmp_path, "cross", CROSS_NODES, CROSS_EDGES)
    nj = load_network_model(net).edge_length_m["NJ"]
    routes = f"""<routes>
  <vType id="truck" length="{TRUCK}" maxSpeed="13.9" accel="1.0" decel="4.0" sigma="0"/>
  <vType id="car" sigma="0"/>
  <vehicle id="truck" type="truck" depart="0" departLane="0" departPos="base"
           departSpeed="max"><route edges="WJ JE"/></vehicle>
  <vehicle id="car" type="car" depart="8" departLane="0" departPos="{nj - 15:.1f}"
           departSpeed="0"><route edges="NJ JS"/></vehicle>
</routes>
"""
    summary, _, rec = _run(tmp_path, net, routes, 60)
    assert summary.collisions == 0 and summary.vehicles_arrived == 2
    released = rec.released_at("J")
    assert released["truck"] < 8.0 < released["car"]
    frames = rec.frames().set_index(["vehicle", "t"])
    truck, car = frames.loc["truck"], frames.loc["car"]
    car_x = car.loc[released["car"], "x"]
    truck_y = truck["y"].median()
    # the car's front (SUMO's position) reaches the truck's path: both half widths apart
    meets = car[(car.index >= released["car"]) & (car["y"] - truck_y <= 1.8)].index.min()
    truck_rear_x = truck.loc[meets, "x"] - TRUCK  # driving straight east
    assert truck_rear_x > car_x + 1.0, (released, meets, truck_rear_x, car_x)
    front_out = truck[truck["lane"] == "JE_0"].index.min()
    assert front_out < released["car"], "its front was out while its rear still blocked"
