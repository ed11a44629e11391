"""tools/compare_results.py: the files a run writes are compared as a set."""

from __future__ import annotations

import importlib.util
from pathlib import Path

TOOL = Path(__file__).resolve().parents[2] / "tools" / "compare_results.py"


def _tool():
    spec = importlib.util.spec_from_file_location("compare_results", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_new_files_are_new_fields_and_a_missing_file_is_a_difference():
    compare = _tool().compare
    old = {"files": ["a.npz", "result.json"], "x": [1, 2]}
    found = list(compare(old, {"files": ["a-new.json", "a.npz", "result.json"], "x": [1, 2]}))
    assert [kind for kind, _, _ in found] == ["new"]
    found = list(compare(old, {"files": ["result.json"], "x": [1, 2]}))
    assert [(kind, path) for kind, path, _ in found] == [("missing", ".files['a.npz']")]
    # other lists stay ordered
    assert [kind for kind, _, _ in compare(old, {"files": old["files"], "x": [2, 1]})] == \
        ["changed", "changed"]
