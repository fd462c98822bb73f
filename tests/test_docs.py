"""The README a newcomer can read (issue 22): at most 25 KB, every link resolving (files and
anchors), its key table naming real keys, and the guide's table of every key the schema's."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from gameplan_sumo.config.keys_doc import key_rows, key_table_markdown

from .conftest import ROOT

README = ROOT / "README.md"
PAGES = [
    README,
    ROOT / "CONTRIBUTING.md",
    *sorted((ROOT / "docs" / "guide").glob("*.md")),
    *[
        ROOT / "docs" / "results" / f"{name}.md"
        for name in (
            "sumo-rules",
            "behaviour-profiles",
            "junction-auctions",
            "city-scale",
            "paper-tables",
        )
    ],
]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def _prose(text: str) -> str:
    """The text outside fenced code blocks."""
    return re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)


def _slug(title: str) -> str:
    """GitHub's anchor of a heading."""
    return re.sub(r"[^\w\- ]", "", title.strip().lower()).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = _prose(page.read_text(encoding="utf-8"))
    return {_slug(m) for m in re.findall(r"^#{1,6} (.+)$", text, flags=re.M)}


def test_the_readme_is_short():
    assert README.stat().st_size <= 25 * 1024


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_resolves(page):
    broken = []
    for target in LINK.findall(_prose(page.read_text(encoding="utf-8"))):
        if re.match(r"^[a-z]+:", target):
            continue  # a web address
        path, _, anchor = target.partition("#")
        where = (page.parent / path).resolve() if path else page
        if not where.exists() or (
            anchor and where.suffix == ".md" and anchor not in _anchors(where)
        ):
            broken.append(target)
    assert not broken, f"{page.name}: {broken}"


def test_the_readme_key_table_names_real_keys():
    text = README.read_text(encoding="utf-8")
    section = text.split("## Scenario keys that matter", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    keys = {k for line in rows for k in re.findall(r"`([\w.]+)`", line.split("|")[1])}
    known = {key for key, *_ in key_rows()}
    assert len(keys) >= 10 and keys <= known, keys - known
    assert "demand.mode" in keys and "routes" in section
    # and the defaults it gives are the schema's
    defaults = {key: default for key, _, default, _ in key_rows()}
    for line in rows:
        cells = [c.strip() for c in line.strip("|").split("|")]
        named = re.findall(r"`([\w.]+)`", cells[0])
        shown = [d.strip().strip("`") for d in cells[-1].split(",")]
        if shown == ["required"]:
            continue
        for key, value in zip(named, shown, strict=True):
            assert _same(value, defaults[key].strip('"')), (key, value, defaults[key])


def _same(shown: str, default: str) -> bool:
    try:
        return float(shown) == float(default)
    except ValueError:
        return shown == default


def test_the_guide_lists_every_key_of_the_schema():
    text = (ROOT / "docs" / "guide" / "scenarios.md").read_text(encoding="utf-8")
    table = text.split("<!-- keys:start -->\n", 1)[1].split("<!-- keys:end -->", 1)[0]
    assert table == key_table_markdown(), "out of date: python tools/keys_table.py rewrites it"
    assert "`demand.mode`" in table and "`routes`" in table


def test_the_smoke_sweep_text_matches_its_file():
    guide = (ROOT / "docs" / "guide" / "sweeps.md").read_text(encoding="utf-8")
    smoke = (ROOT / "scenarios" / "sweeps" / "smoke.yaml").read_text(encoding="utf-8")
    shown = re.search(r"set: \{duration_s: (\d+)", guide)
    assert shown and f"duration_s: {shown.group(1)}" in smoke
