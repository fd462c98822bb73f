"""The one error type for bad input (scenario, sweep file, network, demand)."""

from __future__ import annotations


class ScenarioError(ValueError):
    """Input that cannot be run; the message starts with the key or file at fault."""
