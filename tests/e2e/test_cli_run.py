"""``tcscframe run`` and ``tcscframe plugins`` from the command line."""

from __future__ import annotations

import json

from tcscframe.cli import main
from tcscframe.modelio import write_model
from tcscframe.testing.synthetic import synthetic_polytope
from support.results import read_result


def test_run_writes_result_atomically(write_yaml, tmp_path, capsys):
    for model in synthetic_polytope(n_states=4, n_vertices=2, seed=1):
        write_model(model, tmp_path / f"{model.name}.npz")
    path = write_yaml("""
        name: files-only
        uncertainty:
          name: statespace
          parameters: {files: [vertex-1.npz, vertex-2.npz]}
        """)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    result = read_result(out)
    assert result["status"] == "ok"
    assert result["uncertainty"]["vertices"] == ["vertex-1", "vertex-2"]
    assert (out / "report.md").exists() and (out / "report.html").exists()
    assert "result.json" in result["files"]
    assert "[" in capsys.readouterr().err  # progress lines on stderr


def test_failed_run_leaves_no_half_written_result(write_yaml, tmp_path, capsys):
    path = write_yaml("""
        name: missing-file
        uncertainty:
          name: statespace
          parameters: {files: [does-not-exist.npz]}
        """)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 2
    assert "does-not-exist.npz" in capsys.readouterr().err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["experiment.yaml"]


def test_plugins_lists_builtins(capsys):
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "uncertainty set" in out and "statespace" in out and "tcscframe" in out


def test_version_and_loudness_options(write_yaml, tmp_path, capsys):
    """``--version`` prints the package version; progress lines are INFO records of the
    ``tcscframe`` logger: shown by default, hidden by ``-q``."""
    import logging

    import pytest

    from tcscframe import __version__

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"tcscframe {__version__}"
    for model in synthetic_polytope(n_states=3, n_vertices=2, seed=1):
        write_model(model, tmp_path / f"{model.name}.npz")
    path = write_yaml("""
        name: quiet
        uncertainty:
          name: statespace
          parameters: {files: [vertex-1.npz, vertex-2.npz]}
        outputs: {figures: false, report: false}
        """)
    assert main(["-q", "run", str(path), "--out", str(tmp_path / "q")]) == 0
    assert capsys.readouterr().err == ""
    records = []
    handler = logging.Handler()
    handler.emit = records.append
    logging.getLogger("tcscframe").addHandler(handler)
    try:
        assert main(["run", str(path), "--out", str(tmp_path / "q")]) == 0
    finally:
        logging.getLogger("tcscframe").removeHandler(handler)
    err = capsys.readouterr().err
    assert records and all(r.name == "tcscframe" and r.levelno == logging.INFO for r in records)
    assert [r.getMessage() for r in records] == err.splitlines()
    assert logging.getLogger("tcscframe").handlers == []  # main() leaves logging as it was
    assert main(["-v", "run", str(path), "--out", str(tmp_path / "q")]) == 0
    verbose = capsys.readouterr().err
    assert "writing into the staging folder" in verbose  # a DEBUG record
    assert len(verbose.splitlines()) > len(err.splitlines())


def test_plugins_exits_non_zero_with_a_broken_plugin(monkeypatch, capsys):
    """A broken plugin is listed and the command fails (exit 2), so a script or CI notices."""
    import types as pytypes

    from tcscframe import hookimpl
    from tcscframe import registry as registry_module
    from tcscframe.registry import Registry

    def boom():
        raise RuntimeError("kaput")

    bad = pytypes.ModuleType("bad_plugin")
    bad.tcsc_register_reducers = hookimpl(boom)
    broken = Registry.discover([bad])
    assert broken.broken
    monkeypatch.setattr(registry_module, "get_registry", lambda: broken)
    assert main(["plugins"]) == 2
    assert "BROKEN PLUGINS" in capsys.readouterr().out
    monkeypatch.undo()
    assert main(["plugins"]) == 0


def test_a_plant_error_names_the_operating_point(write_yaml, tmp_path, capsys):
    """A power flow that fails at one operating point of several says which one."""
    path = write_yaml("""
        name: overload
        plant: {name: kundur-two-area}
        lineariser: {name: analytic}
        operating_points:
          - {name: base}
          - name: tenfold
            parameters: {loads: {L7: {p: 10.0, q: 10.0}, L9: {p: 10.0, q: 10.0}}}
        uncertainty: {name: polytope}
        outputs: {figures: false, report: false}
        """)
    status = main(["run", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status != 0 and "Traceback" not in "\n".join(err)
    assert "operating point 'tenfold'" in err[-1], err
