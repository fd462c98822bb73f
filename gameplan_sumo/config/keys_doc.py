"""Every scenario key with its type, default and meaning, read from the schema itself (the
dataclasses and their ``#:`` comments), for the user guide's key table
(``docs/guide/scenarios.md``; a test keeps the two the same)."""

from __future__ import annotations

import dataclasses
import inspect
import json
import re
import typing
from typing import Any

from .schema import Scenario

#: Keys the loader fills in itself (never written in a file).
_HIDDEN = {"base_dir"}
#: Meanings of the keys whose schema field has no ``#:`` comment.
_NOTES = {
    "name": "Names the result folders (one safe folder name, at most 100 characters); "
    "default: the file's name without .yaml.",
    "schema_version": "The scenario schema this file is written for.",
    "strategy": "``sumo`` (SUMO's own right of way, no controller), ``gameplan``, "
    "``economic``, ``fifo``, ``random``.",
    "seed": "Seeds the demand, the drivers and SUMO.",
    "drain_s": "Extra time after the demand period for the last vehicles to finish [s].",
    "step_length_s": "SUMO's step [s], in (0, 1].",
    "signal_removal_type": "The junction type removed signals become.",
    "demand.mode": "``flow`` (Poisson arrivals per approach), ``episode`` (n vehicles reach "
    "the junction together) or ``routes`` (the vehicles of ``demand.route_files``).",
}


def _comments(cls: type) -> dict[str, str]:
    """The ``#:`` comment lines above each field of a dataclass, joined."""
    out: dict[str, str] = {}
    pending: list[str] = []
    for line in inspect.getsource(cls).splitlines():
        stripped = line.strip()
        if stripped.startswith("#:"):
            pending.append(stripped[2:].strip())
            continue
        match = re.match(r"^(\w+)\s*:", stripped)
        if match and pending:
            out[match.group(1)] = " ".join(pending)
        if not stripped.startswith("#"):
            pending = []
    return out


def _type_name(hint: Any) -> str:
    text = str(hint).replace("typing.", "")
    return re.sub(r"<class '(\w+)'>", r"\1", text).replace("NoneType", "None")


def _default(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
    else:
        return "required" if f.name != "name" else "the file's name"
    return json.dumps(value, default=str)


def key_rows(cls: type = Scenario, prefix: str = "") -> list[tuple[str, str, str, str]]:
    """(dotted key, type, default, meaning) of every leaf key, in schema order; a section
    (a nested dataclass) is walked, not listed."""
    rows = []
    hints = typing.get_type_hints(cls)
    notes = _comments(cls)
    for f in dataclasses.fields(cls):
        if f.name in _HIDDEN:
            continue
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            rows += key_rows(hint, f"{prefix}{f.name}.")
            continue
        key = f"{prefix}{f.name}"
        rows.append((key, _type_name(hint), _default(f), notes.get(f.name, _NOTES.get(key, ""))))
    return rows


def key_table_markdown() -> str:
    """The guide's table of every scenario key."""
    lines = ["| key | type | default | meaning |", "|---|---|---|---|"]
    for key, kind, default, meaning in key_rows():
        kind, meaning = kind.replace("|", "\\|"), meaning.replace("|", "\\|")
        lines.append(f"| `{key}` | `{kind}` | `{default}` | {meaning} |")
    return "\n".join(lines) + "\n"
