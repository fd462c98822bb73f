"""Every bad input of issue 12: one line naming the key or file, exit 2, nothing written
(``validate`` too, and nothing hangs); a SUMO error in its log fails the run (exit 1)."""

from __future__ import annotations

import json
import os

import pytest
from click.testing import CliRunner

from gameplan_sumo.cli import main

from .conftest import SCENARIOS

pytestmark = pytest.mark.sumo

MINIMAL = "schema_version: 1\nnetwork: intersection\njunctions: [C]\nduration_s: 60\n"


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def refused(tmp_path, *args, command="run"):
    """Run ``command`` expecting exit 2 with one ``error:`` line and no output folder."""
    out = tmp_path / "never"
    extra = ["--out", out] if command == "run" else []
    result = invoke(command, *args, *extra)
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.output
    assert not out.exists(), "bad input must not write anything"
    return lines[0]


@pytest.mark.parametrize("command", ["run", "validate"])
@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("duration_s: .inf\n", "duration_s: must be a finite number"),
        ("demand: {veh_per_hour: .inf}\n", "demand.veh_per_hour: must be a finite number"),
        ("drain_s: .nan\n", "drain_s: must be a finite number"),
        ("drivers: {aggressive_share: .nan}\n", "drivers.aggressive_share: must be a finite"),
        ("duration_s: 1e12\n", "duration_s: must be <="),
        ("step_length_s: 1e-9\n", "step_length_s: must be >= 0.001 s"),
        ("demand: {veh_per_hour: 0}\n", "demand.veh_per_hour: no vehicle is planned"),
        ("drivers: {aggressive_count: 500}\n", "drivers.aggressive_count: 500 aggressive"),
        ("seed: 1\nseed: 2\n", "seed: key given twice (first on line 5)"),
        ("colour: red\n", "colour: unknown key"),
        ("control: {gridlock_clear_s: -1}\n", "control.gridlock_clear_s: must be >= 0"),
        ("control: {cycle_reserve_veh: -1}\n", "control.cycle_reserve_veh: must be >= 0"),
        ("sumo: {options: {time-to-teleport: 5}}\n", "sumo.options.time-to-teleport: gameplan"),
        ("sumo: {options: {collision.action: explode}}\n", "pass --allow-option-override"),
        ("sumo: {options: {tripinfo: x.xml}}\n", "sumo.options.tripinfo: SUMO rejects"),
        ("sumo: {options: {help: true}}\n", "sumo.options.help: not an option of a simulation"),
        ("sumo: {options: {save-template: t.xml}}\n", "sumo.options.save-template: not an"),
        (
            "sumo: {options: {device.ssm.deterministic: 1.0}}\n",
            "sumo.options.device.ssm.deterministic: SUMO rejects '1.0'",
        ),
    ],
)
def test_bad_scenario_file(tmp_path, scenario_file, command, text, words):
    base = MINIMAL.replace("duration_s: 60\n", "") if text.startswith("duration_s") else MINIMAL
    line = refused(tmp_path, scenario_file(base + text), command=command)
    assert words in line, line


def test_unknown_key_lists_only_user_keys(tmp_path, scenario_file):
    line = refused(tmp_path, scenario_file(MINIMAL + "colour: red\n"))
    assert "base_dir" not in line and "duration_s" in line
    line = refused(tmp_path, scenario_file(MINIMAL + "base_dir: /etc\n"))
    assert line.startswith("error: ") and "base_dir: unknown key" in line


@pytest.mark.parametrize("command", ["run", "validate"])
def test_binary_scenario_file(tmp_path, command):
    path = tmp_path / "scn.yaml"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe")
    assert "not a text file" in refused(tmp_path, path, command=command)
    path.write_bytes(b"network: \xff\xfe intersection\n")
    assert "not UTF-8 text" in refused(tmp_path, path, command=command)


def test_exponent_numbers_are_numbers_and_option_types_are_kept(tmp_path, scenario_file):
    text = MINIMAL.replace("duration_s: 60", "duration_s: 6e1") + "sumo: {options: {threads: 2}}\n"
    result = invoke("show", scenario_file(text))
    shown = json.loads(result.output)
    assert shown["duration_s"] == 60.0 and shown["sumo"]["options"]["threads"] == 2
    out = tmp_path / "ok"
    result = invoke("run", scenario_file(text), "--out", out, "--quiet", "--no-ssm")
    assert result.exit_code == 0, result.output
    assert json.loads((out / "summary.json").read_text())["sumo_options"]["threads"] == "2"


def test_a_sumo_error_in_its_log_fails_the_run(tmp_path, scenario_file):
    """SUMO logs an unknown collision action and falls back to its default: that run did not
    run as asked, so it fails (exit 1) with SUMO's message, and leaves no summary."""
    path = scenario_file(MINIMAL + "sumo: {options: {collision.action: explode}}\n")
    out = tmp_path / "out"
    result = invoke("run", path, "--out", out, "--allow-option-override", "--quiet")
    assert result.exit_code == 1, result.output
    assert "Invalid collision.action 'explode'" in result.output
    assert not (out / "summary.json").exists() and (out / "error.json").exists()


def test_override_is_possible_with_the_explicit_flag(tmp_path, scenario_file):
    path = scenario_file(MINIMAL + "sumo: {options: {time-to-teleport: 300}}\n")
    result = invoke("validate", path, "--allow-option-override")
    assert result.exit_code == 0, result.output


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_out_is_bad_input(tmp_path, scenario_file):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    result = invoke("run", scenario_file(MINIMAL), "--out", locked / "run")
    assert result.exit_code == 2 and "cannot write into" in result.output


def test_out_that_is_a_file_or_below_one_is_bad_input(tmp_path, scenario_file):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out in (blocker, blocker / "run"):
        result = invoke("run", scenario_file(MINIMAL), "--out", out)
        assert result.exit_code == 2, result.output
        assert result.output.startswith("error: --out"), result.output
    assert blocker.read_text() == "x"


def test_override_of_a_sumo_option_with_dots(tmp_path):
    line = refused(
        tmp_path, SCENARIOS / "intersection.yaml", "--set", "sumo.options.collision.action=none"
    )
    assert "sumo.options.collision.action:" in line


def test_run_help_says_what_the_default_strategy_does():
    text = " ".join(invoke("run", "--help").output.split())
    assert "sumo: SUMO's own right of way, no controller" in text


def test_a_binary_or_duplicate_keyed_sweep_file_is_bad_input(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_bytes(b"\x00\x01binary")
    result = invoke("sweep", path, "--out", tmp_path / "out")
    assert result.exit_code == 2 and "not a text file" in result.output
    path.write_text("schema_version: 1\nbase: merge\nseeds: 1\nseeds: 2\n")
    result = invoke("sweep", path, "--out", tmp_path / "out")
    assert result.exit_code == 2 and "seeds: key given twice" in result.output
    assert not (tmp_path / "out").exists()


def test_unwritable_out_is_bad_input_before_anything_runs(tmp_path, scenario_file, monkeypatch):
    """As root every folder is writable, so the file system's refusal is simulated."""
    import gameplan_sumo.cli.common as common

    class ReadOnly:
        @staticmethod
        def mkdtemp(**_kwargs):
            raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(common, "tempfile", ReadOnly)
    result = invoke("run", scenario_file(MINIMAL), "--out", tmp_path / "ro" / "run")
    assert result.exit_code == 2, result.output
    assert "cannot write into" in result.output and "Permission denied" in result.output
    assert not (tmp_path / "ro").exists()
