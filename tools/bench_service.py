"""Decision-service load test: latency and throughput over loopback, beside the in-process
decision time.

Starts ``gameplan-sumo serve`` in a child process on 127.0.0.1 and, from this process,
posts complete observation batches for the bundled crossing (junction C) with 8 active
vehicles (one lead per incoming lane, all inside the control zone; a vehicle that reaches
the stop line is replaced by a new one, so auctions keep happening):

1. paced at ``--rate`` requests/s (default 200) for ``--requests`` batches, ``--repeats``
   times: p50/p99 latency [ms] per repeat and their medians;
2. unpaced: sustained requests/s and vehicle observations/s;
3. the same batches decided by the same controller in this process (no HTTP): p50/p99 [ms];
4. heavy neighbour: a second area (the same junction model) posts batches of
   ``--heavy-vehicles`` (2,000) vehicles back to back from another process, a dense city
   (rows of vehicles 8 m apart, rows 20 m apart, all moving) around the crossing, while the
   small area is paced as in 1: the small area's p99 [ms] and the heavy batches' times;
5. the memory an area holds per tracked vehicle (tracemalloc, in this process).

Bounded: every phase stops after ``--requests`` batches or ``--max-s`` seconds. Prints
``p99_ms=<float>`` (the median p99 of the paced repeats), ``batch2000_ms=<float>`` (median
time to answer one heavy batch, as its client sees it) and last ``neighbour_p99_ms=<float>``.

    python tools/bench_service.py [--rate 200] [--requests 2000] [--repeats 3] [--area-processes]
"""

from __future__ import annotations

import argparse
import gc
import json
import multiprocessing
import statistics
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from gameplan_sumo.behavior import BehaviorConfig, context_for
from gameplan_sumo.control import ControlConfig, StrategyContext, strategy_factory
from gameplan_sumo.model.seeds import SeedPlan
from gameplan_sumo.model.snapshot import Snapshot
from gameplan_sumo.service.building import build_area
from gameplan_sumo.service.client import ServiceClient
from gameplan_sumo.service.process import service_process
from gameplan_sumo.service.remote import registration_for
from gameplan_sumo.service.schema import Registration
from gameplan_sumo.service.settings import ServiceSettings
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


def city(snap: Snapshot, step: int, vehicles: int) -> list[dict]:
    """``snap``'s vehicles and a dense city of others up to ``vehicles`` (rows of vehicles
    8 m apart, rows 20 m apart, all moving 2.5 m per step), as observation records."""
    records = snapshot_to_vehicles(snap)
    for k in range(vehicles - len(records)):
        row, col = divmod(k, 50)
        x = -200.0 + 8.0 * col + (2.5 * step) % 8.0
        records.append(
            {
                "id": f"city{k}",
                "x_m": x,
                "y_m": -400.0 + 20.0 * row,
                "speed_m_s": 5.0,
                "heading_deg": 90.0,
                "lane": f"street{row}_0",
                "lane_pos_m": x + 200.0,
                "next_edge": "",
            }
        )
    return records


def post_all(client: ServiceClient, area: str, key: str, snaps, rate: float | None, max_s: float):
    """Post every snapshot (at ``rate`` per second, or as fast as answered); latencies [s]
    and the server's decision times [ms]."""
    latencies, decide_ms, started = [], [], time.perf_counter()
    for k, snap in enumerate(snaps):
        if rate:
            wait = started + k / rate - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
        body = {"area": area, "time_s": snap.time_s, "complete": True}
        body["vehicles"] = snapshot_to_vehicles(snap)
        t0 = time.perf_counter()
        answer = client.post("/v1/observations", body, key=key)
        latencies.append(time.perf_counter() - t0)
        decide_ms.append(answer["decide_ms"])
        if time.perf_counter() - started > max_s:
            break
    return latencies, time.perf_counter() - started, decide_ms


def register(client: ServiceClient, context: StrategyContext) -> tuple[str, str]:
    """A new area for the crossing (server-issued id); (its id, its key)."""
    registration = registration_for("gameplan", context, 1, "")
    del registration["area"]
    answer = client.post("/v1/areas", registration)
    return answer["area"], answer["key"]


def flood(url: str, area: str, key: str, bodies: list[bytes], max_s: float, out) -> None:
    """Post the heavy area's batches back to back (in a process of its own, so that its
    client's work does not slow the small area's client); latencies [s] and decision
    times [ms] go to ``out``."""
    client = ServiceClient(url)
    latencies, decide_ms, started, k = [], [], time.perf_counter(), 0
    while time.perf_counter() - started < max_s:
        head = json.dumps({"area": area, "time_s": k * STEP_S, "complete": True})
        body = head[:-1].encode() + b', "vehicles": ' + bodies[k % len(bodies)] + b"}"
        t0 = time.perf_counter()
        status, answer, _ = client.call_raw("POST", "/v1/observations", body, key)
        latencies.append(time.perf_counter() - t0)
        if status != 200:
            raise RuntimeError(f"heavy batch refused: {status} {answer}")
        decide_ms.append(answer["decide_ms"])
        k += 1
    client.close()
    out.put((latencies, decide_ms))


def heavy_neighbour(url: str, snaps, args) -> tuple[list[float], list[float], list[float]]:
    """The small area paced while a heavy one posts back to back: (small latencies [s],
    heavy latencies [s], heavy decision times [ms])."""
    client = ServiceClient(url)
    heavy_area, heavy_key = register(client, make_context())
    small_area, small_key = register(client, make_context())
    # 32 steps of the city, encoded once (vehicles move on; a step's ids and lanes repeat)
    bodies = [json.dumps(city(snaps[k], k, args.heavy_vehicles)).encode() for k in range(32)]
    out = multiprocessing.get_context("spawn").Queue()
    duration_s = args.requests / args.rate + 2.0
    proc = multiprocessing.get_context("spawn").Process(
        target=flood, args=(url, heavy_area, heavy_key, bodies, duration_s, out)
    )
    proc.start()
    time.sleep(1.5)  # the heavy area is under way
    small, _, _ = post_all(client, small_area, small_key, snaps, args.rate, args.max_s)
    heavy, heavy_decide = out.get(timeout=args.max_s + 60)
    proc.join()
    client.close()
    return small, heavy, heavy_decide


def bytes_per_vehicle(snaps, vehicles: int) -> float:
    """Memory an area (gameplan) holds per tracked vehicle after 20 batches of a city of
    ``vehicles`` [bytes], traced by tracemalloc, in this process."""
    registration = Registration.model_validate(registration_for("gameplan", make_context(), 1, "m"))
    bodies = [
        json.dumps({"area": "m", "time_s": k * STEP_S, "complete": True,
                    "vehicles": city(snaps[k], k, vehicles)}).encode()
        for k in range(20)
    ]  # fmt: skip
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    area = build_area(registration, "m", ServiceSettings(), None)
    for body in bodies:
        area.observe_body(body, vehicles)
    gc.collect()
    held = tracemalloc.get_traced_memory()[0] - base
    tracemalloc.stop()
    return held / vehicles


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rate", type=float, default=200.0, help="paced requests/s")
    parser.add_argument("--requests", type=int, default=2000, help="batches per phase")
    parser.add_argument("--repeats", type=int, default=3, help="paced repeats")
    parser.add_argument("--max-s", type=float, default=30.0, help="time limit per phase [s]")
    parser.add_argument("--heavy-vehicles", type=int, default=2000, help="heavy area's batch")
    parser.add_argument(
        "--area-processes", action="store_true", help="serve with area_processes: true"
    )
    args = parser.parse_args()
    snaps = traffic(make_context(), args.requests)

    inproc = []
    controller = strategy_factory("gameplan")(make_context())
    for snap in snaps:
        t0 = time.perf_counter()
        controller.decide(snap)
        inproc.append(time.perf_counter() - t0)

    paced = []
    folder = tempfile.TemporaryDirectory()
    config = Path(folder.name) / "service.yaml"
    config.write_text(f"area_processes: {str(args.area_processes).lower()}\n")
    with folder, service_process("--config", str(config)) as url:
        client = ServiceClient(url)
        for _ in range(args.repeats):
            area, key = register(client, make_context())
            latencies, elapsed, _ = post_all(client, area, key, snaps, args.rate, args.max_s)
            paced.append((*percentiles(latencies), len(latencies) / elapsed))
        area, key = register(client, make_context())
        latencies, elapsed, _ = post_all(client, area, key, snaps, None, args.max_s)
        client.close()
        small, heavy, heavy_decide = heavy_neighbour(url, snaps, args)
    flat_p50, flat_p99 = percentiles(latencies)
    flat_rate = len(latencies) / elapsed

    mode = "areas in worker processes" if args.area_processes else "areas in the service process"
    print(f"junction C, {len(snaps[0])} active vehicles, {len(snaps)} batches per phase; {mode}")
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
    n_p50, n_p99 = percentiles(small)
    h_p50, h_p99 = percentiles(heavy)
    print(
        f"heavy neighbour: {len(heavy)} batches of {args.heavy_vehicles} vehicles, answered in"
        f" p50 {h_p50:.1f} ms p99 {h_p99:.1f} ms (decide() p50 "
        f"{statistics.median(heavy_decide):.1f} ms); small area p50 {n_p50:.3f} ms"
    )
    per_vehicle = [bytes_per_vehicle(snaps, n) for n in (500, 2000)]
    print(
        f"memory per tracked vehicle: {per_vehicle[0]:.0f} B (500), {per_vehicle[1]:.0f} B (2,000)"
    )
    print(f"p99_ms={med[1]:.3f}")
    print(f"batch2000_ms={h_p50:.3f}")
    print(f"neighbour_p99_ms={n_p99:.3f}")


if __name__ == "__main__":
    main()
