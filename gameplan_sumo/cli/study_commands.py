"""Many runs: ``compare``, ``sweep``, ``report``, ``profile-eval``."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import click

from ..model.errors import ScenarioError
from ..study.defaults import DEFAULT_SEEDS, DEFAULT_STRATEGIES
from .common import (
    EXIT_INTERRUPTED,
    EXIT_RUN_FAILED,
    check_writable,
    examples,
    executor,
    fail,
    load,
    main,
    progress_bar,
    set_option,
)

if TYPE_CHECKING:
    from ..study.sweep import SweepInterrupted


def _sweep_progress(bar):
    def progress(done: int, failed: int, total: int) -> None:
        bar.update(done - bar.n)
        bar.set_postfix(failed=failed, left=total - done)

    return progress


def _interrupted(exc: SweepInterrupted, out_dir: Path) -> None:
    from ..run.files import SWEEP_RUNS

    # the table is written; later signals are ignored (the stop request, cli.common)
    fail(f"{exc}; {out_dir / SWEEP_RUNS} has them, --resume runs the rest", EXIT_INTERRUPTED)


@main.command(
    epilog=examples(
        "gameplan-sumo compare intersection",
        "gameplan-sumo compare intersection --strategies sumo,gameplan,fifo --seeds 10",
        "gameplan-sumo compare scenarios/real/kuehne.yaml --signals keep,remove",
    )
)
@click.argument("scenario")
@click.option(
    "--strategies",
    default=",".join(DEFAULT_STRATEGIES),
    show_default=True,
    help="Comma-separated; the first is the baseline (sumo: SUMO's own right of way).",
)
@click.option(
    "--signals",
    help="Comma-separated signals: values (keep, actuated, allway_stop, remove); each "
    "strategy runs with each, every pair an arm of the table.",
)
@click.option(
    "--baseline", help="Compare against this strategy (or arm, 'sumo, signals keep') [the first]."
)
@click.option(
    "--seeds",
    type=click.IntRange(min=1),
    default=DEFAULT_SEEDS,
    show_default=True,
    help="Seeds 1..N, the same for every strategy.",
)
@set_option
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path),
    help="Folder [default: results/compare/<scenario>-<hash>].",
)
@click.option("--workers", type=click.IntRange(min=1), help="Local processes [default: cores].")
@click.option("--resume", is_flag=True, help="Keep the runs already finished in the folder.")
@click.option("--force", is_flag=True, help="Overwrite a finished comparison in the folder.")
def compare(
    scenario: str,
    strategies: str,
    signals: str | None,
    baseline: str | None,
    seeds: int,
    overrides: tuple[str, ...],
    out_dir: Path | None,
    workers: int | None,
    resume: bool,
    force: bool,
) -> None:
    """Run SCENARIO under each strategy (and --signals value) on the same seeds; print one
    table (collisions, conflicts, deadlocks, delay, arrivals, throughput, defections,
    welfare) with 95 % intervals and paired tests against the baseline; write compare.md,
    compare.csv, compare.png and compare_junctions.csv (per junction, arm - baseline)."""
    from ..study.compare import compare_sweep, default_compare_folder, run_compare
    from ..study.sweep import SweepInterrupted
    from ..sumo.backend import SumoStartError

    names = [s.strip() for s in strategies.split(",") if s.strip()]
    signal_values = [s.strip() for s in (signals or "").split(",") if s.strip()]
    scn = load(scenario, overrides)
    try:
        sweep = compare_sweep(scenario, names, seeds, overrides, signal_values)
    except (ScenarioError, SumoStartError) as exc:
        fail(str(exc))
    out_dir = out_dir or default_compare_folder(sweep, scn.name)
    if (out_dir / "compare.md").is_file() and not (resume or force):
        fail(
            f"{out_dir}: a finished comparison is already there (--resume keeps it, --force reruns)"
        )
    check_writable(out_dir, force=True)
    bar = progress_bar(len(sweep.runs), "run")
    try:
        result = run_compare(
            sweep,
            out_dir,
            executor(workers),
            baseline=baseline,
            resume=resume or not force,
            progress=_sweep_progress(bar),
            force=force,
        )
    except SweepInterrupted as exc:
        bar.close()
        _interrupted(exc, out_dir)
    except ScenarioError as exc:
        bar.close()
        fail(str(exc))
    bar.close()
    click.echo(result.markdown, nl=False)
    for warning in result.warnings:
        click.echo(f"warning: {warning}", err=True)
    for path in result.files:
        click.echo(str(path))
    if (result.runs["status"] == "failed").any():
        sys.exit(EXIT_RUN_FAILED)


@main.command(
    epilog=examples(
        "gameplan-sumo sweep scenarios/sweeps/density.yaml --dry-run",
        "gameplan-sumo sweep scenarios/sweeps/density.yaml --out results/density",
        "gameplan-sumo sweep scenarios/sweeps/density.yaml --out results/density --resume",
        "gameplan-sumo report results/density --baseline sumo",
    )
)
@click.argument("sweep_file", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path),
    help="Results folder (required unless --dry-run).",
)
@click.option("--workers", type=click.IntRange(min=1), help="Local processes [default: cores].")
@click.option("--scheduler", metavar="tcp://HOST:PORT", help="Run on this Dask cluster instead.")
@click.option(
    "--resume", is_flag=True, help="Finish this sweep in OUT: skip runs whose results are complete."
)
@click.option("--keep-other-code", is_flag=True, help="With --resume: keep runs other code made.")
@click.option(
    "--force",
    is_flag=True,
    help="Write into OUT even if it holds another sweep (its runs.parquet is kept beside).",
)
@click.option(
    "--dry-run",
    is_flag=True,
    help="Expand and check every run (as before a sweep), count them, run nothing.",
)
def sweep(
    sweep_file: Path,
    out_dir: Path | None,
    workers: int | None,
    scheduler: str | None,
    resume: bool,
    keep_other_code: bool,
    force: bool,
    dry_run: bool,
) -> None:
    """Run every combination of SWEEP_FILE's axes and seeds; write OUT/runs.parquet.

    Every run is checked first (once per distinct network, demand and SUMO options). OUT
    is the sweep's alone: a second sweep into it is refused (exit 2) unless it is the same
    sweep with --resume, or --force. Exit code 1 if any run failed (each failure is
    recorded with its error); Ctrl-C (or SIGTERM, however often) stops the runs, keeps the
    finished ones in runs.parquet, and --resume completes the sweep.
    """
    from ..run.files import SWEEP_RUNS
    from ..study.sweep import SweepInterrupted, load_checked_sweep, run_sweep

    if out_dir is None and not dry_run:
        fail("--out: required (the results folder), unless --dry-run")
    check_bar = progress_bar(0, "run checked")
    try:
        spec = load_checked_sweep(sweep_file, progress=_check_progress(check_bar))
    except ScenarioError as exc:
        check_bar.close()
        fail(str(exc))
    except KeyboardInterrupt:
        check_bar.close()
        fail("interrupted while checking the sweep; nothing was run", EXIT_INTERRUPTED)
    check_bar.close()
    if dry_run:
        _dry_run(spec, out_dir)
        return
    assert out_dir is not None
    check_writable(out_dir, force=True)
    bar = progress_bar(len(spec.runs), "run")
    try:
        table = run_sweep(
            spec,
            out_dir,
            executor(workers, scheduler),
            resume=resume,
            progress=_sweep_progress(bar),
            force=force,
            keep_other_code=keep_other_code,
            on_note=lambda note: click.echo(f"resume: {note}", err=True),
        )
    except SweepInterrupted as exc:
        bar.close()
        _interrupted(exc, out_dir)
    except ScenarioError as exc:  # the folder holds another sweep, or one runs there now
        bar.close()
        fail(str(exc))
    bar.close()
    failed = int((table["status"] == "failed").sum())
    click.echo(f"{len(table)} runs, {failed} failed: {out_dir / SWEEP_RUNS}")
    if failed:
        sys.exit(EXIT_RUN_FAILED)


def _check_progress(bar):
    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    return progress


def _dry_run(spec, out_dir: Path | None) -> None:
    from ..study.sweep import is_complete

    combos = {json.dumps([r.block, r.params], sort_keys=True, default=str) for r in spec.runs}
    line = f"{len(spec.runs)} runs ({len(combos)} combinations x seeds), every one checked"
    if out_dir is not None:
        done = sum(is_complete(out_dir / "runs" / r.key) for r in spec.runs)
        line += f"; {done} already complete in {out_dir}"
    click.echo(f"dry run: {line}; nothing was run")


@main.command(
    epilog=examples(
        "gameplan-sumo report results/density",
        "gameplan-sumo report results/density --baseline fifo",
    )
)
@click.argument("folder", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option(
    "--baseline",
    metavar="STRATEGY",
    help="Compare every strategy against this one [sumo, SUMO's own rules, when the sweep "
    "has it; else the first strategy].",
)
def report(folder: Path, baseline: str | None) -> None:
    """Tables (numeric CSV, and Markdown per metric family with captions), paired
    comparisons against a baseline strategy, and figures (PNG and SVG) of a sweep (or of
    one run's folder), into FOLDER/report/."""
    from ..run.files import SUMMARY, SWEEP_RUNS
    from ..study.report import write_report

    if not (folder / SWEEP_RUNS).is_file() and not (folder / SUMMARY).is_file():
        fail(f"{folder}: neither a sweep (runs.parquet) nor a finished run (summary.json)")
    from ..study.runs_table import CorruptResult

    try:
        written = write_report(folder, baseline=baseline)
    except CorruptResult as exc:
        fail(str(exc), EXIT_RUN_FAILED)
    except ScenarioError as exc:
        fail(str(exc))
    for warning in written.warnings:
        click.echo(f"warning: {warning}", err=True)
    for path in written.files:
        click.echo(str(path))


@main.command(
    "map",
    epilog=examples(
        "gameplan-sumo map results/intersection/gameplan-seed1-ab12cd34",
        "gameplan-sumo map RUN --metric timeLoss --against BASELINE_RUN",
    ),
)
@click.argument("run_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option(
    "--metric",
    default="mean_wait_s",
    show_default=True,
    help="A junction metric (collisions, conflicts, deadlocks, auctions, gridlocks, crossings, "
    "throughput_veh_h, mean_wait_s, approach_delay_s, approach_time_s: at the nodes) or a SUMO "
    "edge measure (timeLoss, waitingTime, density, occupancy, speed, speedRelative, entered, "
    "traveltime: on the edges).",
)
@click.option(
    "--against",
    type=click.Path(exists=True, file_okay=False, path_type=Path),
    help="A baseline run folder of the same network: map RUN_DIR's METRIC minus its.",
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    help="PNG [RUN_DIR/map_METRIC.png, with --against RUN_DIR/map_METRIC_minus_<folder>.png].",
)
def map_command(run_dir: Path, metric: str, against: Path | None, out: Path | None) -> None:
    """A map of one run's network, coloured by METRIC (a PNG); with --against, by the
    difference RUN_DIR - AGAINST on a diverging scale centred at 0."""
    from ..study.network_map import draw_network_map

    try:
        click.echo(str(draw_network_map(run_dir, metric, out, against)))
    except ScenarioError as exc:
        fail(str(exc))


@main.command(
    "profile-eval",
    epilog=examples("gameplan-sumo profile-eval intersection merge --seeds 5"),
)
@click.argument("scenarios", nargs=-1, required=True)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("results/profile-eval"),
    show_default=True,
)
@click.option(
    "--seeds",
    type=click.IntRange(min=1),
    default=10,
    show_default=True,
    help="Evaluate seeds 1..N (calibration used 101-105).",
)
@click.option("--workers", type=click.IntRange(min=1), help="Processes [default: cores].")
@set_option
def profile_eval(
    scenarios: tuple[str, ...],
    out_dir: Path,
    seeds: int,
    workers: int | None,
    overrides: tuple[str, ...],
) -> None:
    """How well do behaviour profiles recover hidden driving styles in SCENARIOS?

    Writes OUT/profile_eval.json (ROC AUC and Spearman per scenario and profile, 95 % CI
    across seeds), OUT/scores.parquet and OUT/zeta_by_class.png.
    """
    from ..config.bundled import resolve_scenario
    from ..study.profile_eval import evaluate
    from ..sumo.backend import SumoStartError

    try:
        paths = [resolve_scenario(s) for s in scenarios]
    except ScenarioError as exc:
        fail(str(exc))
    for path in paths:
        load(str(path), overrides)
    check_writable(out_dir, force=True)
    bar = progress_bar(len(paths) * seeds, "run")
    try:
        doc = evaluate(
            paths,
            list(range(1, seeds + 1)),
            out_dir,
            overrides,
            workers=workers,
            progress=lambda done, total: bar.update(done - bar.n),
            command=" ".join(["gameplan-sumo", "profile-eval", *sys.argv[2:]]),
        )
    except (ScenarioError, SumoStartError) as exc:
        bar.close()
        fail(str(exc))
    bar.close()
    for name, result in doc["results"].items():
        for profile, r in result["profiles"].items():
            auc, rho = r["roc_auc"], r["spearman_valuation"]
            click.echo(
                f"{name:<14} {profile:<14} AUC {auc['mean']} ± {auc['ci95']}   "
                f"rho {rho['mean']} ± {rho['ci95']}   n={r['vehicles']}"
            )
    click.echo(str(out_dir / "profile_eval.json"))
