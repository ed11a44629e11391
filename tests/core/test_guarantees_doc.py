"""Every test that docs/guarantees.md names exists (a promise whose test was renamed away would
otherwise be held by nothing)."""

from __future__ import annotations

import ast
import re

from conftest import REPO


def _tests_in(path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {node.name for node in tree.body
            if isinstance(node, ast.FunctionDef) and node.name.startswith("test_")}


def test_every_test_named_by_the_guarantees_exists():
    text = (REPO / "docs" / "guarantees.md").read_text(encoding="utf-8")
    named, current = [], None
    # `file.py::name` sets the file; a bare `::name` refers to the last file named before it
    for file, name in re.findall(r"`(?:(test_\w+\.py))?::(test_\w+)`", text):
        current = file or current
        assert current is not None, name
        named.append((current, name))
    assert len(named) > 30
    def tests_named(file):  # the test folders are split by kind (core, plugins, e2e...)
        return set().union(*(_tests_in(path) for path in (REPO / "tests").rglob(file)))

    missing = [(file, name) for file, name in named if name not in tests_named(file)]
    assert not missing


def test_every_guarantee_is_tied_to_a_test():
    """Each row of a promise table in docs/guarantees.md names at least one test."""
    text = (REPO / "docs" / "guarantees.md").read_text(encoding="utf-8")
    rows = [line for line in text.splitlines() if line.startswith("| ")
            and not line.startswith(("| promise", "| code", "| moment"))]
    assert len(rows) > 30
    untied = [row[:70] for row in rows if not re.search(r"`(?:test_\w+\.py)?::test_\w+`", row)]
    assert not untied
