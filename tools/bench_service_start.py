"""A freshly started decision service's first decision, with and without its warm-up.

Each repeat runs ``serve`` in a fresh interpreter with ``uvicorn.run`` replaced by a probe
(no HTTP: the decision itself) that registers a gameplan area over a two-approach crossing
on the app ``serve`` built and times its first three batches (six vehicles, auctions); and
again with the warm-up (``gameplan_sumo.service.warmup``) switched off. Prints per mode the
median start (``serve`` called to the server running) and first-decision times [ms], and
last ``first_decision_ms=<float>`` (with the warm-up).

    python tools/bench_service_start.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from gameplan_sumo.service.warmup import REGISTRATION  # noqa: E402  (the area it starts with)

PROBE = """
import json, sys, time
import uvicorn
import gameplan_sumo.service.warmup as warmup
if not WARM:
    warmup.warm_up = lambda: {}
from gameplan_sumo.service.server import serve

def probe(app, **_options):
    from gameplan_sumo.service.schema import Registration
    started = time.perf_counter() - called
    reg = Registration.model_validate(REGISTRATION)
    area = app.state.areas.build(reg, "first")
    app.state.areas.add(area, reg, None)
    times = []
    for k in range(3):
        vehicles = [
            {"id": f"{lane[0]}{j}", "x_m": 0.0, "y_m": 0.0, "speed_m_s": 8.0,
             "heading_deg": 90.0, "lane": lane, "lane_pos_m": 30.0 + 6.0 * k - 9.0 * j,
             "next_edge": edge}
            for lane, edge in (("N2X_0", "X2S"), ("W2X_0", "X2E")) for j in range(3)
        ]
        body = json.dumps({"area": "first", "time_s": 0.5 * k, "complete": True,
                           "vehicles": vehicles}).encode()
        t = time.perf_counter()
        area.observe_body(body, 100)
        times.append(time.perf_counter() - t)
    print(json.dumps({"start_s": started, "decide_s": times}))

uvicorn.run = probe
called = time.perf_counter()
serve("127.0.0.1", 0)
"""


def one(warm: bool) -> dict:
    script = f"WARM = {warm}\nREGISTRATION = {REGISTRATION!r}\n{PROBE}"
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    first = {}
    for warm in (False, True):
        runs = [one(warm) for _ in range(args.repeats)]
        start = statistics.median(r["start_s"] for r in runs) * 1e3
        first[warm] = statistics.median(r["decide_s"][0] for r in runs) * 1e3
        second = statistics.median(r["decide_s"][1] for r in runs) * 1e3
        print(
            f"warm_up={'on' if warm else 'off'}: start {start:.0f} ms, first decision "
            f"{first[warm]:.1f} ms, second {second:.1f} ms (medians of {args.repeats})"
        )
    print(f"first_decision_ms={first[True]:.2f}")


if __name__ == "__main__":
    main()
