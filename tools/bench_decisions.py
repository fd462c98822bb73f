"""Benchmark: the time of one step's decision at one busy junction, pacing on.

Runs the bundled crossing (junction C) in libsumo at ``--veh-per-hour`` in all (2,000 by
default, spread over its four approaches) under ``--strategy`` (``gameplan`` by default) with
``control.pacing: advisory``, and records the controller as it was before each step's decision (a deep copy)
with that step's snapshot, for steps with at least ``--min-agents`` vehicles in range (on
C's incoming lanes within ``control.pacing_lookahead_m`` of the stop line, or on the
junction). Then, SUMO closed, it times ``decide(snapshot)`` on a fresh copy of each recorded
controller ``--repeats`` times: the figure is the controller's decision (profiles, auction,
release rules, slots and speed plans), not SUMO. Prints p50/p99 [ms] per round, vehicles in
range per step, the commit, the same states decided with the pacer taken away (what pacing
adds), and last ``decide_ms_p99=<median over rounds of the p99>`` (wall time, or with
``--clock cpu`` this process's CPU time).

    python tools/bench_decisions.py [--veh-per-hour 2000] [--steps 200] [--repeats 5] [--rounds 5]

``--profile`` runs the timed decisions once under cProfile and prints the costliest calls;
``--breakdown`` prints the mean CPU time of the decision's main phases.
"""

from __future__ import annotations

import argparse
import copy
import gc
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from gameplan_sumo.config import load_scenario
from gameplan_sumo.control.turns import TurnController
from gameplan_sumo.model.commands import SetSpeed
from gameplan_sumo.model.snapshot import Snapshot
from gameplan_sumo.run import prepare_run, run
from gameplan_sumo.run.loop import in_process_controller

JUNCTION = "C"


def commit() -> str:
    """The checkout's commit (``+dirty`` with uncommitted changes)."""
    here = Path(__file__).resolve().parent
    sha = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True, text=True
    ).stdout.strip()
    dirty = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=no"],
        cwd=here,
        capture_output=True,
        text=True,
    ).stdout.strip()
    return sha + ("+dirty" if dirty else "")


class Recorder:
    """Watches each step (before the controller decides on it) and keeps a copy of the
    controller with the snapshot, for steps with at least ``min_agents`` vehicles in range."""

    def __init__(self, min_agents: int, steps: int, warmup_s: float) -> None:
        self.min_agents, self.steps, self.warmup_s = min_agents, steps, warmup_s
        self.controller: TurnController | None = None
        self.samples: list[tuple[TurnController, Snapshot, int]] = []

    def make_controller(self, strategy: str, context: object) -> TurnController:
        controller = in_process_controller(strategy, context)
        assert isinstance(controller, TurnController)
        self.controller = controller
        return controller

    def in_range(self, snap: Snapshot) -> int:
        """Vehicles on C's incoming lanes within the look-ahead of the stop line, or on C."""
        c = self.controller
        assert c is not None
        net, lookahead = c.network, c.settings.pacing_lookahead_m
        t = net.index.traffic(snap)[JUNCTION]
        near = sum(
            1
            for lane, idx in t.on_lanes.items()
            for i in idx
            if net.stop_line_m[lane] - float(snap.lane_pos_m[i]) <= lookahead
        )
        return near + len(t.inside)

    def observe(self, snap: Snapshot) -> None:
        if len(self.samples) >= self.steps or snap.time_s < self.warmup_s:
            return
        n = self.in_range(snap)
        if n >= self.min_agents:
            self.samples.append((copy.deepcopy(self.controller), snap, n))


def time_decisions(
    samples: list[tuple[TurnController, Snapshot, int]], repeats: int, paced: bool = True
) -> tuple[list[float], list[float]]:
    """Wall and CPU time of ``decide`` on a fresh copy of each sample, ``repeats`` times
    [ms]; ``paced=False``: with the copies' pacer taken away (holds only, same states)."""
    wall: list[float] = []
    cpu: list[float] = []
    for _ in range(repeats):
        copies = [(copy.deepcopy(c), s) for c, s, _ in samples]
        if not paced:
            for c, _ in copies:
                c.pacer = None
        gc.collect()
        gc.disable()
        try:
            for c, s in copies:
                t0, c0 = time.perf_counter(), time.process_time()
                c.decide(s)
                cpu.append((time.process_time() - c0) * 1e3)
                wall.append((time.perf_counter() - t0) * 1e3)
        finally:
            gc.enable()
    return wall, cpu


#: (class, method) -> the share of the decision it is reported as, with ``--breakdown``.
PHASES = (
    ("gameplan_sumo.control.bidding", "ProfileBids", "observe", "profiles (bidder.observe)"),
    ("gameplan_sumo.control.auctioneer", "Auctioneer", "hold", "auctions"),
    ("gameplan_sumo.control.pacing", "Pacer", "advise", "pacing (slots and plans)"),
    ("gameplan_sumo.control.state", "JunctionState", "whereabouts", "where released ones are"),
    ("gameplan_sumo.model.agents", "ActiveAgentIndex", "traffic", "traffic by junction"),
)


def breakdown(samples: list[tuple[TurnController, Snapshot, int]]) -> None:
    """Mean CPU time per decision of each of ``PHASES`` [ms], on all steps and on the
    slowest 5 %."""
    import importlib

    spent: dict[str, float] = {}
    originals = []
    for module, cls_name, method, label in PHASES:
        cls = getattr(importlib.import_module(module), cls_name)
        f = getattr(cls, method)
        originals.append((cls, method, f))

        def timed(*a, _f=f, _label=label, **k):
            c0 = time.process_time()
            try:
                return _f(*a, **k)
            finally:
                spent[_label] = spent.get(_label, 0.0) + time.process_time() - c0

        setattr(cls, method, timed)
    rows = []
    try:
        copies = [(copy.deepcopy(c), s) for c, s, _ in samples]
        for c, s in copies:
            spent.clear()
            c0 = time.process_time()
            c.decide(s)
            rows.append((time.process_time() - c0, dict(spent)))
    finally:
        for cls, method, f in originals:
            setattr(cls, method, f)
    rows.sort(key=lambda r: r[0])
    for name, part in (("all steps", rows), ("slowest 5 %", rows[int(0.95 * len(rows)) :])):
        total = statistics.mean(r[0] for r in part) * 1e3
        shares = ", ".join(
            f"{label} {statistics.mean(r[1].get(label, 0.0) for r in part) * 1e3:.3f}"
            for *_, label in PHASES
        )
        print(f"breakdown, {name}: decide {total:.3f} ms CPU of which {shares} ms")


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    k = min(len(ordered) - 1, max(0, round(q / 100.0 * (len(ordered) - 1))))
    return ordered[k]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--veh-per-hour", type=float, default=2000.0, help="in all [veh/h]")
    ap.add_argument("--min-agents", type=int, default=20)
    ap.add_argument("--steps", type=int, default=200, help="steps recorded")
    ap.add_argument("--warmup", type=float, default=60.0, help="simulated warm-up [s]")
    ap.add_argument("--duration", type=float, default=900.0, help="longest run [s]")
    ap.add_argument("--repeats", type=int, default=5, help="timings of each step a round")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--strategy", default="gameplan", help="a turn-order strategy")
    ap.add_argument("--profile", action="store_true", help="cProfile report")
    ap.add_argument("--breakdown", action="store_true", help="CPU time by phase")
    ap.add_argument(
        "--clock",
        choices=("wall", "cpu"),
        default="wall",
        help="the clock of the last line (cpu: this process's CPU time, which leaves out "
        "time the shared machine gave to other processes)",
    )
    args = ap.parse_args()

    scenario = load_scenario(
        "intersection",
        [
            f"strategy={args.strategy}",
            "control.pacing=advisory",
            f"demand.veh_per_hour={args.veh_per_hour / 4.0}",
            f"duration_s={args.duration}",
            "drain_s=0",
            f"seed={args.seed}",
        ],
    )
    recorder = Recorder(args.min_agents, args.steps, args.warmup)
    with tempfile.TemporaryDirectory() as tmp:
        run(
            prepare_run(scenario),
            Path(tmp) / "run",
            observers=[recorder],
            make_controller=recorder.make_controller,
        )
    samples = recorder.samples
    if not samples:
        raise SystemExit(f"no step had {args.min_agents} vehicles in range: raise --veh-per-hour")
    counts = [n for *_, n in samples]
    advised = [
        sum(isinstance(c, SetSpeed) and c.speed_m_s >= 0 for c in copy.deepcopy(ctl).decide(s))
        for ctl, s, _ in samples
    ]
    print(
        f"commit {commit()}, crossing {JUNCTION}, {args.veh_per_hour:g} veh/h, {args.strategy}, "
        f"pacing advisory, seed {args.seed}"
    )
    print(
        f"{len(samples)} steps recorded (t {samples[0][1].time_s:g}..{samples[-1][1].time_s:g} "
        f"s), vehicles in range per step: median {statistics.median(counts):g}, "
        f"min {min(counts)}, max {max(counts)}; speed advice sent: {sum(advised)} "
        f"(in {sum(a > 0 for a in advised)} steps)"
    )
    if args.profile:
        import cProfile
        import pstats

        copies = [(copy.deepcopy(c), s) for c, s, _ in samples]
        with cProfile.Profile() as profiler:
            for c, s in copies:
                c.decide(s)
        pstats.Stats(profiler).sort_stats("cumulative").print_stats(40)
    if args.breakdown:
        breakdown(samples)
    p99s = []
    for r in range(args.rounds):
        wall, cpu = time_decisions(samples, args.repeats)
        base_wall, base_cpu = time_decisions(samples, args.repeats, paced=False)
        p99s.append(percentile(wall if args.clock == "wall" else cpu, 99))
        print(
            f"round {r + 1}: wall p50 {percentile(wall, 50):.3f} p99 {percentile(wall, 99):.3f} "
            f"max {max(wall):.3f} ms; CPU p50 {percentile(cpu, 50):.3f} "
            f"p99 {percentile(cpu, 99):.3f} ms; holds only (pacer off, same states): "
            f"wall p50 {percentile(base_wall, 50):.3f} p99 {percentile(base_wall, 99):.3f}, "
            f"CPU p50 {percentile(base_cpu, 50):.3f} p99 {percentile(base_cpu, 99):.3f} ms"
        )
    print(f"decide_ms_p99={statistics.median(p99s):.4f}")


if __name__ == "__main__":
    main()
