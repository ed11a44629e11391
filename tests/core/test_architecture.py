"""The dependency direction of the architecture, as import-linter contracts (pyproject
``[tool.importlinter]``): the core never imports a plugin, plugins never import each other,
algorithms never import the runner, the CLI or the report, and the numerical subpackages are
layered from ``lti | grid`` up to ``cli | api`` (a copy with an import up the layers fails)."""

import shutil
import textwrap
from pathlib import Path

import pytest

importlinter_cli = pytest.importorskip("importlinter.cli")

PYPROJECT = Path(__file__).resolve().parents[2] / "pyproject.toml"


def test_import_contracts_hold():
    if not PYPROJECT.exists():
        pytest.skip("run from a source checkout (pyproject.toml holds the contracts)")
    assert importlinter_cli.lint_imports(config_filename=str(PYPROJECT), no_cache=True,
                                         no_logo=True) == 0


def test_a_plugin_importing_another_plugin_breaks_the_contract(tmp_path, monkeypatch):
    """The checker can fail: a copy of two plugins where one imports the other is reported."""
    root = Path(__file__).resolve().parents[2] / "plugins"
    for name in ("tcscframe_statespace", "tcscframe_linearisers"):
        shutil.copytree(root / name, tmp_path / name)
    (tmp_path / "tcscframe_linearisers" / "leak.py").write_text(
        "from tcscframe_statespace.plugin import StateSpaceFiles\n")
    config = tmp_path / "contracts.toml"
    config.write_text(textwrap.dedent("""
        [tool.importlinter]
        root_packages = ["tcscframe_statespace", "tcscframe_linearisers"]

        [[tool.importlinter.contracts]]
        name = "Plugins never import each other"
        type = "independence"
        modules = ["tcscframe_statespace", "tcscframe_linearisers"]
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in ("tcscframe_statespace", "tcscframe_linearisers"):
        monkeypatch.delitem(__import__("sys").modules, name, raising=False)
    assert importlinter_cli.lint_imports(config_filename=str(config), no_cache=True,
                                         no_logo=True) == 1


def _layers_contract() -> dict:
    import tomllib

    contracts = tomllib.loads(PYPROJECT.read_text())["tool"]["importlinter"]["contracts"]
    return next(c for c in contracts if c["type"] == "layers")


def test_the_layers_name_every_framework_package():
    """The run, the schema and studies are layers (not left out of the contract)."""
    named = {part.strip() for layer in _layers_contract()["layers"] for part in layer.split("|")}
    assert {"cli", "api", "study", "pipeline", "run", "report", "schema", "config"} <= named


@pytest.mark.parametrize("module, leak", [
    ("schema.py", "from tcscframe.study import spec"),          # configuration -> studies
    ("report/content.py", "from tcscframe.run import state"),   # report -> run
    ("run/maps.py", "from tcscframe.pipeline import Pipeline"),  # a stage -> the runner
])
def test_an_import_up_the_layers_breaks_the_contract(tmp_path, module, leak):
    """The checker can fail: a copy of the core where a lower layer imports a higher one (an
    import cycle between layers) is reported."""
    if not PYPROJECT.exists():
        pytest.skip("run from a source checkout (pyproject.toml holds the contracts)")
    import json
    import os
    import subprocess
    import sys

    shutil.copytree(PYPROJECT.parent / "tcscframe", tmp_path / "tcscframe",
                    ignore=shutil.ignore_patterns("__pycache__"))
    with open(tmp_path / "tcscframe" / module, "a", encoding="utf-8") as file:
        file.write(f"\n{leak}  # noqa\n")
    contract = _layers_contract()
    config = tmp_path / "contracts.toml"
    config.write_text(textwrap.dedent(f"""
        [tool.importlinter]
        root_packages = ["tcscframe"]

        [[tool.importlinter.contracts]]
        name = "layers"
        type = "layers"
        containers = ["tcscframe"]
        layers = {json.dumps(contract["layers"])}
        ignore_imports = {json.dumps(contract.get("ignore_imports", []))}
    """))
    # a fresh interpreter, so that the copy (first on the path) is the one analysed
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    code = ("import sys; from importlinter.cli import lint_imports; "
            f"sys.exit(lint_imports(config_filename={str(config)!r}, no_cache=True, "
            "no_logo=True))")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "BROKEN" in done.stdout and leak.split()[1] in done.stdout


@pytest.mark.parametrize("package", ["tcscframe.grid", "tcscframe.lti", "tcscframe.lmi", "tcscframe.analysis",
                                     "tcscframe.reduction", "tcscframe.report",
                                     "tcscframe.testing"])
def test_subpackage_declares_its_public_api(package):
    """Every name in ``__all__`` exists, and every public function or class of the subpackage's
    modules is in it (the API is declared, not whatever happens to be importable)."""
    import importlib
    import inspect
    import pkgutil

    module = importlib.import_module(package)
    declared = set(module.__all__)
    assert declared and all(hasattr(module, name) for name in declared)
    for info in pkgutil.iter_modules(module.__path__):
        if info.name.startswith("test_"):  # the shipped conformance test module
            continue
        child = importlib.import_module(f"{package}.{info.name}")
        public = {name for name, value in vars(child).items()
                  if not name.startswith("_") and (inspect.isfunction(value)
                                                   or inspect.isclass(value))
                  and value.__module__ == child.__name__}
        assert public <= declared, (info.name, public - declared)
