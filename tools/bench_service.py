"""Decision-service load test: latency and throughput over loopback, beside the in-process
decision time.

Starts ``gameplan-sumo serve`` in a child process on 127.0.0.1 and, from this process,
posts complete observation batches for the bundled crossing (junction C) with 8 active
vehicles (one lead per incoming lane, all inside the control zone; a vehicle that reaches
the stop line is replaced by a new one, so auctions keep happening):

1. paced at ``--rate`` requests/s (default 200) for ``--requests`` batches, ``--repeats``
   times: p50/p99 latency [ms] per repeat and their medians;
2. unpaced: sustained requests/s and vehicle observations/s;
3. the same batches decided by the same controller in this process (no HTTP): p50/p99 [ms].

Bounded: every phase stops after ``--requests`` batches or ``--max-s`` seconds. The last
line is ``p99_ms=<float>`` (the median p99 of the paced repeats).

    python tools/bench_service.py [--rate 200] [--requests 2000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from gameplan_sumo.behavior import BehaviorConfig, context_for
from gameplan_sumo.control import ControlConfig, StrategyContext, strategy_factory
from gameplan_sumo.model.seeds import SeedPlan
from gameplan_sumo.model.snapshot import Snapshot
from gameplan_sumo.service.client import ServiceClient, registration_for
from gameplan_sumo.service.process import service_process
from gameplan_sumo.service.wire import snapshot_to_vehicles
from gameplan_sumo.sumo.netread import load_network_model
from gameplan_sumo.sumo.networks import build_network

STEP_S = 0.5
SPEED_M_S = 5.0


def make_context(seed: int = 1) -> StrategyContext:
    network = load_network_model(build_network("intersection"), ["C"])
    return StrategyContext(
        network=network,
        control=ControlConfig(),
        concurrent=True,
        behavior=BehaviorConfig(),
        profile_context=context_for(network, STEP_S, None),
        rng=SeedPlan(seed).rng("control"),
    )


def traffic(context: StrategyContext, steps: int) -> list[Snapshot]:
    """``steps`` snapshots of 8 vehicles driving towards the stop lines of C's 8 lanes."""
    junction = context.network.junctions["C"]
    lanes = list(zip(junction.incoming_lanes, junction.incoming_lane_length_m, strict=True))
    heading = {link.from_lane: link.to_edge for link in junction.links}
    serial = [0] * len(lanes)
    pos = [length - 45.0 + 4.0 * k for k, (_, length) in enumerate(lanes)]
    out = []
    for step in range(steps):
        for k, (_, length) in enumerate(lanes):
            pos[k] += SPEED_M_S * STEP_S
            if pos[k] > length - 1.0:  # reached the stop line: a new vehicle behind it
                pos[k], serial[k] = length - 48.0, serial[k] + 1
        ids = tuple(f"{lane}.{serial[k]}" for k, (lane, _) in enumerate(lanes))
        p = np.array(pos)
        out.append(
            Snapshot(
                step * STEP_S,
                ids,
                p.copy(),
                np.arange(len(lanes), dtype=float) * 10.0,
                np.full(len(lanes), SPEED_M_S),
                np.zeros(len(lanes)),
                tuple(lane for lane, _ in lanes),
                p,
                tuple(heading.get(lane, "") for lane, _ in lanes),
            )
        )
    return out


def percentiles(samples_s: list[float]) -> tuple[float, float]:
    ms = np.asarray(samples_s) * 1e3
    return float(np.percentile(ms, 50)), float(np.percentile(ms, 99))


def post_all(client: ServiceClient, area: str, snaps, rate: float | None, max_s: float):
    """Post every snapshot (at ``rate`` per second, or as fast as answered); latencies [s]."""
    latencies, started = [], time.perf_counter()
    for k, snap in enumerate(snaps):
        if rate:
            wait = started + k / rate - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
        body = {"area": area, "time_s": snap.time_s, "complete": True}
        body["vehicles"] = snapshot_to_vehicles(snap)
        t0 = time.perf_counter()
        client.post("/v1/observations", body)
        latencies.append(time.perf_counter() - t0)
        if time.perf_counter() - started > max_s:
            break
    return latencies, time.perf_counter() - started


def register(client: ServiceClient, context: StrategyContext) -> str:
    return client.post("/v1/junctions", registration_for("gameplan", context, 1, "bench"))["area"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rate", type=float, default=200.0, help="paced requests/s")
    parser.add_argument("--requests", type=int, default=2000, help="batches per phase")
    parser.add_argument("--repeats", type=int, default=3, help="paced repeats")
    parser.add_argument("--max-s", type=float, default=30.0, help="time limit per phase [s]")
    args = parser.parse_args()
    snaps = traffic(make_context(), args.requests)

    inproc = []
    controller = strategy_factory("gameplan")(make_context())
    for snap in snaps:
        t0 = time.perf_counter()
        controller.decide(snap)
        inproc.append(time.perf_counter() - t0)

    paced = []
    with service_process() as url:
        client = ServiceClient(url)
        for _ in range(args.repeats):
            area = register(client, make_context())
            latencies, elapsed = post_all(client, area, snaps, args.rate, args.max_s)
            paced.append((*percentiles(latencies), len(latencies) / elapsed))
        area = register(client, make_context())
        latencies, elapsed = post_all(client, area, snaps, None, args.max_s)
        client.close()
    flat_p50, flat_p99 = percentiles(latencies)
    flat_rate = len(latencies) / elapsed

    print(f"junction C, {len(snaps[0])} active vehicles, {len(snaps)} batches per phase")
    for k, (p50, p99, rate) in enumerate(paced, 1):
        print(f"paced repeat {k}: {rate:7.1f} req/s  p50 {p50:6.3f} ms  p99 {p99:6.3f} ms")
    med = [statistics.median(x) for x in zip(*paced, strict=True)]
    print(f"paced median:   {med[2]:7.1f} req/s  p50 {med[0]:6.3f} ms  p99 {med[1]:6.3f} ms")
    print(
        f"unpaced:        {flat_rate:7.1f} req/s = {flat_rate * len(snaps[0]):.0f} observations/s"
        f"  p50 {flat_p50:6.3f} ms  p99 {flat_p99:6.3f} ms"
    )
    in_p50, in_p99 = percentiles(inproc)
    print(
        f"in process:     decide() p50 {in_p50:6.3f} ms  p99 {in_p99:6.3f} ms"
        f"  ({len(controller.events.auctions)} auctions in {len(snaps)} batches)"
    )
    print(f"service overhead at p50: {med[0] - in_p50:.3f} ms")
    print(f"p99_ms={med[1]:.3f}")


if __name__ == "__main__":
    main()
