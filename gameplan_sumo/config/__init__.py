"""Configuration: the scenario schema (composed of each part's settings), reading and
checking scenario and sweep files, units, and what ships with the package."""

from .loading import load_scenario, scenario_from_text
from .schema import Scenario

__all__ = ["Scenario", "load_scenario", "scenario_from_text"]
