"""``docs/api.md`` runs: every ``python`` block of the page, in order, in one namespace (from
the repository root, where the page's relative paths point)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from support.results import read_result

REPO = Path(__file__).resolve().parents[2]


def _blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), flags=re.S)


@pytest.mark.slow
def test_api_page_examples_run(monkeypatch):
    """The page's two examples run, and what they print or claim is checked here by a second
    computation: the reduced controller's damping on the two vertices from closed loops built
    by the textbook formula with numpy, the reduction within its a-priori bound on a frequency
    grid, the simulation to its end, and the experiment's record against its result.json."""
    import json

    import numpy as np

    from support.independent import frequency_response, loop_min_damping

    blocks = _blocks(REPO / "docs" / "api.md")
    assert len(blocks) == 2
    monkeypatch.chdir(REPO)
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, "docs/api.md", "exec"), namespace)  # noqa: S102 - our own docs
    models, reduced, checked = namespace["models"], namespace["reduced"], namespace["checked"]
    vertex = loop_min_damping(models, reduced.controller)
    assert min(p.min_damping_ratio for p in checked.points if p.kind == "vertex") == \
        pytest.approx(vertex, rel=1e-9)
    assert checked.min_damping_ratio <= vertex + 1e-12
    assert checked.meets_specification == (checked.min_damping_ratio >= 0.05
                                           and checked.certificate.feasible)
    omega = np.logspace(-2, 3, 300)
    error = np.abs(frequency_response(namespace["design"].controller, omega)
                   - frequency_response(reduced.controller, omega)).max()
    assert error <= reduced.error_bound * (1 + 1e-6)
    response = namespace["response"]
    assert response.t[-1] == pytest.approx(3.0)
    record, out = namespace["record"], namespace["out"]
    assert read_result(out)["operating_points"].keys() == \
        record.operating_points.keys() == {"base", "case-2", "case-3", "case-4", "case-5"}


def test_import_has_no_side_effect_on_the_environment():
    """Importing the package, its API and the runner changes no environment variable (BLAS
    threads are limited only while a run executes, with threadpoolctl)."""
    code = ("import os; before = dict(os.environ); import tcscframe, tcscframe.api, "
            "tcscframe.pipeline, tcscframe.analysis, tcscframe.testing; "
            "assert dict(os.environ) == before, set(os.environ.items()) ^ set(before.items())")
    env = {k: v for k, v in __import__("os").environ.items() if k != "OPENBLAS_NUM_THREADS"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env)
