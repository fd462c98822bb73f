"""One scenario: ``run``, ``validate``, ``show``, ``watch``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import click

from ..control import available_strategies
from ..model.errors import ScenarioError
from ..sumo.binaries import binary, sumo_home
from .common import (
    EXIT_INTERRUPTED,
    EXIT_RUN_FAILED,
    check_writable,
    examples,
    fail,
    load,
    main,
    override_option,
    progress_bar,
    set_option,
)

#: What ``run`` prints (the rest is in summary.json).
SHOWN = (
    "strategy",
    "seed",
    "vehicles_departed",
    "vehicles_arrived",
    "collisions",
    "collisions_per_1000_veh",
    "ttc_conflicts_per_1000_veh",
    "pet_conflicts_per_1000_veh",
    "deadlocks",
    "deadlocks_in_cycles",
    "teleports",
    "mean_time_loss_s",
    "total_delay_veh_h",
    "throughput_veh_h",
    "auctions",
    "defections",
    "forced_releases",
    "refused_commands",
    "gridlock_cycles",
    "time_welfare",
    "wall_s",
)


@main.command(
    epilog=examples(
        "gameplan-sumo run intersection --strategy gameplan --seed 2",
        "gameplan-sumo run scenarios/merge.yaml --set duration_s=600 --out results/m",
        "gameplan-sumo run my.net.xml --strategy fifo   # a network alone is a scenario",
    )
)
@click.argument("scenario")
@click.option(
    "--strategy",
    type=click.Choice(available_strategies()),
    help="Junction strategy [default: the scenario's; the bundled ones say sumo: SUMO's own "
    "right of way, no controller]. gameplan: auctions ordered by behaviour scores.",
)
@click.option("--seed", type=int, help="Seed of the demand, the drivers and SUMO.")
@set_option
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path),
    help="Result folder [default: results/<scenario>/<strategy>-seed<seed>-<hash>].",
)
@click.option("--force", is_flag=True, help="Overwrite a finished run in the result folder.")
@click.option("--fcd", is_flag=True, help="Also record trajectories (fcd.xml) to watch later.")
@click.option("--no-ssm", is_flag=True, help="Skip SUMO's surrogate safety device (faster).")
@override_option
@click.option(
    "--backend", type=click.Choice(["libsumo", "traci"]), default="libsumo", show_default=True
)
@click.option(
    "--attach",
    "attach_port",
    type=click.IntRange(1, 65535),
    metavar="PORT",
    help="Write attach.sumocfg and wait for a sumo-gui started on it with --remote-port PORT.",
)
@click.option(
    "--attach-timeout",
    type=click.FloatRange(min=1),
    default=60,
    show_default=True,
    help="Seconds to wait for that sumo-gui.",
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
    force: bool,
    fcd: bool,
    no_ssm: bool,
    allow_option_override: bool,
    backend: str,
    attach_port: int | None,
    attach_timeout: float,
    gui: bool,
    quiet: bool,
    decision_service: str | None,
) -> None:
    """Simulate SCENARIO (a YAML file or a bundled name) and write its results."""
    from ..run import prepare_run
    from ..run import run as run_prepared
    from ..run.files import ERROR, SUMMARY
    from ..run.identity import default_run_folder
    from ..service.client import ServiceCallError
    from ..sumo.backend import SumoStartError

    scn = load(scenario, overrides, strategy=strategy, seed=seed)
    if gui or attach_port is not None:
        backend = "traci"
    try:
        prep = prepare_run(
            scn, ssm=not no_ssm, fcd=fcd, allow_option_override=allow_option_override
        )
    except (ScenarioError, SumoStartError) as exc:
        fail(str(exc))
    out = out_dir or default_run_folder(scn, prep.net_path)
    check_writable(out, force)
    for note in prep.notes:
        click.echo(f"note: {note}", err=True)

    def ready(config: Path) -> None:
        if attach_port is not None:
            click.echo(
                f"start SUMO on the run's inputs:\n  {binary('sumo-gui')} -c {config} "
                f"--remote-port {attach_port}",
                err=True,
            )

    shown_wait = []

    def waiting(left_s: float) -> None:
        """A countdown rewritten in place on a terminal; a single line otherwise."""
        tty = sys.stderr.isatty()
        if tty or not shown_wait:
            line = f"waiting for SUMO on port {attach_port}: {left_s:3.0f} s left "
            click.echo(("\r" if tty else "") + line, nl=not tty, err=True)
            shown_wait.append(left_s)

    bar = progress_bar(round(prep.end_s), "sim-s", quiet or attach_port is not None)

    def progress(t: float, end: float) -> None:
        bar.update(round(min(t, end)) - bar.n)

    remote = {}
    if decision_service:
        from ..service.remote import ServiceControllerFactory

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
            attach_timeout_s=attach_timeout,
            on_wait=waiting,
            **remote,
        )
    except KeyboardInterrupt:
        bar.close()
        fail(f"interrupted; {out} holds no finished run", EXIT_INTERRUPTED)
    except SumoStartError as exc:
        bar.close()
        fail(str(exc), EXIT_RUN_FAILED if attach_port is not None else 2)
    except ServiceCallError as exc:
        bar.close()
        fail(f"run failed: {exc}; details in {out / ERROR}", EXIT_RUN_FAILED)
    except Exception as exc:  # noqa: BLE001 - any simulation failure: say it, keep error.json
        bar.close()
        fail(f"run failed ({type(exc).__name__}: {exc}); details in {out / ERROR}", EXIT_RUN_FAILED)
    finally:
        if remote:
            remote["make_controller"].close()  # delete the run's area
    bar.close()
    if shown_wait and sys.stderr.isatty():
        click.echo(err=True)  # end the countdown's line
    if not quiet:
        figures = summary.to_dict()
        width = max(map(len, SHOWN))
        for k in SHOWN:
            if figures.get(k) is not None:
                click.echo(f"{k:<{width}}  {figures[k]}")
    click.echo(str(out / SUMMARY))


@main.command(
    epilog=examples(
        "gameplan-sumo validate intersection",
        "gameplan-sumo validate my.yaml --set demand.veh_per_hour=600",
    )
)
@click.argument("scenario")
@set_option
@override_option
def validate(scenario: str, overrides: tuple[str, ...], allow_option_override: bool) -> None:
    """Check SCENARIO (schema, network, junctions, demand, SUMO options) without running it."""
    from ..run import prepare_run
    from ..sumo.errors import SumoStartError

    scn = load(scenario, overrides)
    try:
        prep = prepare_run(scn, allow_option_override=allow_option_override)
    except (ScenarioError, SumoStartError) as exc:
        fail(str(exc))
    for note in prep.notes:
        click.echo(f"note: {note}", err=True)
    click.echo(
        f"ok: {scn.name}: network {prep.net_path.name}, junctions {', '.join(prep.network.junctions)}, "
        f"{len(prep.vehicles)} vehicles planned, strategy {scn.strategy}"
    )


@main.command(
    "show",
    epilog=examples(
        "gameplan-sumo show intersection", "gameplan-sumo show intersection --set strategy=gameplan"
    ),
)
@click.argument("scenario")
@set_option
def show(scenario: str, overrides: tuple[str, ...]) -> None:
    """Print SCENARIO with every default filled in (as JSON)."""
    click.echo(json.dumps(load(scenario, overrides).to_dict(), indent=2))


@main.command(
    epilog=examples(
        "gameplan-sumo run intersection --fcd --out results/watch-me",
        "gameplan-sumo watch results/watch-me",
    )
)
@click.argument("folder", type=click.Path(exists=True, file_okay=False, path_type=Path))
@click.option("--print-only", is_flag=True, help="Print the command instead of starting it.")
def watch(folder: Path, print_only: bool) -> None:
    """Watch a run again in sumo-gui: its recorded trajectories (run --fcd) replayed by
    SUMO's tools/fcdReplay.py on the run's network. Vehicles appear as moving points."""
    from ..run.files import FCD, WATCH_CONFIG

    if not (folder / FCD).is_file() or not (folder / WATCH_CONFIG).is_file():
        fail(f"{folder}: no {FCD} (run the scenario again with --fcd)")
    home = sumo_home()
    script = home / "tools" / "fcdReplay.py" if home else None
    if script is None or not script.is_file():
        fail("SUMO's tools/fcdReplay.py was not found (install the eclipse-sumo package)")
    cmd = [sys.executable, str(script), "-k", WATCH_CONFIG, "-f", FCD]
    if print_only:
        click.echo(f"cd {folder.resolve()} && SUMO_HOME={home} " + " ".join(cmd))
        return
    env = {**os.environ, "SUMO_HOME": str(home)}
    sys.exit(subprocess.run(cmd, cwd=folder, env=env, check=False).returncode)
