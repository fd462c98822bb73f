"""Where movements block each other, read from internal-lane shapes (no SUMO run: the
reader is a light XML pass over a hand-written ``.net.xml``)."""

from __future__ import annotations

import math

import pytest

from gameplan_sumo.model.network import JunctionModel, Link
from gameplan_sumo.sumo.junction_geometry import BODY_CLEARANCE_M, with_clearances

#: Movement 0 goes east along y = 0 (20 m at 13.9 m/s); movement 1 goes north along x = 10
#: through a turn limited to 6 m/s and split at an internal stop 8 m in; movement 2 runs
#: east 1.5 m beside movement 0 (never crossing it: bodies touch); movement 3 runs 6 m away.
NET = """<net>
  <edge id=":J_0" function="internal"><lane id=":J_0_0" length="20" speed="13.9" shape="0,0 20,0"/></edge>
  <edge id=":J_1" function="internal"><lane id=":J_1_0" length="8" speed="6" shape="10,-10 10,-2"/></edge>
  <edge id=":J_4" function="internal"><lane id=":J_4_0" length="12" speed="8" shape="10,-2 10,10"/></edge>
  <edge id=":J_2" function="internal"><lane id=":J_2_0" length="20" speed="13.9" shape="0,1.5 20,1.5"/></edge>
  <edge id=":J_3" function="internal"><lane id=":J_3_0" length="20" speed="13.9" shape="0,6 20,6"/></edge>
  <connection from=":J_1" to="N" fromLane="0" toLane="0" via=":J_4_0"/>
</net>
"""


def _model() -> JunctionModel:
    links = (
        Link(0, "W_0", "E", "E_0", ":J_0_0", "s", "M"),
        Link(1, "S_0", "N", "N_0", ":J_1_0", "l", "m"),
        Link(2, "W2_0", "E2", "E2_0", ":J_2_0", "s", "M"),
        Link(3, "W3_0", "E3", "E3_0", ":J_3_0", "s", "M"),
    )
    return JunctionModel(
        id="J",
        node_type="priority",
        incoming_lanes=("W_0", "S_0", "W2_0", "W3_0"),
        incoming_lane_length_m=(100.0, 100.0, 100.0, 100.0),
        outgoing_edges=("E", "N", "E2", "E3"),
        links=links,
        foes=frozenset({(0, 1), (1, 0)}),  # SUMO's matrix: 0 and 1 only
    )


@pytest.fixture
def junction(tmp_path) -> JunctionModel:
    path = tmp_path / "j.net.xml"
    path.write_text(NET)
    return with_clearances(path, {"J": _model()})["J"]


def test_a_crossing_blocks_from_where_bodies_first_touch_until_the_rear_is_past(junction):
    # movement 1 meets movement 0's centre line 10 m along its path: blocked from 2 m before
    # (BODY_CLEARANCE_M) until its rear is 2 m past
    assert junction.crossing_at_m(1, 0) == pytest.approx(10.0 - BODY_CLEARANCE_M, abs=0.3)
    assert junction.clear_after_m(1, 0) == pytest.approx(10.0 + BODY_CLEARANCE_M, abs=0.3)
    assert junction.crossing_at_m(0, 1) == pytest.approx(10.0 - BODY_CLEARANCE_M, abs=0.3)


def test_paths_whose_bodies_touch_conflict_even_where_sumo_says_they_do_not(junction):
    assert junction.conflict(0, 2) and junction.conflict(2, 0), "1.5 m apart: bodies touch"
    assert not junction.conflict(0, 3), "6 m apart: no conflict"
    assert junction.conflict(1, 2), "movement 1 crosses movement 2's path too"


def test_a_path_knows_its_speed_limit_and_its_internal_stop(junction):
    assert junction.box_speed_m_s(1) == 6.0, "the lowest limit along its internal lanes"
    assert junction.box_speed_m_s(0) == 13.9
    assert junction.internal_stop_at_m(1) == 8.0, "it may wait at the end of its first part"
    assert junction.internal_stop_at_m(0) == math.inf
    assert junction.box_speed_m_s(None) == math.inf
