"""Numbers quoted by the documentation, read from the pages themselves so that a test checking a
case's result against them fails when either goes stale."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def markdown_table(page: str, header_start: str) -> list[list[str]]:
    """The body rows (cells stripped) of the first table in ``docs/<page>`` whose header row
    starts with ``| <header_start>``."""
    lines = (REPO / "docs" / page).read_text(encoding="utf-8").splitlines()
    for index, line in enumerate(lines):
        if line.startswith(f"| {header_start}"):
            rows = []
            for row in lines[index + 2:]:
                if not row.startswith("|"):
                    break
                rows.append([cell.strip() for cell in row.strip().strip("|").split("|")])
            return rows
    raise LookupError(f"docs/{page}: no table whose header starts with {header_start!r}")


def percent(cell: str) -> float:
    """The first number of a cell in per cent as a fraction: ``'2.92'``, ``'**−0.24**
    (unstable)'`` and ``'73.7 %'`` give 0.0292, -0.0024 and 0.737."""
    return float(re.search(r"-?\d+(?:\.\d+)?", cell.replace("−", "-")).group()) / 100
