"""What every command shares: the click group, exit codes, one-line errors, scenario
loading, result folders that never collide, the progress bar and the executors."""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import click

from .. import __version__
from ..model.errors import ScenarioError
from ..study.interrupts import install_stop_request

if TYPE_CHECKING:
    from ..config.schema import Scenario
    from ..study.pool import ExecutorFactory

# Imports of the library's heavier parts (SUMO, pandas, scipy, matplotlib) are made in the
# commands that need them, so that ``--help`` and ``validate`` start quickly.

EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


class _Commands(click.Group):
    """The command group; an interrupt no command caught (say, while it starts) exits
    130 with one line, as every interrupt does, not click's "Aborted!" and 1."""

    def invoke(self, ctx: click.Context):  # type: ignore[no-untyped-def]
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            fail("interrupted", EXIT_INTERRUPTED)


@click.group(cls=_Commands)
@click.version_option(__version__, prog_name="gameplan-sumo")
def main() -> None:
    """Game-theoretic junction management (GamePlan) for Eclipse SUMO.

    Exit codes: 0 done; 1 a run failed while simulating; 2 bad input (scenario, network,
    SUMO option, output folder), one line naming the key or file, nothing written;
    130 interrupted (Ctrl-C, or SIGTERM: the same orderly stop)."""
    # ``kill`` or a batch scheduler's time limit stops a command as Ctrl-C does (a sweep
    # ends its workers and keeps the finished runs, a run is recorded as interrupted);
    # only the first raises: a repeated key never cuts that short
    click.get_current_context().call_on_close(install_stop_request())


def fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(code)


def load(arg: str, overrides: tuple[str, ...], **fields: object) -> Scenario:
    from ..config.loading import load_scenario

    extra = [f"{k}={v}" for k, v in fields.items() if v is not None]
    try:
        return load_scenario(arg, [*overrides, *extra])
    except ScenarioError as exc:
        fail(str(exc))
        raise  # unreachable; keeps type checkers content


def check_writable(folder: Path, force: bool = False, what: str = "a finished run") -> None:
    """Exit 2 (creating nothing) unless ``folder`` can be created or written, and, without
    ``force``, unless it holds no finished result (``summary.json``)."""
    from ..run.files import SUMMARY

    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        fail(f"--out {folder}: exists and is not a folder")
    if (folder / SUMMARY).is_file() and not force:
        fail(f"{folder}: {what} is already there (pass --force to overwrite it)")
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        fail(f"--out {folder}: {probe} is not a folder")
    try:  # the only sure test: create something there (and remove it at once)
        os.rmdir(tempfile.mkdtemp(prefix=".gameplan-sumo-probe-", dir=probe))
    except OSError as exc:
        fail(f"--out {folder}: cannot write into {probe} ({exc.strerror})")


def progress_bar(total: int, unit: str, quiet: bool = False):
    """A progress bar on the terminal (off when stderr is not one, or with ``quiet``).

    It writes to its own duplicate of file descriptor 2, which the runner sends to a log
    file while SUMO runs in this process (SUMO's console chatter)."""
    from tqdm import tqdm

    try:
        console = os.fdopen(os.dup(sys.stderr.fileno()), "w", buffering=1)
    except (AttributeError, OSError, ValueError):  # stderr is not a real file (e.g. in tests)
        console = sys.stderr
    return tqdm(total=total, unit=unit, file=console, leave=False, disable=True if quiet else None)


def executor(workers: int | None, scheduler: str | None = None) -> ExecutorFactory:
    from ..study.pool import dask_executor, local_executor  # multiprocessing: not at start-up

    if scheduler:
        return dask_executor(scheduler)
    return local_executor(workers or os.cpu_count() or 1)


def examples(*lines: str) -> str:
    """A command's ``--help`` epilog: its example command lines, kept as written."""
    return "\b\nExamples:\n" + "\n".join(f"  {line}" for line in lines)


set_option = click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a scenario field, e.g. --set drivers.aggressive_share=0.5",
)
override_option = click.option(
    "--allow-option-override",
    is_flag=True,
    help="Let sumo.options change what every run relies on (collision check, teleports, outputs).",
)
