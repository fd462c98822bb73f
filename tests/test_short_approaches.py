"""Joint releases through an approach too short to stop on (pure, no SUMO): a vehicle let go
at A onto B's short approach is committed at B, and neither junction lets a conflicting
movement go meanwhile."""

from __future__ import annotations

from gameplan_sumo.control.chain import ShortApproaches, short_approaches
from gameplan_sumo.control.network import ControlledNetwork
from gameplan_sumo.control.state import JunctionState
from gameplan_sumo.model.agents import ActiveAgentIndex
from gameplan_sumo.model.network import JunctionModel, Link

A = JunctionModel(
    "A",
    "priority",
    ("WA_0",),
    (190.0,),
    ("AB",),
    (Link(0, "WA_0", "AB", "AB_0", ":A_0_0", "s", "M"),),
)
#: B's approach from A is 10 m long (below MIN_APPROACH_M); its two movements cross.
B = JunctionModel(
    "B",
    "priority",
    ("AB_0", "NB_0"),
    (10.0, 190.0),
    ("BE", "BS"),
    (
        Link(0, "AB_0", "BE", "BE_0", ":B_0_0", "s", "M"),
        Link(1, "NB_0", "BS", "BS_0", ":B_1_0", "l", "m"),
    ),
    foes=frozenset({(0, 1), (1, 0)}),
)


def _chain():
    models = {"A": A, "B": B}
    state = {jid: JunctionState(m) for jid, m in models.items()}
    network = ControlledNetwork(models, ActiveAgentIndex(models.values(), 50.0))
    return ShortApproaches(network, state), state


def test_movements_onto_a_short_approach_of_another_junction_are_found():
    assert short_approaches({"A": A, "B": B}) == {("A", 0): ("B", "AB_0", (0,))}


def test_a_vehicle_goes_onto_the_short_approach_only_when_its_way_through_is_clear():
    chain, state = _chain()
    assert chain.path_clear("A", 0)
    state["B"].released["cross"] = 1  # crossing B on the conflicting movement
    assert not chain.path_clear("A", 0), "it could not stop between A and B: wait at A"


def test_a_committed_vehicle_blocks_conflicting_releases_at_the_next_junction():
    chain, state = _chain()
    chain.commit("A", "v", (0,))
    assert state["B"].committed["v"] == ((0,), "A", "AB_0")
    assert state["B"].busy("NB_0") == [0], "B's cross traffic must wait for v"
    assert state["B"].busy("AB_0") == [], "vehicles ahead of v on its lane may go"
    assert chain.goes_on("B", "v", 0) is False and chain.goes_on("A", "v", 0) is True


def test_a_committed_vehicle_on_its_way_in_stays_committed_until_it_enters_the_box():
    """fkk_in: a car let go through gneJ30 changed lanes on the 3 m approach to gneJ21 and
    took another movement there than its lane had said. On the approach it is neither held
    nor an agent and blocks every movement it may take; in the box, it is released with the
    movement it entered by."""
    import numpy as np

    from gameplan_sumo.control import ControlConfig
    from gameplan_sumo.control.turns import TurnController
    from gameplan_sumo.model.commands import HoldAtStopLine, Release

    from .conftest import make_snapshot
    from .test_control import FixedBids

    ctl = TurnController(
        {"A": A, "B": B}, FixedBids({}), "fixed", ControlConfig(), True, np.random.default_rng(0)
    )
    nxt = {"WA_0": "AB", "AB_0": "BE", "NB_0": "BS", ":B_0_0": "BE"}

    def snap(t, rows):
        return make_snapshot(t, rows, lambda lane: nxt.get(lane, ""))

    cmds = ctl.decide(snap(0, [("v", "WA_0", 189.0, 0.0)]))
    assert [c.vehicle for c in cmds if isinstance(c, Release)] == ["v"]
    cmds = ctl.decide(snap(1, [("v", "AB_0", 5.0, 5.0), ("c", "NB_0", 189.0, 0.0)]))
    assert "v" in ctl.junctions["B"].committed and "v" not in ctl.junctions["B"].released
    assert "v" not in {c.vehicle for c in cmds if isinstance(c, HoldAtStopLine)}
    assert "v" not in ctl.junctions["B"].agents
    assert not [c for c in cmds if isinstance(c, Release) and c.vehicle == "c"], "v's way"
    ctl.decide(snap(2, [("v", ":B_0_0", 1.0, 6.0), ("c", "NB_0", 189.0, 0.0)]))
    assert ctl.junctions["B"].released.get("v") == 0 and "v" not in ctl.junctions["B"].committed


def test_a_vehicle_let_go_by_the_next_junction_while_leaving_keeps_its_speed_mode():
    """fokr_bs without signals: junction 10's exit -5 is the feeder of 38's 18 m approach.
    38 let a car go while its rear was still in 10's box; once it had left 10, 10 gave it
    SUMO's own checks back, and at 38 it yielded to the held foes for 535 s, its movement
    blocked the whole time."""
    import dataclasses

    import numpy as np

    from gameplan_sumo.control import ControlConfig
    from gameplan_sumo.control.turns import TurnController
    from gameplan_sumo.model.commands import Release, SetSpeedMode, SpeedMode
    from gameplan_sumo.model.network import Feeder

    from .conftest import make_snapshot
    from .test_control import FixedBids

    a = JunctionModel(
        "A",
        "priority",
        ("WA_0",),
        (190.0,),
        ("AX",),
        (Link(0, "WA_0", "AX", "AX_0", ":A_0_0", "s", "M"),),
        path_offsets=((":A_0_0", 0, 0.0),),
        path_length_m=((0, 10.0),),
    )
    b = dataclasses.replace(
        B,
        incoming_lanes=("XB_0", "NB_0"),
        links=(
            Link(0, "XB_0", "BE", "BE_0", ":B_0_0", "s", "M"),
            Link(1, "NB_0", "BS", "BS_0", ":B_1_0", "l", "m"),
        ),
        feeders=(Feeder("AX_0", "XB_0", 40.0, 10.0),),
    )
    ctl = TurnController(
        {"A": a, "B": b}, FixedBids({}), "fixed", ControlConfig(), True, np.random.default_rng(0)
    )
    nxt = {"WA_0": "AX", "AX_0": "XB", "XB_0": "BE"}

    def decide(t, lane, pos):
        return ctl.decide(make_snapshot(t, [("v", lane, pos, 8.0)], lambda ln: nxt.get(ln, "")))

    assert [c.vehicle for c in decide(0, "WA_0", 189.0) if isinstance(c, Release)] == ["v"]
    decide(1, ":A_0_0", 5.0)
    cmds = decide(2, "AX_0", 2.0)  # rear still in A's box, on B's feeder: B lets it go
    assert "v" in ctl.junctions["A"].released and "v" in ctl.junctions["B"].released
    assert SetSpeedMode("v", SpeedMode.released()) in cmds
    cmds = decide(3, "AX_0", 9.0)  # it has left A
    assert "v" not in ctl.junctions["A"].released
    assert SetSpeedMode("v", SpeedMode.default()) not in cmds, "B's release stands"
