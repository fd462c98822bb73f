"""What ships with the package (networks and scenarios), and the one way a scenario argument
is turned into a file."""

from __future__ import annotations

from pathlib import Path

from ..model.errors import ScenarioError
from .suggest import did_you_mean

#: The package root (``gameplan_sumo/``).
_PACKAGE = Path(__file__).resolve().parent.parent


def package_data_dir(kind: str) -> Path:
    """Folder of bundled ``networks`` or ``scenarios``: inside an installed wheel, or the checkout."""
    for candidate in (_PACKAGE / "_bundled" / kind, _PACKAGE.parent / kind):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"bundled {kind} folder not found next to {_PACKAGE}")


def bundled_scenarios() -> list[str]:
    return sorted(p.stem for p in package_data_dir("scenarios").glob("*.yaml"))


def resolve_scenario(scenario: str | Path, relative_to: Path | None = None) -> Path:
    """The file of a scenario argument: a path (tried against ``relative_to`` first, then as
    given), else the name of a bundled scenario (``intersection``, ``merge``, ...)."""
    arg = Path(scenario)
    for candidate in ([relative_to / arg] if relative_to else []) + [arg]:
        if candidate.is_file():
            return candidate
    bundled = package_data_dir("scenarios") / f"{scenario}.yaml"
    if arg.suffix not in (".yaml", ".yml") and len(arg.parts) == 1 and bundled.is_file():
        return bundled
    hint = did_you_mean(str(scenario), bundled_scenarios()) if len(arg.parts) == 1 else ""
    raise ScenarioError(
        f"{scenario}: no such scenario file, nor a bundled scenario{hint} "
        f"(bundled: {', '.join(bundled_scenarios())})"
    )
