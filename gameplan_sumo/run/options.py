"""The SUMO options of a run, and SUMO itself as their checker.

A run's options come in three sets, all on the same inputs (copied into the run folder):
the run's own (its outputs under their plain names), the replay of SUMO's own rules (every
output prefixed ``native-rules.``, so replaying never overwrites the run's results) and the
empty network that ``fcdReplay.py`` draws a recorded trajectory on.
"""

from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path

from ..model.errors import ScenarioError
from ..sumo.binaries import binary
from ..sumo.errors import SumoStartError
from .files import (
    ADDITIONAL,
    COLLISIONS,
    EDGEDATA,
    FCD,
    REPLAY_PREFIX,
    SSM,
    STATISTICS,
    SUMO_LOG,
    TRIPINFO,
)

#: SUMO's surrogate safety device: time to collision and post-encroachment time, every
#: vehicle equipped; conflicts are logged when TTC < 3 s or PET < 2 s (summaries use
#: tighter cut-offs, see ``run.ssm``).
SSM_OPTIONS = {
    "device.ssm.probability": "1",
    "device.ssm.measures": "TTC PET",
    "device.ssm.thresholds": "3.0 2.0",
}

#: SUMO's emission device on every vehicle: fuel, CO2 and NOx per trip in tripinfo (each
#: vehicle type's emission class; SUMO's default for a passenger car unless the user's type
#: says otherwise).
EMISSION_OPTIONS = {"device.emissions.probability": "1"}

#: Options whose values every figure relies on (SUMO's collision check, no teleports, the
#: outputs we read): a scenario changes them only with ``allow_option_override``.
PROTECTED = frozenset(
    {
        "net-file",
        "begin",
        "end",
        "step-length",
        "seed",
        "collision.check-junctions",
        "collision.action",
        "collision.mingap-factor",
        "collision-output",
        "tripinfo-output",
        "tripinfo-output.write-unfinished",
        "statistic-output",
        "time-to-teleport",
        "log",
        "fcd-output",
        *SSM_OPTIONS,
        *EMISSION_OPTIONS,
        "device.ssm.file",
    }
)
#: Options that make SUMO do something other than run this simulation, or that the tool
#: sets when it starts SUMO: never from a scenario.
NOT_SCENARIO_OPTIONS = frozenset(
    {
        "help",
        "version",
        "configuration-file",
        "save-configuration",
        "save-configuration.relative",
        "save-template",
        "save-schema",
        "save-commented",
        "print-options",
        "remote-port",
        "num-clients",
        "start",
        "quit-on-end",
    }
)
#: Options a scenario's value is added to (comma-separated) rather than replacing ours.
APPENDED = ("route-files", "additional-files")


def outputs(prefix: str = "", ssm: bool = True, fcd: bool = False) -> dict[str, str]:
    """Output options (file names in the run folder), each name prefixed with ``prefix``."""
    files = {
        "collision-output": COLLISIONS,
        "tripinfo-output": TRIPINFO,
        "statistic-output": STATISTICS,
        "log": SUMO_LOG,
    }
    if ssm:
        files["device.ssm.file"] = SSM
    if fcd:
        files["fcd-output"] = FCD
    return {k: prefix + v for k, v in files.items()}


def replay_additional_text(prefix: str = "") -> str:
    """The edgeData additional file (crossings per junction), writing ``{prefix}edgedata.xml``."""
    return (
        f'<additional>\n    <edgeData id="crossings" file="{prefix}{EDGEDATA}" '
        'excludeEmpty="true"/>\n</additional>\n'
    )


def replay_options(run_options: Mapping[str, str]) -> dict[str, str]:
    """The run's options with every output renamed ``native-rules.*`` (and no fcd)."""
    options = {k: v for k, v in run_options.items() if k != "fcd-output"}
    renamed = outputs(REPLAY_PREFIX, ssm="device.ssm.file" in options)
    options.update({k: v for k, v in renamed.items() if k in options})
    options["additional-files"] = options["additional-files"].replace(
        ADDITIONAL, REPLAY_PREFIX + ADDITIONAL, 1
    )
    return options


def watch_options(run_options: Mapping[str, str]) -> dict[str, str]:
    """Only the network and the clock: what fcdReplay.py moves the recorded vehicles over."""
    keep = ("net-file", "begin", "end", "step-length")
    return {k: run_options[k] for k in keep}


def option_args(options: Mapping[str, str]) -> list[str]:
    return [item for key, value in options.items() for item in (f"--{key}", value)]


def absolute(options: Mapping[str, str], folder: Path) -> dict[str, str]:
    """File options made absolute against ``folder`` (SUMO resolves relative names on the
    command line against the working directory, in a config file against the file)."""
    files = {*outputs(ssm=True, fcd=True), "net-file", *APPENDED}
    out = dict(options)
    for key in files & set(out):
        out[key] = ",".join(str(folder / name) for name in out[key].split(","))
    return out


def save_config(options: Mapping[str, str], folder: Path, name: str) -> Path:
    """Write ``folder/name`` with ``sumo --save-configuration``; SUMO checks every option.

    Raises SumoStartError with SUMO's own error lines."""
    cmd = [binary("sumo"), *option_args(options), "--save-configuration", name]
    proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
        errors = [ln for ln in lines if ln.startswith("Error")] or lines or ["unknown error"]
        raise SumoStartError("SUMO rejected the options: " + " ".join(errors[:2]))
    if not (folder / name).is_file():
        raise SumoStartError(f"SUMO wrote no configuration ({(proc.stdout or proc.stderr)[:200]})")
    return folder / name


def check_options(
    ours: Mapping[str, str], user: Mapping[str, str], folder: Path, allow_override: bool
) -> dict[str, str]:
    """Merge a scenario's ``sumo.options`` into ours and let SUMO check the result.

    Errors name the option: a protected option changed without ``allow_override`` (also
    through a synonym, found in the configuration SUMO saves), or the option SUMO rejects.
    """
    merged = dict(ours)
    for key, value in user.items():
        if key in NOT_SCENARIO_OPTIONS:
            raise ScenarioError(
                f"sumo.options.{key}: not an option of a simulation (gameplan-sumo starts, "
                "configures and attaches to SUMO itself)"
            )
        if key in APPENDED:
            merged[key] = f"{merged[key]},{value}" if key in merged else value
        elif key in PROTECTED and not allow_override and value != ours.get(key):
            raise ScenarioError(_protected_message(key))
        else:
            merged[key] = value
    try:
        saved = save_config(merged, folder, "check.sumocfg")
    except SumoStartError as exc:
        for key, value in user.items():  # which of the scenario's options does SUMO reject?
            try:
                save_config({**ours, key: value}, folder, "one.sumocfg")
            except SumoStartError as one:
                detail = str(one).removeprefix("SUMO rejected the options: ")
                raise SumoStartError(
                    f"sumo.options.{key}: SUMO rejects {value!r}: {detail}"
                ) from None
        raise exc
    if not allow_override:
        effective = {el.tag: el.get("value") for el in ET.parse(saved).getroot().iter()}
        for key in PROTECTED & set(ours):
            if effective.get(key, ours[key]) != ours[key] and key not in ("net-file",):
                raise ScenarioError(_protected_message(key, via_synonym=True))
    return merged


def _protected_message(key: str, via_synonym: bool = False) -> str:
    how = " (through another name for it)" if via_synonym else ""
    return (
        f"sumo.options.{key}: gameplan-sumo sets this option itself{how} (collision checking, "
        "teleports, the outputs it reads); pass --allow-option-override to change it anyway"
    )
