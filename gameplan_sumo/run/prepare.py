"""A run before it starts: the scenario checked against its network and SUMO's own option
parser, its vehicles planned, its SUMO inputs written.

Everything that can be wrong with the input is found by :func:`prepare_run` before a file
is written into the result folder.
"""

from __future__ import annotations

import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..config.schema import Scenario
from ..drivers.demand import PlannedVehicle, plan_vehicles
from ..model.network import NetworkModel
from ..sumo.backend import SumoStartError
from ..sumo.binaries import binary
from ..sumo.netread import load_network_model
from ..sumo.networks import resolve_network
from ..sumo.routes import write_routes
from .files import (
    ADDITIONAL,
    COLLISIONS,
    CONFIG,
    EDGEDATA,
    ROUTES,
    STATISTICS,
    SUMO_LOG,
    TRIPINFO,
    write_atomic,
    write_text,
)


@dataclass(frozen=True)
class PreparedRun:
    """A checked scenario with its network, junctions and planned vehicles."""

    scenario: Scenario
    net_path: Path
    network: NetworkModel
    vehicles: list[PlannedVehicle]

    @property
    def end_s(self) -> float:
        return self.scenario.duration_s + self.scenario.drain_s

    def sumo_options(self) -> dict[str, str]:
        """Every SUMO option of the run; output files are relative to the run folder."""
        s = self.scenario
        options = {
            "net-file": str(self.net_path),
            "route-files": ROUTES,
            "additional-files": ADDITIONAL,
            "begin": "0",
            "end": f"{self.end_s:g}",
            "step-length": f"{s.step_length_s:g}",
            "seed": str(s.seed),
            "collision.check-junctions": "true",
            "collision.action": "warn",
            "collision.mingap-factor": "0",
            "collision-output": COLLISIONS,
            "tripinfo-output": TRIPINFO,
            "tripinfo-output.write-unfinished": "true",
            "statistic-output": STATISTICS,
            "time-to-teleport": "-1",
            "log": SUMO_LOG,
            "no-step-log": "true",
        }
        for key, value in s.sumo.options.items():
            options[key] = str(value).lower() if isinstance(value, bool) else str(value)
        return options


def prepare_run(scenario: Scenario) -> PreparedRun:
    """Check a scenario against its network (and SUMO's option parser) without simulating.

    Raises ScenarioError (bad scenario or network) or SumoStartError (SUMO rejects an option).
    """
    s = scenario
    net_path = resolve_network(s.network, s.base_dir)
    network = load_network_model(net_path, s.junctions)
    vehicles = plan_vehicles(s.demand, s.drivers, s.duration_s, network, s.seeds)
    prep = PreparedRun(s, net_path, network, vehicles)
    with tempfile.TemporaryDirectory(prefix="gameplan-sumo-check-") as tmp:
        save_sumo_config(prep, Path(tmp))
    return prep


def _option_args(options: dict[str, str]) -> list[str]:
    return [item for key, value in options.items() for item in (f"--{key}", value)]


def save_sumo_config(prep: PreparedRun, folder: Path) -> Path:
    """Write ``run.sumocfg`` with SUMO itself, which also checks every option."""
    cmd = [binary("sumo"), *_option_args(prep.sumo_options()), "--save-configuration", CONFIG]
    proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
        errors = [ln for ln in lines if ln.startswith("Error")] or lines or ["unknown error"]
        raise SumoStartError("SUMO rejected the options: " + " ".join(errors[:2]))
    return folder / CONFIG


def write_inputs(prep: PreparedRun, folder: Path) -> Path:
    """Routes, the edgeData additional and ``run.sumocfg`` into ``folder``; returns the config."""
    speed_dev = prep.scenario.drivers.speed_dev
    write_atomic(folder / ROUTES, lambda p: write_routes(prep.vehicles, p, speed_dev))
    write_text(
        folder / ADDITIONAL,
        f'<additional>\n    <edgeData id="crossings" file="{EDGEDATA}" excludeEmpty="true"/>\n</additional>\n',
    )
    return save_sumo_config(prep, folder)
