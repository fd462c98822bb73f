"""Benchmark: CMetric profile update time per step, and the ratio to the networkx reference.

Synthetic city-like layout: a grid of two-way streets (100 m blocks, two lanes each way)
at a constant density, vehicles driving along them at 5-15 m/s with occasional lane
changes. For N vehicles the grid grows so that density stays the same. Each step of the
fast path is timed (median over steps after the window has filled); the reference
(brute-force neighbours, Python sets, networkx closeness) runs on the same snapshots.

    python tools/bench_profiles.py            # last line: ms_per_step_1000=<float>

Then the closeness step alone on service-sized batches (``--batches``), at the benchmark's
density and at four times it, in microseconds per vehicle.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from gameplan_sumo.behavior import BehaviorConfig, ProfileContext
from gameplan_sumo.behavior.cmetric import CMetricProfile, closeness, neighbour_pairs
from gameplan_sumo.behavior.reference import ReferenceCentralities
from gameplan_sumo.model.snapshot import Snapshot

DT = 0.5  # [s]
BLOCK_M = 100.0
LANE_M = 3.2
VEHICLES_PER_KM_LANE = 16.0  # moderate urban density


def city(n: int, steps: int, seed: int = 0, per_km_lane: float = VEHICLES_PER_KM_LANE):
    """``steps`` snapshots of ``n`` vehicles on a square street grid."""
    rng = np.random.default_rng(seed)
    lanes_km = n / per_km_lane
    streets = max(2, int(np.ceil(np.sqrt(lanes_km * 1000 / (2 * 4 * BLOCK_M)))))  # per direction
    length = streets * BLOCK_M
    horizontal = rng.random(n) < 0.5
    street = rng.integers(streets, size=n) * BLOCK_M
    lane = rng.integers(4, size=n)  # 0, 1 one way; 2, 3 the other
    direction = np.where(lane < 2, 1.0, -1.0)
    s = rng.uniform(0, length, n)
    speed = rng.uniform(5, 15, n)
    ids = tuple(f"veh{i}" for i in range(n))
    lane_ids = tuple(f"street{int(st)}_{int(ln)}" for st, ln in zip(street, lane, strict=True))
    out = []
    for t in range(steps):
        s = (s + direction * speed * DT) % length
        change = rng.random(n) < 0.01
        lane = np.where(change, lane ^ 1, lane)
        offset = (lane - 1.5) * LANE_M
        x = np.where(horizontal, s, street + offset)
        y = np.where(horizontal, street + offset, s)
        out.append(
            Snapshot(t * DT, ids, x, y, speed + rng.normal(0, 0.3, n), np.zeros(n), lane_ids, s)
        )
    return out


def time_fast(snaps: list[Snapshot], warmup: int, clock=time.perf_counter) -> list[float]:
    profile = CMetricProfile(BehaviorConfig(), ProfileContext(DT, {}))
    times = []
    for k, snap in enumerate(snaps):
        t0 = clock()
        profile.update(snap)
        if k >= warmup:
            times.append(clock() - t0)
    return times


def time_reference(snaps: list[Snapshot], clock=time.perf_counter) -> list[float]:
    ref = ReferenceCentralities(BehaviorConfig().radius_m)
    times = []
    for snap in snaps:
        t0 = clock()
        ref.update(snap)
        times.append(clock() - t0)
    return times


def closeness_scaling(sizes: list[int], clock) -> None:
    """The closeness step alone on batches like the service's (up to 2,000 vehicles), at the
    benchmark's density and at a congested one: time per vehicle should not grow with n."""
    print(
        f"\n{'vehicles':>8}  {'veh/lane-km':>11}  {'largest comp.':>13}  {'closeness us/veh':>16}"
    )
    for density in (VEHICLES_PER_KM_LANE, 4 * VEHICLES_PER_KM_LANE):
        for n in sizes:
            times, largest = [], 0
            for snap in city(n, 20, per_km_lane=density):
                pairs = neighbour_pairs(snap.x_m, snap.y_m, BehaviorConfig().radius_m)
                t0 = clock()
                closeness(n, pairs)
                times.append(clock() - t0)
                largest = max(largest, _largest_component(n, pairs))
            us = statistics.median(times) * 1e6 / n
            print(f"{n:>8}  {density:>11.0f}  {largest:>13}  {us:>16.2f}")


def _largest_component(n: int, pairs: np.ndarray) -> int:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    adj = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return int(np.bincount(connected_components(adj, directed=False)[1]).max())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 5000])
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument(
        "--batches",
        type=int,
        nargs="*",
        default=[500, 1000, 2000],
        help="also time the closeness step alone at these sizes (none: skip)",
    )
    ap.add_argument(
        "--clock",
        choices=["wall", "cpu"],
        default="wall",
        help="cpu: this process's CPU time (steadier on a machine shared with other work)",
    )
    args = ap.parse_args()
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    warmup = int(BehaviorConfig().window_s / DT)
    print(
        f"{'vehicles':>8}  {'fast ms/step (median)':>22}  {'networkx ms/step':>17}  {'speedup':>8}"
    )
    results = {}
    for n in args.sizes:
        snaps = city(n, args.steps + warmup)
        fast = statistics.median(time_fast(snaps, warmup, clock)) * 1e3
        ref_steps = max(2, min(args.steps, 20000 // n))  # the reference is O(N^2): fewer steps
        ref = statistics.median(time_reference(snaps[:ref_steps], clock)) * 1e3
        results[n] = fast
        print(f"{n:>8}  {fast:>22.2f}  {ref:>17.1f}  {ref / fast:>7.0f}x")
    if args.batches:
        closeness_scaling(args.batches, clock)
    if 1000 in results:
        print(f"ms_per_step_1000={results[1000]:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
