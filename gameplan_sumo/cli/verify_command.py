"""``verify``: re-run a sample of a committed study's runs at HEAD, report each that differs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import click

from ..model.errors import ScenarioError
from .common import EXIT_RUN_FAILED, examples, fail, main


@main.command(epilog=examples("gameplan-sumo verify docs/results/sensitivity --sample 5"))
@click.argument("study", type=click.Path(path_type=Path))
@click.option(
    "--sample",
    "n",
    type=int,
    help="Re-run this many runs, spread over the study's configurations [default: all].",
)
def verify(study: Path, n: int | None) -> None:
    """Re-run runs of the committed study folder STUDY (sweep.json, runs.parquet) with the
    code at hand, one at a time, and compare every figure with runs.parquet.

    Prints one line per run (same / DIFFERS with the figures that moved). Exit code 0 if
    every re-run matches, 1 if any differs or fails, 2 on bad input."""
    from ..study.verify import load_study, sample, verify_study

    if n is not None and n < 1:
        fail(f"--sample: must be >= 1, got {n}")
    try:
        folder = load_study(study)
    except ScenarioError as exc:
        fail(str(exc))
    rec = folder.recorded
    head = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False
    ).stdout.strip()
    click.echo(
        f"{study}: made at commit {rec.commit or '(none recorded)'}; verifying at "
        f"{head or '(not a git checkout)'}"
    )
    for command in rec.commands:
        click.echo(f"  recorded command: {command}")
    if not folder.specs:
        fail(f"{study}: no finished run to verify")
    specs = sample(folder.specs, n)
    click.echo(f"re-running {len(specs)} of {len(folder.specs)} finished runs")
    try:
        checks = verify_study(folder, specs, on_check=lambda c: click.echo(c.describe()))
    except ScenarioError as exc:
        fail(str(exc))
    differ = sum(not c.same for c in checks)
    click.echo(f"{differ} of {len(checks)} re-runs differ")
    if differ:
        sys.exit(EXIT_RUN_FAILED)
