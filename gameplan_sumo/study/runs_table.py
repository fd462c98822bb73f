"""The one writer and reader of a sweep's ``runs.parquet``, and of a run's ``summary.json``.

A sweep axis may mix the value forms a scenario key accepts (``speed_limit: [50km/h,
13.9]``, ``demand.veh_per_hour: [300, {N2C: 100}]``). A parquet column holds one type, so
a parameter column of mixed forms is written as text (the value as given: ``50km/h``,
``13.9``, ``{"N2C": 100}``) beside a typed ``value.<key>`` column: the number in SI units
(m/s for a speed) where the value is one number, empty (NaN) where it is not (a mapping).
A column of one form keeps its type. Any other column of mixed Python types is text.

A result file that cannot be read is a :class:`CorruptResult` (one line: the file and why).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pandas as pd

from ..config.units import parse_speed
from ..run.files import write_parquet

#: The prefix of the typed (normalised) twin of a mixed parameter column.
VALUE_PREFIX = "value."


class CorruptResult(RuntimeError):
    """A result file (runs.parquet, summary.json) that exists but cannot be read."""


def missing(value: Any) -> bool:
    """Is a table cell empty (None, or a float NaN as parquet gives it back)?"""
    return value is None or (isinstance(value, float) and math.isnan(value))


def as_text(value: Any) -> str | None:
    """A parameter value as the text a table keeps: strings as given, numbers and mappings
    as JSON (``inf`` as ``.inf``, as YAML writes it); None stays None."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    if isinstance(value, str):
        return value
    if isinstance(value, float) and math.isinf(value):
        return ".inf" if value > 0 else "-.inf"
    return json.dumps(value, sort_keys=True, default=str)


def as_number(key: str, value: Any) -> float:
    """A parameter value as one number in SI units (NaN when it is none: a mapping, a list,
    a name). Speeds with units (``50km/h``) become m/s."""
    if isinstance(value, bool) or value is None:
        return math.nan
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        if "speed" in key:
            try:
                return parse_speed(value)
            except ValueError:
                return math.nan
        try:
            return float(value)
        except ValueError:
            return math.nan
    return math.nan


def _kinds(values: pd.Series) -> set[type]:
    kinds = set()
    for v in values:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            continue
        kinds.add(float if isinstance(v, int) and not isinstance(v, bool) else type(v))
    return kinds


def normalise(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with one type per column (see the module's text), ready for parquet: a
    parameter column of text or mixed forms as text, with its ``value.<key>`` twin where
    some value is one number; any other column of mixed types as text."""
    out = table.drop(columns=[c for c in table.columns if c.startswith(VALUE_PREFIX)])
    for column in list(out.columns):
        if out[column].dtype != object:
            continue
        kinds = _kinds(out[column])
        if (
            kinds <= {float}
            or kinds == {bool}
            or (kinds == {str} and not column.startswith("param."))
        ):
            continue
        raw = list(out[column])
        out[column] = pd.Series([as_text(v) for v in raw], index=out.index, dtype=object)
        if column.startswith("param."):
            name = column.removeprefix("param.")
            twin = [as_number(name, v) for v in raw]
            if not all(math.isnan(v) for v in twin):
                out.insert(out.columns.get_loc(column) + 1, VALUE_PREFIX + name, twin)
    return out


def write_runs(path: Path, table: pd.DataFrame) -> Path:
    """Write a runs table atomically (tmp + rename), every column of one type."""
    return write_parquet(path, normalise(table))


def read_runs(path: Path) -> pd.DataFrame:
    """A runs.parquet; CorruptResult naming the file when it cannot be read."""
    try:
        return pd.read_parquet(path)
    except FileNotFoundError:
        raise
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several types for a bad file
        raise CorruptResult(f"{path}: not a readable parquet table ({_short(exc)})") from None


def read_summary(path: Path) -> dict[str, Any]:
    """A run's summary.json as a mapping; CorruptResult naming the file when it is not one."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise
    except (OSError, ValueError) as exc:
        raise CorruptResult(f"{path}: not a readable summary ({_short(exc)})") from None
    if not isinstance(data, dict):
        raise CorruptResult(f"{path}: not a readable summary (not a JSON object)")
    return data


def _short(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
