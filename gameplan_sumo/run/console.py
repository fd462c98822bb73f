"""SUMO around a run's step loop: its console output sent to a file, the errors it logged
raised, and Python's cycle collector kept out of the loop."""

from __future__ import annotations

import contextlib
import gc
import os
import sys
from collections.abc import Iterator
from pathlib import Path

from .files import log_tail


class SumoRunError(RuntimeError):
    """SUMO reported an error in its log while running (the message quotes it)."""


def raise_logged_errors(log: Path) -> None:
    """SUMO logs some errors and carries on (e.g. an unknown collision action falls back to
    the default): a run whose log has an error line has not run as asked."""
    errors = [ln.strip() for ln in log_tail(log, 10_000) if ln.startswith("Error")]
    if errors:
        raise SumoRunError(
            f"SUMO reported: {errors[0]}"
            + (f" (+{len(errors) - 1} more)" if len(errors) > 1 else "")
        )


@contextlib.contextmanager
def few_collections() -> Iterator[None]:
    """The step loop makes many small, short-lived objects and few reference cycles: the
    cycle collector runs less often meanwhile (measured: about a third of the loop's own
    bookkeeping time at city scale), and never walks the objects made before it."""
    saved = gc.get_threshold()
    gc.freeze()
    gc.set_threshold(50_000, 20, 100)
    try:
        yield
    finally:
        gc.set_threshold(*saved)
        gc.unfreeze()


@contextlib.contextmanager
def console_to(path: Path) -> Iterator[None]:
    """Send this process's stderr (file descriptor 2, where libsumo and a SUMO child
    process print their warnings) to ``path`` for the duration of the block."""
    sys.stderr.flush()
    saved = os.dup(2)
    with open(path, "ab") as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
