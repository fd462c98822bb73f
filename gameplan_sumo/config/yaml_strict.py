"""Strict YAML for scenario and sweep files: a repeated key is an error (PyYAML keeps the
last one silently), and numbers in exponent form (``1e3``, ``2E-2``) are numbers (YAML 1.1
reads them as strings without a dot).
"""

from __future__ import annotations

import copy
import functools
import re
from typing import Any

import yaml

from ..model.errors import ScenarioError


class StrictLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate mapping keys."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                repeated = key in seen
            except TypeError:  # an unhashable key: let PyYAML report it
                continue
            if not repeated:
                seen[key] = key_node.start_mark.line + 1
            else:
                first = seen[key]
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"{key}: key given twice (first on line {first})",
                    key_node.start_mark,
                )
        return super().construct_mapping(node, deep=deep)


#: 1e3, -2.5E-4, +1e+9 as floats (YAML 1.2 reads them so; YAML 1.1 only with a dot).
_EXPONENT = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")
StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT, list("-+0123456789"))


def load_yaml(text: str, where: str = "") -> Any:
    """Parse ``text`` strictly; ScenarioError ``{where}not valid YAML (line n): ...`` if bad."""
    try:
        return yaml.load(text, Loader=StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" (line {mark.line + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(f"{where}not valid YAML{at}: {problem}") from None


def load_yaml_value(text: str) -> Any:
    """A ``--set`` value read as YAML (``0.5``, ``null``, ``[C]``, ``1e3``); the text itself
    when it is not valid YAML."""
    return copy.deepcopy(_yaml_value(text))


@functools.lru_cache(maxsize=4096)
def _yaml_value(text: str) -> Any:
    try:
        return yaml.load(text, Loader=StrictLoader) if text.strip() else ""  # noqa: S506
    except yaml.YAMLError:
        return text


def read_text_file(path: Any, what: str) -> str:
    """The UTF-8 text of ``path``; ScenarioError naming the file if unreadable or binary."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read {what} ({exc.strerror})") from None
    if b"\x00" in data[:8192]:
        raise ScenarioError(f"{path}: not a text file (a {what} is YAML text)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{path}: not UTF-8 text (byte {exc.start}); a {what} is YAML text"
        ) from None
