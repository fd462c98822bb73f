"""The fast traffic-graph and window arithmetic of CMetric against plain references (pure,
no SUMO): closeness on every kind of component (bit sets, matrix products, BFS), sign
flips, slopes, windows."""

from __future__ import annotations

import numpy as np
import pytest

from gameplan_sumo.behavior import graph
from gameplan_sumo.behavior.graph import closeness, neighbour_pairs
from gameplan_sumo.behavior.reference import ReferenceCentralities
from gameplan_sumo.behavior.window import RollingWindow, masked_slope, sign_flips
from gameplan_sumo.model.snapshot import Snapshot


def reference_closeness(x, y, radius):
    n = len(x)
    ids = tuple(f"v{i}" for i in range(n))
    zeros = np.zeros(n)
    snap = Snapshot(0.0, ids, np.asarray(x), np.asarray(y), zeros, zeros, ("l",) * n, zeros)
    _, ref = ReferenceCentralities(radius).update(snap)
    return np.array([ref[v] for v in ids])


def jam(rng, lanes, length, x0=0.0):
    """A standing queue: ``lanes`` lanes 3.2 m apart, vehicles about 7.5 m apart."""
    x = np.tile(np.arange(length) * 7.5, lanes) + rng.normal(0, 0.5, lanes * length) + x0
    return x, np.repeat(np.arange(lanes) * 3.2, length)


def layouts():
    rng = np.random.default_rng(21)
    blob = rng.uniform(0, 15, (2, 150))  # one dense component of 150: matrix products
    long_jam = jam(rng, 4, 60)  # 240 vehicles, few edges each: breadth-first search
    wide = jam(rng, 12, 12, x0=1000.0)  # 144 vehicles, mean degree > 16, many hops
    scatter = rng.uniform(0, 400, 300), rng.uniform(0, 40, 300)  # small components
    mixed_x = np.concatenate([blob[0] + 2000, long_jam[0] + 3000, scatter[0], wide[0]])
    mixed_y = np.concatenate([blob[1], long_jam[1], scatter[1], wide[1]])
    return {
        "dense blob": (blob[0], blob[1]),
        "long jam": long_jam,
        "wide jam": wide,
        "scatter": scatter,
        "all at once": (mixed_x, mixed_y),
        "clique of 65": (rng.uniform(0, 5, 65), rng.uniform(0, 5, 65)),
        "path of 64": (np.arange(64) * 9.0, np.zeros(64)),
        "path of 65": (np.arange(65) * 9.0, np.zeros(65)),
    }


@pytest.mark.parametrize("name", list(layouts()))
def test_closeness_equals_networkx_on_large_and_dense_components(name):
    x, y = layouts()[name]
    fast = closeness(len(x), neighbour_pairs(x, y, 10.0))
    np.testing.assert_allclose(fast, reference_closeness(x, y, 10.0), rtol=1e-12, atol=1e-15)


def test_closeness_on_random_graphs_of_every_component_size():
    rng = np.random.default_rng(8)
    for _ in range(12):
        n = int(rng.integers(2, 250))
        side = float(rng.choice([20, 60, 200, 600]))
        x, y = rng.uniform(0, side, n), rng.uniform(0, side / rng.choice([1, 10]), n)
        fast = closeness(n, neighbour_pairs(x, y, 10.0))
        np.testing.assert_allclose(fast, reference_closeness(x, y, 10.0), rtol=1e-12, atol=1e-15)


def test_matrix_products_give_the_bfs_sums_or_hand_over():
    rng = np.random.default_rng(4)
    x, y = rng.uniform(0, 30, 120), rng.uniform(0, 30, 120)
    pairs = neighbour_pairs(x, y, 10.0)
    a = np.concatenate((pairs[:, 0], pairs[:, 1]))
    b = np.concatenate((pairs[:, 1], pairs[:, 0]))
    assert closeness(120, pairs).min() > 0, "the layout must be one component"
    bfs = graph._sparse_sums(120, a, b)
    np.testing.assert_array_equal(graph._dense_sums(120, a, b, passes=50), bfs)
    assert graph._dense_sums(120, a, b, passes=0) is None, "a diameter above 1 needs products"


def test_sign_flips_count_changes_of_sign_above_the_noise():
    rng = np.random.default_rng(6)
    rate = rng.choice([-0.3, -0.01, 0.0, 0.01, 0.4], size=(200, 9))
    for noise in (0.0, 0.05):
        expected = []
        for row in rate:
            signs = [np.sign(v) for v in row if abs(v) > noise]
            expected.append(sum(p != q for p, q in zip(signs, signs[1:], strict=False)))
        np.testing.assert_array_equal(sign_flips(rate, noise), expected)


def test_masked_slope_is_the_least_squares_slope_of_the_valid_samples():
    rng = np.random.default_rng(7)
    y = rng.normal(size=(50, 10))
    valid = np.arange(10)[None, :] >= rng.integers(0, 11, 50)[:, None]
    slope = masked_slope(y, valid, 0.5)
    for row, mask, s in zip(y, valid, slope, strict=True):
        t = np.arange(10)[mask] * 0.5
        assert s == (pytest.approx(np.polyfit(t, row[mask], 1)[0]) if mask.sum() >= 2 else 0.0)


def test_windows_of_several_channels_equal_one_at_a_time():
    win = RollingWindow(6, ("a", "b"))
    rng = np.random.default_rng(3)
    ids = [f"v{i}" for i in range(12)]
    for step in range(9):
        present = tuple(v for v in ids if rng.random() < 0.8 or step > 6)
        slots, _ = win.align(present)
        win.push(slots, a=rng.normal(size=len(slots)), b=rng.normal(size=len(slots)))
        (a, b), valid = win.windows(slots, ("a", "b"))
        for name, got in (("a", a), ("b", b)):
            want, want_valid = win.window(slots, name)
            np.testing.assert_array_equal(got, want)
            np.testing.assert_array_equal(valid, want_valid)


def test_bit_counts_without_numpy_2():
    words = np.array([0, 1, 3, 2**40 + 7, 2**63, 2**64 - 1], dtype=np.uint64)
    assert graph._popcount_bytes(words).tolist() == [bin(int(w)).count("1") for w in words]


def test_window_slots_follow_the_vehicles_present():
    win = RollingWindow(3, ("a",), capacity=2)
    first, gone = win.align(("x", "y", "x"))
    assert first[0] == first[2] != first[1] and gone == [], "an id given twice gets one slot"
    again, gone = win.align(("y", "z"))
    assert gone == [first[0]] and again[0] == first[1], "x left, y keeps its slot"
    assert again[1] == first[0], "z reuses the slot x freed"
    assert win.align(("y", "z"))[1] == []
    assert win.align(())[1] == again.tolist(), "everyone left"


def test_plain_python_sums_equal_the_vectorised_ones_or_hand_over():
    """Graphs of a few edges are done in plain Python: the same component sizes and
    distance sums as the numpy path, so the same closeness bit for bit; over the work
    budget it computes nothing and the numpy path answers."""
    rng = np.random.default_rng(11)
    used = handed_over = 0
    for _ in range(300):
        n = int(rng.integers(2, 90))
        side = float(rng.choice([15, 40, 120, 400]))
        x, y = rng.uniform(0, side, n), rng.uniform(0, side / rng.choice([1, 10]), n)
        pairs = neighbour_pairs(x, y, 10.0)
        if not len(pairs):
            continue
        few = graph._few_sums(pairs.tolist())
        if few is None:
            handed_over += 1
            continue
        used += 1
        verts, k, dist = graph._component_sums(n, pairs)
        want = {int(v): (int(kv), int(d)) for v, kv, d in zip(verts, k, dist, strict=True)}
        assert {v: (kv, d) for v, kv, d in zip(*few, strict=True)} == {
            v: kd for v, kd in want.items() if kd[0] > 1
        }
    assert used > 100 and handed_over > 10, (used, handed_over)
    path = np.arange(64) * 9.0
    assert graph._few_sums(neighbour_pairs(path, np.zeros(64), 10.0).tolist()) is None


def test_slopes_of_full_windows_are_those_of_the_general_form():
    """A window with every sample valid takes its slope figures from a cache: the same
    values as computing them for the mask (here: next to a partial row, which takes the
    general path)."""
    rng = np.random.default_rng(12)
    for length, dt in ((10, 0.5), (4, 1.0), (17, 0.1)):
        y = rng.normal(size=(30, length))
        full = np.ones((30, length), dtype=bool)
        mixed = full.copy()
        mixed[0, 0] = False
        cached = masked_slope(y, full, dt)
        general = masked_slope(y, mixed, dt)
        assert cached[1:].tobytes() == general[1:].tobytes()


def test_small_components_in_two_lots_give_the_same_sums(monkeypatch):
    """Beside a queue of 40 (many passes), the pairs and triples are grown in a lot of their
    own: the same closeness bit for bit as all in one lot, and as networkx's."""
    rng = np.random.default_rng(13)
    x = np.r_[np.arange(40) * 8.0, rng.uniform(0, 3000, 400)]
    y = np.r_[np.zeros(40), rng.uniform(100, 130, 400)]
    pairs = neighbour_pairs(x, y, 10.0)
    assert len(pairs) > graph._FEW_EDGES, "the numpy path"
    two_lots = closeness(len(x), pairs)
    monkeypatch.setattr(graph, "_FEW_HOPS_SIZE", graph._WORD)
    assert closeness(len(x), pairs).tobytes() == two_lots.tobytes()
    np.testing.assert_allclose(two_lots, reference_closeness(x, y, 10.0), rtol=1e-12, atol=1e-15)
