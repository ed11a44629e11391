"""``docs/tutorial.ipynb`` runs: its code cells in order, in one namespace, from the repository
root, as a Jupyter kernel would run them; each cell's last expression is "displayed" the way
Jupyter does (``_repr_html_`` when it has one) and must show something short.

Executed in-process rather than through nbclient: a kernel (ipykernel, jupyter_client, zmq)
would add five dependencies for what ``exec`` does here; the cells check their own numbers
with ``assert``."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
NOTEBOOK = REPO / "docs" / "tutorial.ipynb"


def _displayed(value):
    """What Jupyter shows of a cell's value: its HTML, a figure's PNG, else its repr."""
    from matplotlib.figure import Figure

    if isinstance(value, Figure):
        import io

        buffer = io.BytesIO()
        value.savefig(buffer, format="png")
        return buffer.getvalue()
    html = getattr(value, "_repr_html_", None)
    return html() if html is not None else repr(value)


def test_the_notebook_is_a_valid_nbformat_4_document():
    notebook = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    assert notebook["nbformat"] == 4 and notebook["nbformat_minor"] >= 5
    assert notebook["metadata"]["kernelspec"]["language"] == "python"
    for cell in notebook["cells"]:
        assert cell["cell_type"] in ("markdown", "code") and isinstance(cell["source"], list)
        assert cell["id"] and isinstance(cell["metadata"], dict)
        if cell["cell_type"] == "code":  # shipped without outputs: the test makes them
            assert cell["outputs"] == [] and cell["execution_count"] is None


@pytest.mark.slow
def test_the_tutorial_notebook_executes(monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(REPO)
    cells = [c for c in json.loads(NOTEBOOK.read_text(encoding="utf-8"))["cells"]
             if c["cell_type"] == "code"]
    assert len(cells) >= 6
    namespace: dict = {}
    shown = []
    for k, cell in enumerate(cells):
        tree = ast.parse("".join(cell["source"]), filename=f"tutorial.ipynb cell {k}")
        last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) else None
        exec(compile(tree, f"tutorial.ipynb cell {k}", "exec"), namespace)  # noqa: S102
        if last is not None:
            value = eval(compile(ast.Expression(last.value), f"cell {k}", "eval"), namespace)
            if value is not None:
                shown.append((k, type(value).__name__, _displayed(value)))
    kinds = {name for _, name, _ in shown}
    assert {"LinearModel", "DesignResult", "VerificationResult", "Figure",
            "RunRecord"} <= kinds, kinds
    for k, name, output in shown:
        if isinstance(output, str):  # a summary, not thousands of matrix entries
            assert len(output) < 3000, (k, name, len(output))
        else:
            assert output.startswith(b"\x89PNG"), (k, name)
    assert namespace["checked"].meets_specification
