"""Figure: driving style against the hidden valuation, as the default population draws it.

Each dot is one driver (4,000 drawn at 33 % aggressive, the bundled scenarios' mix), with
the default per-driver noise (``drivers.style_noise``); the lines are the class rules
without noise. SUMO adds its own speedDev on top (not drawn here). The point of the figure:
styles follow v, but no single parameter reads v (or the class) out.

    python tools/plot_driver_styles.py --out docs/results/driver_styles.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from gameplan_sumo.drivers.population import AGGRESSIVE, CONSERVATIVE, draw_drivers, individualise
from gameplan_sumo.drivers.settings import DriversConfig

PARAMS = (
    ("speedFactor", "speed factor (desired speed / limit)"),
    ("tau", "time headway tau [s]"),
    ("accel", "acceleration [m/s²]"),
    ("jmIgnoreJunctionFoeProb", "P(ignore foes on the junction)"),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/results/driver_styles.png"))
    ap.add_argument("--drivers", type=int, default=4000)
    args = ap.parse_args()
    noise = DriversConfig().style_noise
    base = draw_drivers(args.drivers, np.random.default_rng(1), aggressive_share=0.33)
    drivers = individualise(base, np.random.default_rng(2), style_noise=noise)
    fig, axes = plt.subplots(1, len(PARAMS), figsize=(4.2 * len(PARAMS), 3.6))
    for ax, (name, label) in zip(axes, PARAMS, strict=True):
        for cls, colour in ((CONSERVATIVE, "tab:blue"), (AGGRESSIVE, "tab:red")):
            mine = [d for d in drivers if d.driver_class == cls.name]
            v = np.array([d.valuation for d in mine])
            y = np.array([d.vtype_params.get(name, 0.0) for d in mine])
            ax.scatter(v, y, s=3, alpha=0.35, color=colour, label=cls.name)
            grid = np.linspace(*cls.valuation_range, 20)
            ax.plot(grid, [cls.vtype_params(g).get(name, 0.0) for g in grid], color="k", lw=1)
        ax.set_xlabel("hidden valuation v")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, markerscale=4)
    fig.suptitle(
        f"{args.drivers} drivers, style_noise = {noise} (black: class rule without noise)",
        fontsize=9,
    )
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(args.out)


if __name__ == "__main__":
    main()
