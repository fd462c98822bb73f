"""The SUMO layer's error, in a module that imports nothing heavy (no libsumo, traci), so
checks that only run SUMO's option parser can raise and catch it."""

from __future__ import annotations


class SumoStartError(RuntimeError):
    """SUMO refused to start (bad option, unreadable file); the message says why."""
