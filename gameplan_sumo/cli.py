"""The ``gameplan-sumo`` command: parses options, calls the library, prints. Nothing else.

Exit codes: 0 success; 1 a run failed while simulating; 2 bad input (scenario, network,
SUMO option), reported in one line before anything is simulated or written.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import click

from . import __version__
from .config.bundled import resolve_scenario
from .config.loading import load_scenario
from .config.schema import Scenario
from .config.sweep_file import load_sweep
from .control import available_strategies
from .model.errors import ScenarioError
from .run import prepare_run
from .run import run as run_prepared
from .run.files import ERROR, SUMMARY, SWEEP_RUNS
from .study.pool import dask_executor, local_executor
from .study.profile_eval import evaluate
from .study.report import write_report
from .study.sweep import run_sweep
from .sumo.backend import SumoStartError
from .sumo.networks import BUNDLED, build_network

EXIT_RUN_FAILED = 1
EXIT_BAD_INPUT = 2


def _fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(code)


def _load(arg: str, overrides: tuple[str, ...], **fields: object) -> Scenario:
    extra = [f"{k}={v}" for k, v in fields.items() if v is not None]
    try:
        return load_scenario(arg, [*overrides, *extra])
    except ScenarioError as exc:
        _fail(str(exc))
        raise  # unreachable; keeps type checkers content


def _progress_bar(total: int, unit: str, quiet: bool = False):
    """A progress bar on the terminal (off when stderr is not one, or with ``quiet``).

    It writes to its own duplicate of file descriptor 2, which the runner sends to a log
    file while SUMO runs in this process (SUMO's console chatter)."""
    from tqdm import tqdm

    try:
        console = os.fdopen(os.dup(sys.stderr.fileno()), "w", buffering=1)
    except (AttributeError, OSError, ValueError):  # stderr is not a real file (e.g. in tests)
        console = sys.stderr
    return tqdm(total=total, unit=unit, file=console, leave=False, disable=True if quiet else None)


set_option = click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override a scenario field, e.g. --set drivers.aggressive_share=0.5",
)


@click.group()
@click.version_option(__version__, prog_name="gameplan-sumo")
def main() -> None:
    """Game-theoretic junction management (GamePlan) for Eclipse SUMO."""


@main.command()
@click.argument("scenario")
@click.option("--strategy", type=click.Choice(available_strategies()), help="Junction strategy.")
@click.option("--seed", type=int, help="Seed of the demand, the drivers and SUMO.")
@set_option
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    help="Result folder [default: results/<scenario>/<strategy>-seed<seed>].",
)
@click.option(
    "--backend", type=click.Choice(["libsumo", "traci"]), default="libsumo", show_default=True
)
@click.option(
    "--attach",
    "attach_port",
    type=int,
    metavar="PORT",
    help="Attach (TraCI) to a SUMO started with --remote-port PORT on the written run.sumocfg.",
)
@click.option("--gui", is_flag=True, help="Run in sumo-gui (TraCI backend).")
@click.option("--quiet", is_flag=True, help="No progress bar, only the summary path.")
@click.option(
    "--decision-service",
    "decision_service",
    metavar="URL",
    help="Ask this decision service (gameplan-sumo serve) instead of deciding in process.",
)
def run(
    scenario: str,
    strategy: str | None,
    seed: int | None,
    overrides: tuple[str, ...],
    out_dir: Path | None,
    backend: str,
    attach_port: int | None,
    gui: bool,
    quiet: bool,
    decision_service: str | None,
) -> None:
    """Simulate SCENARIO (a YAML file or a bundled name) and write its results."""
    scn = _load(scenario, overrides, strategy=strategy, seed=seed)
    if gui or attach_port is not None:
        backend = "traci"
    try:
        prep = prepare_run(scn)
    except (ScenarioError, SumoStartError) as exc:
        _fail(str(exc))
    out = out_dir or Path("results") / scn.name / f"{scn.strategy}-seed{scn.seed}"

    def ready(config: Path) -> None:
        if attach_port is not None:
            click.echo(
                f"waiting for SUMO: start it with\n  sumo-gui -c {config} --remote-port {attach_port}",
                err=True,
            )

    bar = _progress_bar(round(prep.end_s), "sim-s", quiet)

    def progress(t: float, end: float) -> None:
        bar.update(round(min(t, end)) - bar.n)

    remote = {}
    if decision_service:
        from .service.client import ServiceControllerFactory

        remote["make_controller"] = ServiceControllerFactory(decision_service, scn.seed)
    try:
        summary = run_prepared(
            prep,
            out,
            backend=backend,
            attach_port=attach_port,
            gui=gui,
            progress=progress,
            on_ready=ready,
            **remote,
        )
    except SumoStartError as exc:
        bar.close()
        _fail(str(exc))
    except Exception as exc:  # noqa: BLE001 - any simulation failure: say it, keep error.json
        bar.close()
        _fail(
            f"run failed ({type(exc).__name__}: {exc}); details in {out / ERROR}",
            EXIT_RUN_FAILED,
        )
    bar.close()
    if not quiet:
        figures = summary.to_dict()
        keys = (
            "strategy",
            "seed",
            "vehicles_departed",
            "vehicles_arrived",
            "collisions",
            "collisions_per_1000_veh",
            "deadlocks",
            "teleports",
            "mean_time_loss_s",
            "throughput_veh_h",
            "wall_s",
        )
        width = max(map(len, keys))
        for k in keys:
            click.echo(f"{k:<{width}}  {figures[k]}")
    click.echo(str(out / SUMMARY))


@main.command()
@click.argument("scenario")
@set_option
def validate(scenario: str, overrides: tuple[str, ...]) -> None:
    """Check SCENARIO (schema, network, junctions, demand, SUMO options) without running it."""
    scn = _load(scenario, overrides)
    try:
        prep = prepare_run(scn)
    except (ScenarioError, SumoStartError) as exc:
        _fail(str(exc))
    click.echo(
        f"ok: {scn.name}: network {prep.net_path.name}, junctions {', '.join(prep.network.junctions)}, "
        f"{len(prep.vehicles)} vehicles planned, strategy {scn.strategy}"
    )


@main.command("profile-eval")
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
    try:
        paths = [resolve_scenario(s) for s in scenarios]
    except ScenarioError as exc:
        _fail(str(exc))
    for path in paths:
        _load(str(path), overrides)
    bar = _progress_bar(len(paths) * seeds, "run")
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
        _fail(str(exc))
    bar.close()
    for name, result in doc["results"].items():
        for profile, r in result["profiles"].items():
            auc, rho = r["roc_auc"], r["spearman_valuation"]
            click.echo(
                f"{name:<14} {profile:<14} AUC {auc['mean']} ± {auc['ci95']}   "
                f"rho {rho['mean']} ± {rho['ci95']}   n={r['vehicles']}"
            )
    click.echo(str(out_dir / "profile_eval.json"))


@main.command()
@click.argument("sweep_file", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), required=True)
@click.option("--workers", type=click.IntRange(min=1), help="Local processes [default: cores].")
@click.option("--scheduler", metavar="tcp://HOST:PORT", help="Run on this Dask cluster instead.")
@click.option("--resume", is_flag=True, help="Skip runs whose results are complete.")
def sweep(
    sweep_file: Path, out_dir: Path, workers: int | None, scheduler: str | None, resume: bool
) -> None:
    """Run every combination of SWEEP_FILE's axes and seeds; write OUT/runs.parquet.

    Exit code 1 if any run failed (each failure is recorded with its error).
    """
    try:
        spec = load_sweep(sweep_file)
    except ScenarioError as exc:
        _fail(str(exc))
    factory = (
        dask_executor(scheduler) if scheduler else local_executor(workers or os.cpu_count() or 1)
    )
    bar = _progress_bar(len(spec.runs), "run")

    def progress(done: int, failed: int, total: int) -> None:
        bar.update(done - bar.n)
        bar.set_postfix(failed=failed, left=total - done)

    table = run_sweep(spec, out_dir, factory, resume=resume, progress=progress)
    bar.close()
    failed = int((table["status"] == "failed").sum())
    click.echo(f"{len(table)} runs, {failed} failed: {out_dir / SWEEP_RUNS}")
    if failed:
        sys.exit(EXIT_RUN_FAILED)


@main.command()
@click.argument("sweep_dir", type=click.Path(exists=True, file_okay=False, path_type=Path))
def report(sweep_dir: Path) -> None:
    """Tables (numeric CSV and Markdown with captions), paired comparisons against gameplan,
    and plots of a sweep, into SWEEP_DIR/report/."""
    if not (sweep_dir / SWEEP_RUNS).is_file():
        _fail(f"{sweep_dir}: no runs.parquet (run gameplan-sumo sweep first)")
    written = write_report(sweep_dir)
    for warning in written.warnings:
        click.echo(f"warning: {warning}", err=True)
    for path in written.files:
        click.echo(str(path))


@main.group()
def networks() -> None:
    """Bundled networks (plain-XML sources built with netconvert)."""


@networks.command("list")
def networks_list() -> None:
    """List the bundled networks."""
    width = max(map(len, BUNDLED))
    for name, source in BUNDLED.items():
        click.echo(f"{name:<{width}}  {source.description}")


@networks.command("build")
@click.argument("name", required=False)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("build/networks"),
    show_default=True,
)
def networks_build(name: str | None, out_dir: Path) -> None:
    """Build NAME (or every bundled network) into a folder for netedit / sumo-gui."""
    names = [name] if name else list(BUNDLED)
    for n in names:
        try:
            click.echo(str(build_network(n, out_dir)))
        except ScenarioError as exc:
            _fail(str(exc))


@main.command()
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to bind.")
@click.option("--port", type=click.IntRange(0, 65535), default=8080, show_default=True)
@click.option(
    "--config",
    "config_file",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="YAML/JSON limits (README: Decision service).",
)
@click.option(
    "--token-file",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="Require this bearer token (needed to bind beyond loopback).",
)
def serve(host: str, port: int, config_file: Path | None, token_file: Path | None) -> None:
    """Run the decision service (HTTP/JSON, OpenAPI at /openapi.json) until interrupted."""
    from .service.server import serve as serve_forever
    from .sumo.netread import load_network_model

    try:
        serve_forever(host, port, config_file, token_file, reader=load_network_model)
    except ScenarioError as exc:
        _fail(str(exc))


@main.command("show")
@click.argument("scenario")
@set_option
def show(scenario: str, overrides: tuple[str, ...]) -> None:
    """Print SCENARIO with every default filled in (as JSON)."""
    click.echo(json.dumps(_load(scenario, overrides).to_dict(), indent=2))


if __name__ == "__main__":  # pragma: no cover
    main()
