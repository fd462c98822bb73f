"""Rewrite the table of every scenario key in docs/guide/scenarios.md from the schema
(between ``<!-- keys:start -->`` and ``<!-- keys:end -->``; tests/test_docs.py checks it).

    python tools/keys_table.py          # rewrite it
    python tools/keys_table.py --check  # exit 1 if it is out of date
"""

from __future__ import annotations

import sys
from pathlib import Path

from gameplan_sumo.config.keys_doc import key_table_markdown

GUIDE = Path(__file__).resolve().parent.parent / "docs" / "guide" / "scenarios.md"
START, END = "<!-- keys:start -->\n", "<!-- keys:end -->"


def main() -> int:
    text = GUIDE.read_text(encoding="utf-8")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    new = head + START + key_table_markdown() + END + tail
    if "--check" in sys.argv:
        return 0 if new == text else 1
    GUIDE.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
