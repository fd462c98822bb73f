"""Ctrl-C and SIGTERM as one orderly stop request: the first raises KeyboardInterrupt,
every later one is ignored, so writing what was finished is never cut short.

Python may swallow the KeyboardInterrupt a signal handler raises: when the handler runs
inside a ``__del__`` or a weakref callback ("Exception ignored in ..."), or under a
third-party bare ``except:``. The request is therefore also remembered, and long loops
call :func:`raise_if_stop_requested` so a swallowed one still stops them.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """A SIGINT / SIGTERM handler that raises KeyboardInterrupt once and from then on has
    both signals ignored (SIG_IGN, not a Python handler: Python resets its own handlers
    to the default while it exits, and a late Ctrl-C would then kill the process)."""

    def __init__(self) -> None:
        self.requested = False

    def __call__(self, signum: int, frame: object) -> None:
        if self.requested:  # a signal already on its way when the first arrived
            return
        self.requested = True
        for sig in _SIGNALS:
            signal.signal(sig, signal.SIG_IGN)
        raise KeyboardInterrupt


#: The stop request being served (installed, or inside ``interrupt_once``), if any.
_active: StopRequest | None = None


def install_stop_request() -> Callable[[], None]:
    """Make SIGINT and SIGTERM one stop request (a command line program's, for the whole
    command); outside the main thread, where handlers cannot be set, nothing changes.
    Returns what puts the handlers before it back, unless a stop was requested: both then
    stay ignored until the process ends."""
    return _install(restore_after_a_stop=False)


def _install(restore_after_a_stop: bool) -> Callable[[], None]:
    """A stop request as both signals' handler; what puts the earlier handlers back (after
    a stop too, or not)."""
    global _active
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    stop = _active = StopRequest()
    previous = {s: signal.signal(s, stop) for s in _SIGNALS}

    def restore() -> None:
        global _active
        if stop.requested and not restore_after_a_stop:
            return
        _active = None
        for s, h in previous.items():
            signal.signal(s, h)

    return restore


def raise_if_stop_requested() -> None:
    """KeyboardInterrupt if a stop was requested (the signal's own raise may have been
    swallowed); cheap enough to call once per item of a long loop."""
    if _active is not None and _active.requested:
        raise KeyboardInterrupt


@contextlib.contextmanager
def interrupt_once() -> Iterator[None]:
    """While inside: SIGINT / SIGTERM are one stop request (the first raises, later ones
    are ignored). Inside an installed request (the command line's) it changes nothing;
    else the handlers before it come back on leaving. Outside the main thread, where
    handlers cannot be set, nothing changes."""
    if _active is not None:
        yield
        return
    restore = _install(restore_after_a_stop=True)
    try:
        yield
    finally:
        restore()
