"""The package's shape: small modules, and pure layers that load without SUMO.

The import rules themselves (layers, no SUMO in the pure layers, no cycles) are contracts
checked by ``lint-imports`` (``[tool.importlinter]`` in pyproject.toml), run by ``.ci/run``.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "gameplan_sumo"
MAX_LINES = 400


def test_no_module_over_400_lines():
    long = {
        str(p.relative_to(PACKAGE)): n
        for p in PACKAGE.rglob("*.py")
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not long, f"split these modules: {long}"


def test_pure_layers_load_without_sumo():
    code = (
        "import sys\n"
        "import gameplan_sumo.config, gameplan_sumo.control, gameplan_sumo.drivers.reactions\n"
        "import gameplan_sumo.drivers.demand, gameplan_sumo.behavior, gameplan_sumo.model.agents\n"
        "loaded = sorted(m for m in ('libsumo', 'traci', 'sumolib') if m in sys.modules)\n"
        "assert not loaded, loaded\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
