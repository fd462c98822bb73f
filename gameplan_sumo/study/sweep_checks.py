"""Checking a sweep before it runs, once per distinct set of inputs.

Every run of a sweep is loaded (schema and ranges: ``config.sweep_file.load_sweep``). What
only a network and SUMO can say (junctions, approaches, planned demand, SUMO's option
parser: ``run.prepare_run``) is asked once per distinct *input set*: the fields that
``prepare_run`` reads (network, signals, junctions, demand, durations, SUMO options, the
aggressive count). Fields it never reads (strategy, compliance, the aggressive share,
behaviour, control, incentive settings, speed limit, the seed) only pass the schema check.
A 10,000-combination sweep over such fields checks its network once.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ..config.loading import load_scenario
from ..config.schema import Scenario
from ..config.sweep_file import Sweep, describe
from ..model.errors import ScenarioError
from ..run import prepare_run
from ..sumo.backend import SumoStartError
from .interrupts import raise_if_stop_requested

#: Fewer expected vehicles than this in a run: the draw of one seed may plan none, so such
#: an input set is checked on its own.
FEW_VEHICLES = 20


def input_set(scenario: Scenario) -> str:
    """The part of a scenario that ``prepare_run`` reads, as text (equal text: one check)."""
    data = scenario.to_dict()
    demand = dict(data["demand"])
    rates = demand.pop("veh_per_hour")
    total = sum(rates.values()) if isinstance(rates, dict) else float(rates)
    few = total * scenario.duration_s / 3600.0 < FEW_VEHICLES
    shape = sorted(rates) if isinstance(rates, dict) else "every approach"
    doc = {
        "network": data["network"],
        "base_dir": scenario.base_dir,
        "signals": data["signals"],
        "signal_removal_type": data["signal_removal_type"],
        "junctions": data["junctions"],
        "demand": demand,
        "rates": [shape, total <= 0, few, rates if few else None],
        "aggressive_count": data["drivers"]["aggressive_count"],
        "times": [data["duration_s"], data["drain_s"], data["step_length_s"]],
        "sumo": data["sumo"],
    }
    return json.dumps(doc, sort_keys=True, default=str)


@dataclass(frozen=True)
class CheckReport:
    """What a check found: runs, distinct combinations and input sets checked."""

    runs: int
    combinations: int
    input_sets: int


def check_runs(
    sweep: Sweep,
    progress: Callable[[int, int], None] | None = None,
    loaded: Mapping[str, Scenario] | None = None,
) -> CheckReport:
    """Check a sweep's runs against their networks and SUMO's option parser, one
    ``prepare_run`` per distinct input set (its first seed); ScenarioError naming the run.
    ``progress(done, total)`` after each run; ``loaded``: scenarios already loaded, by key."""
    loaded = loaded or {}
    seen_combos: set[str] = set()
    seen_inputs: set[str] = set()
    for k, spec in enumerate(sweep.runs):
        combo = json.dumps([spec.base, spec.block, spec.params], sort_keys=True, default=str)
        if combo not in seen_combos:
            raise_if_stop_requested()
            seen_combos.add(combo)
            try:
                scenario = loaded.get(spec.key) or load_scenario(spec.base, spec.overrides())
                inputs = input_set(scenario)
                if inputs not in seen_inputs:
                    prepare_run(scenario)
                    seen_inputs.add(inputs)
            except (ScenarioError, SumoStartError) as exc:
                raise ScenarioError(
                    f"{describe_run(spec.block, spec.params, spec.seed)}: {exc}"
                ) from None
        if progress:
            progress(k + 1, len(sweep.runs))
    return CheckReport(len(sweep.runs), len(seen_combos), len(seen_inputs))


def describe_run(block: str, params: dict[str, Any], seed: int) -> str:
    """``run block: key=value, ... seed n`` for messages."""
    label = f"{block}: " if block else ""
    return f"run {label}{describe(params)} seed {seed}"
