"""The stop request (study/interrupts.py): one orderly stop however often the signal
comes, and one whose KeyboardInterrupt Python swallowed still stops the loops that poll."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from gameplan_sumo.study.interrupts import interrupt_once, raise_if_stop_requested

ROOT = Path(__file__).resolve().parents[1]


def _signal_self(sig: int) -> None:
    os.kill(os.getpid(), sig)
    for _ in range(1000):  # Python runs the handler between bytecodes, soon after
        pass


def test_the_first_signal_raises_and_later_ones_are_ignored():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with interrupt_once():
        with pytest.raises(KeyboardInterrupt):
            _signal_self(signal.SIGTERM)
        _signal_self(signal.SIGINT)  # ignored: no second KeyboardInterrupt
        _signal_self(signal.SIGTERM)
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_an_interrupt_swallowed_in_a_finalizer_still_stops_a_polling_loop():
    class SignalsWhileFinalized:
        def __del__(self) -> None:
            _signal_self(signal.SIGINT)  # the KeyboardInterrupt is raised here, and lost

    with interrupt_once():
        SignalsWhileFinalized()  # finalized at once: "Exception ignored in ..."
        with pytest.raises(KeyboardInterrupt):
            raise_if_stop_requested()


def test_no_stop_requested_polls_quietly():
    raise_if_stop_requested()
    with interrupt_once():
        raise_if_stop_requested()


def test_a_command_leaves_the_signal_handlers_as_it_found_them():
    from click.testing import CliRunner

    from gameplan_sumo.cli import main

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    assert CliRunner().invoke(main, ["--version"]).exit_code == 0
    assert (
        CliRunner()
        .invoke(main, ["validate", str(ROOT / "scenarios" / "intersection.yaml")])
        .exit_code
        == 0
    )
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    raise_if_stop_requested()
