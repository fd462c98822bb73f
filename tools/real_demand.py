"""Demand files for the real-networks study that SUMO's wheel does not ship ready to use.

fokr_bs_demo's vehicle trips (tools/game/fokr_bs_demo/15_16_veh.trips.xml.gz) depart from
15:00 (54000 s) to 16:00, while a run starts at 0 s: this writes them shifted by -54000 s,
with only id, depart, from and to (a run gives every vehicle its own driver's vType, so the
file's types, lanes and speeds would be ignored anyway).

    python tools/real_demand.py        # writes scenarios/real/fokr_bs.veh.trips.xml
"""

from __future__ import annotations

import gzip
import xml.etree.ElementTree as ET
from pathlib import Path

import sumo

SHIFT_S = 54000.0
SOURCE = Path(sumo.SUMO_HOME) / "tools/game/fokr_bs_demo/15_16_veh.trips.xml.gz"
TARGET = Path(__file__).resolve().parents[1] / "scenarios/real/fokr_bs.veh.trips.xml"


def main() -> None:
    with gzip.open(SOURCE) as f:
        trips = ET.parse(f).getroot().iter("trip")
        rows = sorted(
            (round(float(t.get("depart")) - SHIFT_S, 3), t.get("id"), t.get("from"), t.get("to"))
            for t in trips
        )
    lines = [
        "<routes>",
        f"  <!-- written by tools/real_demand.py from SUMO's {SOURCE.name}, departs - {SHIFT_S:g} s -->",
    ]
    lines += [
        f'  <trip id="{i}" depart="{max(d, 0.0):.3f}" from="{a}" to="{b}"/>' for d, i, a, b in rows
    ]
    TARGET.write_text("\n".join([*lines, "</routes>", ""]))
    print(f"{TARGET}: {len(rows)} trips")


if __name__ == "__main__":
    main()
