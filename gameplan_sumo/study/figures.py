"""How every figure of a report or comparison is written: PNG at 200 dpi and SVG beside it,
with its full caption under the plot (wrapped, never cut)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..run.files import write_atomic

#: Figures: raster for pages, vector for print.
DPI = 200


def save_figure(fig: Any, path: Path, caption: str) -> list[Path]:
    """Write ``path`` (PNG, DPI) and its SVG beside, the full caption under the plot
    (wrapped, never cut); returns both paths."""
    import textwrap

    width = fig.get_figwidth()
    text = "\n".join(textwrap.wrap(caption, width=int(width * 15)))
    lines = text.count("\n") + 1
    fig.text(0.01, 0.01, text, fontsize=7, ha="left", va="bottom")
    fig.tight_layout(rect=(0, min(0.5, 0.03 + 0.11 * lines / fig.get_figheight()), 1, 1))
    png = write_atomic(path.with_suffix(".png"), lambda p: fig.savefig(p, dpi=DPI, format="png"))
    svg = write_atomic(path.with_suffix(".svg"), lambda p: fig.savefig(p, format="svg"))
    return [png, svg]
