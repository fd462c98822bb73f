"""A freshly started service's first area pays no deferred import: ``serve`` runs in a fresh
interpreter with ``uvicorn.run`` replaced by a probe, which registers a gameplan area on
the app ``serve`` built, decides its first batches (auctions, profiles scored) and reads a
vehicle's profile, and lists the modules imported meanwhile: none (the warm-up at start has
imported them; without it, 57 modules of scipy.spatial, imported by the behaviour
profile's closeness step). Its answers and the profile are those of a service that did not
warm up (but for ``decide_ms``): the warm-up leaves nothing behind. Timed in
tools/bench_service_start.py."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from gameplan_sumo.service.warmup import REGISTRATION as WARM_UP_AREA
from gameplan_sumo.service.warmup import warm_up

ROOT = Path(__file__).resolve().parents[1]
PROBE = """
import json, sys
import uvicorn
import gameplan_sumo.service.warmup as warmup
if not WARM:
    warmup.warm_up = lambda: {}
from gameplan_sumo.service.server import serve

def probe(app, **_options):
    from gameplan_sumo.service.schema import Registration
    before = set(sys.modules)
    reg = Registration.model_validate(REGISTRATION)
    area = app.state.areas.build(reg, "first")
    app.state.areas.add(area, reg, None)
    auctions, answers = 0, []
    for k in range(8):
        vehicles = [
            {"id": f"{lane[0]}{j}", "x_m": 0.0, "y_m": 0.0, "speed_m_s": 8.0,
             "heading_deg": 90.0, "lane": lane, "lane_pos_m": 30.0 + 6.0 * k - 9.0 * j,
             "next_edge": edge}
            for lane, edge in (("N2X_0", "X2S"), ("W2X_0", "X2E")) for j in range(3)
        ]
        body = {"area": "first", "time_s": 0.5 * k, "complete": True, "vehicles": vehicles}
        answer, _ = area.observe_body(json.dumps(body).encode(), 100)
        auctions += len(answer["auctions"])
        answers.append({k: v for k, v in answer.items() if k != "decide_ms"})  # a timing
    profile = area.read_junction("X", "N0")["profile"]
    print(json.dumps({"imported": sorted(set(sys.modules) - before), "auctions": auctions,
                      "profile": profile, "answers": answers}))

uvicorn.run = probe
serve("127.0.0.1", 0)
"""


def first_area(warm: bool) -> dict:
    """What the probe saw in a fresh interpreter, ``serve`` warming up or not."""
    script = f"WARM = {warm}\nREGISTRATION = {WARM_UP_AREA!r}\n{PROBE}"
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_first_area_of_a_started_service_imports_nothing_and_decides_as_without():
    warm, cold = first_area(True), first_area(False)
    assert warm["auctions"] >= 1 and warm["profile"]["vehicle"] == "N0"  # the probe got there
    assert warm["imported"] == []
    # the warm-up leaves nothing behind that a real area's decisions could see
    assert (warm["answers"], warm["profile"]) == (cold["answers"], cold["profile"])


def test_the_warm_up_decides_auctions_and_scores_a_profile():
    done = warm_up()
    assert done["auctions"] >= 1 and done["junction"]["recent_auctions"]
    assert done["junction"]["profile"]["vehicle"] == "a"
