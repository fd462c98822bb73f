"""Benchmark: the controller at city scale against SUMO's own rules, measured in one run.

A ``netgenerate`` grid of right_before_left junctions (every one under control with
``junctions: auto``), Poisson flows at its fringe sized to ``--vehicles`` over the demand
period, full compliance. For each size: SUMO's own rules and ``gameplan`` on libsumo (the
same scenario and seed), with the wall time of the steps after ``--warmup`` split into
phases (SUMO step, state read, profiles, auctions and commands, simulated drivers, applying
commands); at ``--traci-at`` vehicles also ``gameplan`` over TraCI. Ratios, not absolute
times, are the result: the machine is noisy, so each figure is the median of ``--repeats``.

    python tools/bench_city.py --grid 20x20 --vehicles 1000 3000 6000 --duration 600

Last line: ``overhead_ratio=<gameplan / sumo wall time of the steps after warm-up, at the
size given by --ratio-at>``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

from gameplan_sumo.config import load_scenario
from gameplan_sumo.control.bidding import ProfileBids
from gameplan_sumo.control.turns import TurnController
from gameplan_sumo.drivers.reactions import Drivers
from gameplan_sumo.run import prepare_run, run
from gameplan_sumo.sumo import backend as backends
from gameplan_sumo.sumo.binaries import binary, sumo_version

#: (class, method, phase): the calls whose time is attributed to a phase.
PHASES = (
    (backends.LibsumoBackend, "step", "SUMO step"),
    (backends.TraciBackend, "step", "SUMO step"),
    (backends.LibsumoBackend, "snapshot", "state read"),
    (backends.TraciBackend, "snapshot", "state read"),
    (ProfileBids, "observe", "profiles"),
    (TurnController, "decide", "controller (incl. profiles)"),
    (Drivers, "step", "simulated drivers"),
    (backends.LibsumoBackend, "apply", "apply commands"),
    (backends.TraciBackend, "apply", "apply commands"),
)


class PhaseTimer:
    """Wraps the phase methods; adds up their wall time once the clock passes ``warmup_s``.

    The run's wall time is the whole step loop (from one SUMO step to the next: everything the
    run does per step, the deadlock detector and bookkeeping included), not a sum of phases.
    """

    def __init__(self, warmup_s: float, clock: Callable[[], float] = time.perf_counter) -> None:
        self.warmup_s = warmup_s
        self.clock = clock
        self.totals: dict[str, float] = defaultdict(float)
        self.sim_time_s = 0.0
        self.steps = 0
        self.vehicles = 0
        self._saved: list[tuple[type, str, Callable]] = []
        self._loop_started: float | None = None

    def __enter__(self) -> PhaseTimer:
        for cls, name, phase in PHASES:
            original = getattr(cls, name)
            self._saved.append((cls, name, original))
            setattr(cls, name, self._wrap(original, phase))
        return self

    def __exit__(self, *exc: object) -> None:
        for cls, name, original in reversed(self._saved):
            setattr(cls, name, original)

    def _wrap(self, original: Callable, phase: str) -> Callable:
        timer = self

        def timed(obj, *args, **kwargs):
            started = timer.clock()
            if phase == "SUMO step":
                if timer._loop_started is not None and timer.sim_time_s >= timer.warmup_s:
                    timer.totals["step loop"] += started - timer._loop_started
                timer._loop_started = started
            result = original(obj, *args, **kwargs)
            if phase == "state read":
                timer.sim_time_s = result.time_s
                if result.time_s >= timer.warmup_s:
                    timer.steps += 1
                    timer.vehicles += len(result)
            if timer.sim_time_s >= timer.warmup_s:
                timer.totals[phase] += timer.clock() - started
            return result

        return timed

    @property
    def total_s(self) -> float:
        """Wall time of the measured steps: the whole step loop."""
        return self.totals["step loop"]

    @property
    def breakdown(self) -> dict[str, float]:
        """Phase -> wall time [s]; "other" is the loop's time outside the timed phases
        (deadlock detection, observers, bookkeeping)."""
        t = {k: v for k, v in self.totals.items() if k != "step loop"}
        nested = t.get("profiles", 0.0)  # inside the controller's time
        t["other (deadlock detector, bookkeeping)"] = self.total_s - (sum(t.values()) - nested)
        return t


def build_grid(nx: int, ny: int, folder: Path) -> Path:
    path = folder / f"grid{nx}x{ny}.net.xml"
    cmd = [
        binary("netgenerate"),
        "--grid",
        "--grid.x-number",
        str(nx),
        "--grid.y-number",
        str(ny),
        "--grid.length",
        "120",
        "--grid.attach-length",
        "100",
        "--default-junction-type",
        "right_before_left",
        "--no-turnarounds",
        "true",
        "--seed",
        "1",
        "-o",
        str(path),
    ]
    subprocess.run(cmd, check=True, capture_output=True)
    return path


def measure(net: Path, strategy: str, backend: str, rate: float, args, out: Path) -> PhaseTimer:
    scenario = load_scenario(
        "intersection",
        [
            f"network={net}",
            "junctions=auto",
            f"strategy={strategy}",
            "compliance=full",
            f"duration_s={args.warmup + args.duration}",
            "drain_s=0",
            f"demand.veh_per_hour={rate:.3f}",
            "drivers.aggressive_share=0.33",
            f"seed={args.seed}",
        ],
    )
    prep = prepare_run(scenario)
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    with PhaseTimer(args.warmup, clock) as timer:
        run(prep, out, backend=backend)
    return timer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", default="20x20", help="junctions, e.g. 20x20")
    ap.add_argument("--vehicles", type=int, nargs="+", default=[1000, 3000, 6000])
    ap.add_argument("--duration", type=float, default=600.0, help="measured period [s]")
    ap.add_argument("--warmup", type=float, default=300.0, help="unmeasured start [s]")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--traci-at", type=int, default=3000, help="also TraCI at this size (0: no)")
    ap.add_argument("--ratio-at", type=int, default=3000)
    ap.add_argument(
        "--clock",
        choices=("wall", "cpu"),
        default="wall",
        help="wall: elapsed time (the result); cpu: this process's CPU time, steadier on a "
        "busy machine, for comparing code changes (libsumo only: TraCI's SUMO is another process)",
    )
    args = ap.parse_args()
    nx, ny = (int(x) for x in args.grid.lower().split("x"))
    print(f"SUMO {sumo_version()}, grid {nx}x{ny} right_before_left, full compliance, step 0.5 s")
    ratios: dict[int, float] = {}
    with tempfile.TemporaryDirectory(prefix="bench-city-") as tmp:
        folder = Path(tmp)
        net = build_grid(nx, ny, folder)
        entries = len(
            prepare_run(
                load_scenario("intersection", [f"network={net}", "junctions=auto", "duration_s=10"])
            ).network.source_edges
        )
        for n in args.vehicles:
            rate = n / entries / ((args.warmup + args.duration) / 3600.0)
            cases = [("sumo", "libsumo"), ("gameplan", "libsumo")]
            if n == args.traci_at and args.clock == "wall":
                cases.append(("gameplan", "traci"))
            results: dict[tuple[str, str], list[PhaseTimer]] = defaultdict(list)
            for k in range(args.repeats):
                for strategy, backend in cases:
                    out = folder / f"{n}-{strategy}-{backend}-{k}"
                    results[(strategy, backend)].append(
                        measure(net, strategy, backend, rate, args, out)
                    )
            walls = {c: statistics.median(t.total_s for t in ts) for c, ts in results.items()}
            base = walls[("sumo", "libsumo")]
            sample = results[("gameplan", "libsumo")][0]
            mean_present = sample.vehicles / max(sample.steps, 1)
            print(
                f"\n{n} vehicles ({rate:.0f} veh/h per entry x {entries} entries), "
                f"{mean_present:.0f} in the network on average over the measured "
                f"{args.duration:.0f} s (median of {args.repeats})"
            )
            for (strategy, backend), wall in walls.items():
                print(
                    f"  {strategy:<9} {backend:<8} {wall:8.2f} s  ratio {wall / base:5.2f}  "
                    f"{1000 * wall / max(sample.steps, 1):7.2f} ms/step"
                )
            native = results[("sumo", "libsumo")][0].breakdown
            print(f"    {'phase':<40} {'gameplan':>9} {'x sumo':>7} {'sumo':>9}")
            for phase, total in sorted(sample.breakdown.items(), key=lambda kv: -kv[1]):
                print(
                    f"    {phase:<40} {total:8.2f}s {total / base:7.2f} "
                    f"{native.get(phase, 0.0):8.2f}s"
                )
            if ("gameplan", "traci") in walls:
                traci = walls[("gameplan", "traci")] / walls[("gameplan", "libsumo")]
                print(f"  traci / libsumo (gameplan): {traci:.2f}")
            ratios[n] = walls[("gameplan", "libsumo")] / base
    at = args.ratio_at if args.ratio_at in ratios else args.vehicles[-1]
    print(f"overhead_ratio={ratios[at]:.3f}")


if __name__ == "__main__":
    main()
