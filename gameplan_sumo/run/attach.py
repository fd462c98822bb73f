"""Attaching to a sumo-gui the user starts: wait for it quietly, with a countdown."""

from __future__ import annotations

import contextlib
import io
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable
from pathlib import Path

from ..sumo.backend import Backend, SumoStartError, TraciBackend


def attach_backend(
    port: int, timeout_s: float, on_wait: Callable[[float], None] | None = None
) -> Backend:
    """A TraCI backend connected to the SUMO listening on ``port``; one try a second until
    ``timeout_s`` [s] have passed (``on_wait(seconds_left)`` before each), then SumoStartError."""
    deadline = time.monotonic() + timeout_s
    while True:
        sim = TraciBackend(port, connect_retries=0)
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # traci prints every failed try
                sim.start([])
            return sim
        except SumoStartError:
            left = deadline - time.monotonic()
            if left <= 0:
                raise SumoStartError(
                    f"no SUMO answered on port {port} within {timeout_s:g} s "
                    "(start it with the command above, or raise --attach-timeout)"
                ) from None
            if on_wait is not None:
                on_wait(left)
            time.sleep(min(1.0, left))


def wait_for_outputs(paths: Iterable[Path], timeout_s: float = 30.0) -> None:
    """An attached SUMO is another program: after it is told to close, it may still be
    writing its outputs. Wait until each XML file parses (at most ``timeout_s``)."""
    deadline = time.monotonic() + timeout_s
    for path in paths:
        while time.monotonic() < deadline:
            try:
                ET.parse(path)
                break
            except (OSError, ET.ParseError):
                time.sleep(0.1)
