"""Start-up of the command line: importing it, every command's ``--help`` and ``validate``
load none of the heavy libraries; the commands that need them import them when they run.
Not timed (timings belong in tools/bench_startup.py); CONTRIBUTING gives the figures."""

from __future__ import annotations

import subprocess
import sys

import pytest

HEAVY = ("scipy", "pandas", "pyarrow", "matplotlib", "libsumo")


def loaded_after(code: str) -> list[str]:
    """The heavy modules in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    script = f"import sys\n{code}\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.split()


def test_importing_the_cli_loads_no_heavy_library():
    assert loaded_after("import gameplan_sumo.cli") == []
    assert loaded_after("import gameplan_sumo.cli.__main__") == []


def test_every_help_loads_no_heavy_library():
    code = (
        "from click.testing import CliRunner\n"
        "from gameplan_sumo.cli import main\n"
        "groups = [([], main)] + [([n], c) for n, c in main.commands.items() if hasattr(c, 'commands')]\n"
        "calls = [['--help']] + [[n, '--help'] for n in main.commands]\n"
        "calls += [[*p, n, '--help'] for p, g in groups[1:] for n in g.commands]\n"
        "for args in calls:\n"
        "    result = CliRunner().invoke(main, args)\n"
        "    assert result.exit_code == 0 and 'Usage:' in result.output, (args, result.output)\n"
    )
    assert loaded_after(code) == []


@pytest.mark.sumo
def test_validate_loads_no_heavy_library():
    """Checking a scenario plans its vehicles and runs SUMO's option parser (a separate
    process) but needs neither the step loop nor its libraries."""
    code = (
        "from click.testing import CliRunner\n"
        "from gameplan_sumo.cli import main\n"
        "result = CliRunner().invoke(main, ['validate', 'intersection'])\n"
        "assert result.exit_code == 0 and result.output.startswith('ok: intersection'), result.output\n"
    )
    assert loaded_after(code) == []


def test_the_check_sees_a_heavy_import():
    assert "pandas" in loaded_after("import gameplan_sumo.cli, pandas")
