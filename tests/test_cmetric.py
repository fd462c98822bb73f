"""CMetric behaviour profiles on hand-built and random snapshots (pure, no SUMO)."""

from __future__ import annotations

import numpy as np
import pytest

from gameplan_sumo.behavior import BehaviorConfig, ProfileContext, make_profile, rank_descending
from gameplan_sumo.behavior.cmetric import CMetricProfile, closeness, neighbour_pairs
from gameplan_sumo.behavior.reference import ReferenceCentralities
from gameplan_sumo.model.snapshot import Snapshot

DT = 0.5
CONTEXT = ProfileContext(step_length_s=DT, lane_speed_m_s={"road_0": 10.0, "road_1": 10.0})


def snapshot(t, ids, x, y, speed, lane=None):
    n = len(ids)
    lanes = tuple(lane or ["road_0"] * n)
    return Snapshot(
        t,
        tuple(ids),
        np.asarray(x, float),
        np.asarray(y, float),
        np.asarray(speed, float),
        np.zeros(n),
        lanes,
        np.zeros(n),
    )


def cmetric(**overrides):
    return CMetricProfile(BehaviorConfig(**overrides), CONTEXT)


@pytest.mark.parametrize("radius", [5.0, 10.0, 30.0])
def test_closeness_equals_networkx_on_random_snapshots(radius):
    rng = np.random.default_rng(int(radius))
    for _ in range(15):
        n = int(rng.integers(2, 120))
        x, y = rng.uniform(0, 150, n), rng.uniform(0, 60, n)
        ids = [f"v{i}" for i in range(n)]
        _, ref = ReferenceCentralities(radius).update(snapshot(0, ids, x, y, np.zeros(n)))
        fast = closeness(n, neighbour_pairs(x, y, radius))
        np.testing.assert_allclose(fast, [ref[i] for i in ids], rtol=1e-12, atol=1e-15)


def test_degree_memory_equals_the_reference_as_vehicles_come_and_go():
    rng = np.random.default_rng(5)
    fast, ref = cmetric(), ReferenceCentralities(10.0)
    pos = {f"v{i}": rng.uniform(0, 80, 2) for i in range(40)}
    vel = {v: rng.uniform(-3, 3, 2) for v in pos}
    next_id = 40
    for step in range(60):
        for v in list(pos):  # random walk; some leave, some arrive
            pos[v] = pos[v] + vel[v] * DT
            if rng.random() < 0.03:
                del pos[v]
        for _ in range(rng.poisson(1.0)):
            pos[f"v{next_id}"] = rng.uniform(0, 80, 2)
            vel[f"v{next_id}"] = rng.uniform(-3, 3, 2)
            next_id += 1
        ids = list(pos)
        speed = np.round([np.hypot(*vel[v]) for v in ids], 1)  # rounded: equal speeds happen
        snap = snapshot(step * DT, ids, [pos[v][0] for v in ids], [pos[v][1] for v in ids], speed)
        scores = fast.update(snap)
        degree_ref, _ = ref.update(snap)
        slots = np.array([fast.window._slot[v] for v in ids])
        d, _ = fast.window.window(slots, "degree")
        assert d[:, -1].tolist() == [degree_ref[v] for v in ids], f"step {step}"
        assert len(scores.zeta) == len(ids)


def drive(profile, frames):
    scores = None
    for t, (ids, x, y, speed, *lane) in enumerate(frames):
        scores = profile.update(snapshot(t * DT, ids, x, y, speed, *lane))
    return scores


def platoon(speed):
    ids = [f"p{i}" for i in range(6)]
    return [
        (ids, [8.0 * i + speed * t * DT for i in range(6)], [0.0] * 6, [speed] * 6)
        for t in range(20)
    ]


def test_platoon_at_constant_speed_scores_zero():
    # 8 m/s on a 10 m/s road: below the overspeed threshold (0.9 of the limit)
    scores = drive(cmetric(), platoon(8.0))
    np.testing.assert_allclose(scores.zeta, 0.0, atol=1e-9)
    assert (scores.observed_s == 5.0).all()
    graph = drive(make_profile("cmetric-graph", BehaviorConfig(), CONTEXT), platoon(8.0))
    np.testing.assert_allclose(graph.zeta, 0.0, atol=1e-9)


def test_platoon_at_the_limit_is_scored_alike_and_graph_terms_stay_zero():
    speeding = drive(cmetric(), platoon(10.0))
    assert speeding.zeta.min() == pytest.approx(speeding.zeta.max()) and speeding.zeta[0] > 0
    np.testing.assert_allclose(speeding.indicators["overtaking"], 0.0)
    graph = drive(make_profile("cmetric-graph", BehaviorConfig(), CONTEXT), platoon(10.0))
    np.testing.assert_allclose(graph.zeta, 0.0, atol=1e-9)


def test_passing_k_slower_vehicles_counts_k():
    k = 5
    slow = [f"s{i}" for i in range(k)]
    frames = []
    for t in range(80):
        x_fast = 25.0 * t * DT  # 25 m/s past five cars 30 m apart doing 5 m/s in the next lane
        frames.append(
            (
                ["fast", *slow],
                [x_fast, *(30.0 * i + 20 + 5 * t * DT for i in range(k))],
                [3.2] + [0.0] * k,
                [25.0] + [5.0] * k,
            )
        )
    profile = cmetric()
    drive(profile, frames)
    assert profile.memory._count[profile.window._slot["fast"]] == k
    assert all(profile.memory._count[profile.window._slot[s]] == 0 for s in slow), (
        "slower cars count no faster one"
    )


def test_overtaking_raises_zeta_above_the_overtaken():
    slow = [f"s{i}" for i in range(6)]
    frames = [
        (
            ["fast", *slow],
            [20.0 * t * DT, *(12.0 * i + 5 * t * DT for i in range(6))],
            [3.2] + [0.0] * 6,
            [20.0] + [5.0] * 6,
        )
        for t in range(12)
    ]
    scores = drive(cmetric(), frames).as_dict()
    assert scores["fast"] > max(scores[s] for s in slow)


def test_weaving_scores_above_driving_straight():
    others = [f"o{i}" for i in range(8)]
    frames = []
    for t in range(10):
        weave_y = 3.2 * (t % 2)  # hops between two lanes every step, beside a row of cars
        ox = [6.0 * i + 10 * t * DT for i in range(8)]
        frames.append(
            (
                ["weaver", "straight", *others],
                [20 + 10 * t * DT, 26 + 10 * t * DT, *ox],
                [weave_y, 6.4, *([0.0, 3.2] * 4)],
                [10.0] * 10,
            )
        )
    ind = drive(cmetric(smoothing_s=0.0), frames).indicators
    assert ind["weaving"][0] > ind["weaving"][1]
    assert ind["lane_change"][0] > ind["lane_change"][1]


def test_memory_is_dropped_when_a_vehicle_leaves():
    profile = cmetric()
    drive(profile, [(["a", "b"], [0, 5], [0, 0], [10, 5])] * 3)
    assert profile.memory._count[profile.window._slot["a"]] == 1
    profile.update(snapshot(2.0, ["b"], [5], [0], [5]))
    profile.update(snapshot(2.5, ["c", "b"], [100, 5], [0, 0], [10, 5]))  # c may reuse a's slot
    assert profile.memory._count[profile.window._slot["c"]] == 0
    assert len(profile.window._slot) == 2


def test_ties_are_broken_at_random_but_reproducibly():
    scores = np.array([0.0, 0.5, 0.0, 0.5, 0.0])
    a = rank_descending(scores, np.random.default_rng(11))
    b = rank_descending(scores, np.random.default_rng(11))
    assert a.tolist() == b.tolist()
    assert set(a[:2]) == {1, 3} and set(a[2:]) == {0, 2, 4}
    orders = {tuple(rank_descending(scores, np.random.default_rng(s))) for s in range(30)}
    assert len(orders) > 1, "ties must not always resolve the same way"


def test_speed_ratio_profile():
    profile = make_profile("speed-ratio", BehaviorConfig(), CONTEXT)
    frames = [(["a", "b"], [0, 50], [0, 0], [12.0, 8.0], ["road_0", ":C_0_0"]) for _ in range(12)]
    scores = drive(profile, frames).as_dict()
    assert scores["a"] == pytest.approx(1.2)
    assert scores["b"] == 0.0, "no speed limit known on internal lanes: not scored"


def test_unknown_profile():
    with pytest.raises(KeyError, match="unknown behaviour profile 'telepathy'"):
        make_profile("telepathy", BehaviorConfig(), CONTEXT)


def test_smoothing_matrix_equals_scipy_savgol():
    from scipy.signal import savgol_filter

    from gameplan_sumo.behavior.window import smooth

    y = np.random.default_rng(2).normal(size=(7, 10))
    np.testing.assert_allclose(
        smooth(y, 5), savgol_filter(y, 5, 2, axis=1, mode="interp"), atol=1e-12
    )
    assert smooth(y, 2) is y, "windows under three samples are not smoothed"
