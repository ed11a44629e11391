"""The worked third-party plugin of ``docs/plugins.md``, exactly as printed there: copied into a
temporary distribution with an entry point (a dist-info on ``PYTHONPATH``, as ``pip install``
leaves it), then run through the CLI in a fresh process: listed, an open-loop case, a design
case, and ``pytest --pyargs tcscframe.testing`` on its two plugins."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from support.results import read_result

REPO = Path(__file__).resolve().parents[2]
PAGE = REPO / "docs" / "plugins.md"


def _files_of_the_page() -> dict[str, str]:
    """``{path: source}`` for every code block of the page that starts with ``# <path>``."""
    files = {}
    for block in re.findall(r"```python\n(.*?)```", PAGE.read_text(encoding="utf-8"), re.S):
        first = block.splitlines()[0]
        if first.startswith("# tcsc_example/"):
            files[first[2:].strip()] = block
    return files


def _yaml_of_the_page(name: str) -> str:
    for block in re.findall(r"```yaml\n(.*?)```", PAGE.read_text(encoding="utf-8"), re.S):
        if block.startswith(f"name: {name}\n"):
            return block
    raise AssertionError(f"no YAML block 'name: {name}' in {PAGE}")


@pytest.fixture(scope="module")
def example_distribution(tmp_path_factory):
    site = tmp_path_factory.mktemp("site")
    files = _files_of_the_page()
    assert set(files) == {"tcsc_example/plant.py", "tcsc_example/synthesiser.py",
                          "tcsc_example/plugin.py"}
    (site / "tcsc_example").mkdir()
    (site / "tcsc_example" / "__init__.py").write_text("")
    for path, source in files.items():
        (site / path).write_text(source)
    info = site / "tcsc_example-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tcsc-example\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tcscframe]\nexample = tcsc_example.plugin\n")
    (info / "RECORD").write_text("")
    env = {k: v for k, v in os.environ.items() if k != "TCSCFRAME_DISABLE_PLUGIN_AUTOLOAD"}
    env["PYTHONPATH"] = os.pathsep.join([str(site), env.get("PYTHONPATH", "")])
    return env


def _run(args, env, cwd, timeout=600):
    return subprocess.run([sys.executable, *args], env=env, cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.slow
def test_worked_plugin_runs_open_loop_and_design(example_distribution, tmp_path):
    env = example_distribution
    listing = _run(["-m", "tcscframe", "plugins"], env, tmp_path)
    assert listing.returncode == 0, listing.stderr
    for name in ("example-smib", "example-washout-gain"):
        row = [line for line in listing.stdout.splitlines() if name in line]
        assert row and "tcsc-example" in row[0], listing.stdout

    design = tmp_path / "design.yaml"
    design.write_text(_yaml_of_the_page("smib-design"))
    ran = _run(["-m", "tcscframe", "run", str(design), "--out", str(tmp_path / "design")],
               env, tmp_path)
    assert ran.returncode == 0, ran.stderr
    result = read_result(tmp_path / "design")
    assert result["design"]["status"] == "feasible"
    full = result["verification"]["controllers"]["full"]
    assert full["certified"] is True and full["meets_specification"] is True
    assert full["min_damping_ratio"] >= 0.1
    # the plant's own report column and its classified swing mode
    assert result["operating_points"]["heavy"]["summary"] == {"electrical power (MW)":
                                                             pytest.approx(90.0)}
    [mode] = result["operating_points"]["light"]["open_loop"]["modes"]
    assert mode["kind"] == "local-generator" and 1.0 < mode["frequency_hz"] < 2.5
    assert "electrical power (MW)" in (tmp_path / "design" / "report.md").read_text()

    open_loop = tmp_path / "open.yaml"
    open_loop.write_text(textwrap.dedent("""
        name: smib-open-loop
        plant: {name: example-smib}
        lineariser: {name: central-difference}
        operating_points: [{name: base}]
        uncertainty: {name: polytope}
        """))
    ran = _run(["-m", "tcscframe", "run", str(open_loop), "--out", str(tmp_path / "open")],
               env, tmp_path)
    assert ran.returncode == 0, ran.stderr
    result = read_result(tmp_path / "open")
    # the analytic swing mode: s^2 + (D / 2H) s + omega_s K / 2H, K = E V cos(delta) / X
    H, D, X, E, pm = 3.5, 2.0, 0.5, 1.1, 0.8
    K = E * (1 - (pm * X / E) ** 2) ** 0.5 / X
    omega_n = (2 * 3.141592653589793 * 60 * K / (2 * H)) ** 0.5
    [mode] = result["operating_points"]["base"]["open_loop"]["modes"]
    assert mode["damping_ratio"] == pytest.approx(D / (2 * H) / (2 * omega_n), rel=1e-4)


@pytest.mark.slow
def test_shipped_conformance_suite_runs_on_the_worked_plugin(example_distribution, tmp_path):
    ran = _run(["-m", "pytest", "-q", "-p", "no:cacheprovider", "--pyargs",
                "tcscframe.testing", "-k", "example"], example_distribution, tmp_path)
    assert ran.returncode == 0, ran.stdout + ran.stderr
    summary = ran.stdout.strip().splitlines()[-1]
    # 5 plant checks (candidate_signals included) + 4 synthesiser checks; the declared known
    # failure is an expected failure with the plugin's reason
    assert re.search(r"\b8 passed\b", summary) and re.search(r"\b1 xfailed\b", summary), summary
    verbose = _run(["-m", "pytest", "-q", "-rx", "-p", "no:cacheprovider", "--pyargs",
                    "tcscframe.testing", "-k", "example-washout-gain-designs"],
                   example_distribution, tmp_path)
    assert "needs a speed-like measurement" in verbose.stdout, verbose.stdout
