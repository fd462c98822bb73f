"""Help a newcomer can use (issue 22): every command's --help ends with examples, and a
mistyped key, strategy or bundled name gets a 'did you mean'."""

from __future__ import annotations

import click
import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main
from gameplan_sumo.config.suggest import did_you_mean


def _commands(group: click.Group, prefix: tuple[str, ...] = ()):
    for name, command in group.commands.items():
        if isinstance(command, click.Group):
            yield from _commands(command, (*prefix, name))
        else:
            yield (*prefix, name)


@pytest.mark.parametrize("command", list(_commands(main)), ids=" ".join)
def test_every_command_has_examples(command):
    result = CliRunner().invoke(main, [*command, "--help"])
    assert result.exit_code == 0
    examples = result.output.split("Examples:", 1)
    assert len(examples) == 2, f"{' '.join(command)} --help has no examples"
    assert f"gameplan-sumo {' '.join(command)}" in examples[1]


@pytest.mark.parametrize(
    ("args", "hint"),
    [
        (["validate", "intersectoin"], "did you mean 'intersection'?"),
        (["validate", "intersection", "--set", "strategy=gamplan"], "did you mean 'gameplan'?"),
        (["validate", "intersection", "--set", "durationn_s=60"], "did you mean 'duration_s'?"),
        (
            ["validate", "intersection", "--set", "demand.veh_per_huor=60"],
            "did you mean 'veh_per_hour'?",
        ),
        (["validate", "intersection", "--set", "network=roundabot"], "did you mean 'roundabout'?"),
    ],
)
def test_did_you_mean(args, hint):
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2 and hint in result.output


def test_did_you_mean_in_a_sweep_file(tmp_path):
    sweep = tmp_path / "s.yaml"
    sweep.write_text("schema_version: 1\nbase: merge\naxis: {strategy: [sumo]}\n")
    result = CliRunner().invoke(main, ["sweep", str(sweep), "--dry-run"])
    assert result.exit_code == 2 and "axis: unknown key; did you mean 'axes'?" in result.output


def test_nothing_close_suggests_nothing():
    assert did_you_mean("zzzz", ["gameplan", "fifo"]) == ""
