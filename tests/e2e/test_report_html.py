"""``report.html`` as a person sees it: rendered by headless Chromium (Debian's ``chromium``),
then checked in the page: nothing runs off the page (long formulas wrap, wide tables scroll in
their own box), no Markdown markup leaks into the text, no table is a header alone, no damping
reads "-0", every figure loads. Skipped, with the reason, where Chromium is not installed."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from tcscframe.cli import main
from tcscframe.modelio import write_model
from tcscframe.testing.synthetic import synthetic_polytope

CHECK = Path(__file__).resolve().parents[1] / "support" / "report_page_check.html"
CHROMIUM = next((shutil.which(name) for name in ("chromium", "chromium-browser")
                 if shutil.which(name)), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium is not installed "
                                "(Debian package 'chromium'; .ci/run installs it)")


def rendered_checks(page: Path, width: int) -> dict:
    """The checks of ``tests/support/report_page_check.html`` run in Chromium on ``page`` at
    a window ``width`` pixels wide, after the page (and its images) loaded."""
    checked = page.with_name(page.stem + "-checked.html")
    checked.write_text(page.read_text(encoding="utf-8").replace(
        "</body>", CHECK.read_text(encoding="utf-8") + "</body>"), encoding="utf-8")
    done = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-extensions",
         f"--window-size={width},1200", "--virtual-time-budget=10000", "--dump-dom",
         checked.as_uri()], capture_output=True, text=True, timeout=120)
    found = re.search(r'<pre id="tcscframe-check">(.*?)</pre>', done.stdout, flags=re.S)
    assert found, (done.returncode, done.stderr[-2000:])
    return json.loads(found.group(1).replace("&amp;", "&").replace("&lt;", "<")
                      .replace("&gt;", ">").replace("&quot;", '"'))


def _problems(checks: dict) -> dict:
    return {key: checks[key] for key in ("overflowing", "backticks", "headerOnly",
                                         "negativeZero", "brokenImages") if checks[key]}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The report of a user's own models (no plant): open-loop analysis of the vertices,
    design, reduction, verification, every figure; its order-6 transfer function is a line of
    some 200 characters."""
    folder = tmp_path_factory.mktemp("own-models")
    files = [write_model(m, folder / f"{m.name}.npz").name
             for m in synthetic_polytope(n_states=6, n_vertices=3, seed=2)]
    experiment = folder / "own.yaml"
    experiment.write_text(f"""name: own-models
uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
synthesis: {{name: dstab-lmi, specification: {{min_damping_ratio: 0.1}}}}
reduction: {{name: balanced-truncation, order: 3}}
validation: {{interior_samples: 10}}
""", encoding="utf-8")
    assert main(["-q", "run", str(experiment), "--out", str(folder / "out")]) == 0
    return folder / "out"


@pytest.mark.slow
@pytest.mark.parametrize("width", [1280, 700])
def test_the_rendered_report_reads_cleanly(report, width):
    checks = rendered_checks(report / "report.html", width)
    assert checks["width"] == width
    assert not _problems(checks), _problems(checks)
    assert checks["scrollWidth"] <= width  # the page never scrolls sideways
    assert checks["images"] >= 4 and checks["code"] >= 3  # `names` became <code>


@pytest.mark.slow
def test_the_page_checks_catch_what_they_look_for(tmp_path):
    """The checks fail on a page with each defect (a check that cannot fail holds nothing)."""
    page = tmp_path / "bad.html"
    page.write_text("<!DOCTYPE html><html><head><meta charset='utf-8'></head><body>"
                    "<p>Synthesiser `dstab-lmi`, status **feasible**</p>"
                    "<pre>F(s) = " + "(0.1234 s + 1) " * 80 + "</pre>"
                    "<table><tr><th>only a header</th></tr></table>"
                    "<table><tr><th>d</th></tr><tr><td>-0</td></tr></table>"
                    "<img src='missing.png'></body></html>", encoding="utf-8")
    problems = _problems(rendered_checks(page, 700))
    assert set(problems) == {"overflowing", "backticks", "headerOnly", "negativeZero",
                             "brokenImages"}, problems
