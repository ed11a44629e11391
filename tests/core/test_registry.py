"""Plugin discovery: built-ins through entry points, isolation of broken plugins, duplicates,
and a third-party plugin registered through a real entry point."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import types

import pytest

from tcscframe import hookimpl
from tcscframe.errors import PluginError
from tcscframe.interfaces import PLUGIN_KINDS, UncertaintySet
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.registry import Registry
from tcscframe.testing.synthetic import synthetic_polytope
from support.results import read_result

BUILT_IN_SOURCES = {"statespace", "linearisers", "kundur", "pst", "dstab-lmi", "solvers",
                    "reduction", "simulation", "alternatives"}


def _module(name, **hooks):
    module = types.ModuleType(name)
    for hook_name, function in hooks.items():
        setattr(module, hook_name, hookimpl(function))
    return module


class ToyPolytope(VertexPolytope):
    name = "toy"
    summary = "two synthetic vertices"

    def _load_vertices(self):
        return synthetic_polytope(n_states=3, n_vertices=2)


def test_builtins_come_through_entry_points(registry):
    sources = {entry.source for kind in registry.entries.values() for entry in kind.values()}
    assert BUILT_IN_SOURCES <= sources
    assert not [b for b in registry.broken if b.source in BUILT_IN_SOURCES], registry.broken
    assert {"polytope", "statespace"} <= set(registry.names("uncertainty set"))


def test_explicit_module_registration():
    registry = Registry.discover([_module("toy_plugin", tcsc_register_uncertainty_sets=lambda:
                                          [ToyPolytope])], autoload=False)
    assert registry.names("uncertainty set") == ["toy"]
    instance = registry.create("uncertainty set", "toy")
    assert len(instance.vertices()) == 2


def test_broken_plugin_is_reported_and_others_load():
    def boom():
        raise RuntimeError("kaput")

    good = _module("good_plugin", tcsc_register_uncertainty_sets=lambda: [ToyPolytope])
    bad = _module("bad_plugin", tcsc_register_reducers=boom)
    registry = Registry.discover([bad, good], autoload=False)
    assert registry.names("uncertainty set") == ["toy"]
    [broken] = registry.broken
    assert broken.source == "bad_plugin"
    assert "RuntimeError: kaput" in broken.error and "tcsc_register_reducers" in broken.error


def test_misspelt_hook_is_caught_by_check_pending():
    module = types.ModuleType("american_plugin")
    module.tcsc_register_synthesizers = hookimpl(lambda: [])
    registry = Registry.discover([module], autoload=False)
    [broken] = registry.broken
    assert broken.source == "american_plugin"
    assert "tcsc_register_synthesizers" in broken.error


def test_registering_a_non_plugin_object_is_reported():
    registry = Registry.discover([_module("wrong_plugin", tcsc_register_reducers=lambda:
                                          [ToyPolytope])], autoload=False)
    [broken] = registry.broken
    assert "not a subclass of Reducer" in broken.error


def test_abstract_class_is_reported():
    class Half(UncertaintySet):
        name = "half"

    registry = Registry.discover([_module("half_plugin", tcsc_register_uncertainty_sets=lambda:
                                          [Half])], autoload=False)
    assert "abstract methods" in registry.broken[0].error


def test_duplicate_names_name_both_sources_and_refuse_only_that_name():
    """What was seen 7: one duplicate plugin name disabled every command."""
    class Other(ToyPolytope):
        pass

    class Fine(ToyPolytope):
        name = "fine"

    first = _module("first_plugin", tcsc_register_uncertainty_sets=lambda: [ToyPolytope])
    second = _module("second_plugin", tcsc_register_uncertainty_sets=lambda: [Other, Fine])
    registry = Registry.discover([first, second], autoload=False)
    [conflict] = registry.conflicts.values()
    assert "duplicate uncertainty set name 'toy'" in conflict.message
    assert "first_plugin" in conflict.message and "second_plugin" in conflict.message
    with pytest.raises(PluginError, match="duplicate uncertainty set name 'toy'"):
        registry.get("uncertainty set", "toy")
    assert registry.names("uncertainty set") == ["fine"]
    assert len(registry.create("uncertainty set", "fine").vertices()) == 2


def _with_path(site):
    """The environment with ``site`` first on the import path (the rest kept)."""
    return {**os.environ,
            "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}


@pytest.mark.parametrize("statement", ["import sys; sys.exit(3)", "raise SystemExit",
                                       "raise KeyboardInterrupt"])
def test_plugin_exiting_at_import_is_broken_not_fatal(tmp_path, statement):
    """What was seen 7: a plugin calling sys.exit() at import ended every command."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "tcsc_exits.py").write_text(statement + "\n")
    info = site / "tcsc_exits-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tcsc-exits\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tcscframe]\nexits = tcsc_exits\n")
    env = _with_path(site)
    listing = _cli(["plugins"], env, tmp_path)
    assert listing.returncode == 2, listing.stderr  # listed, and the command says it is broken
    assert "exits (tcsc-exits)" in listing.stdout and "statespace" in listing.stdout
    assert ("SystemExit" if "Exit" in statement or "exit" in statement
            else "KeyboardInterrupt") in listing.stdout


@pytest.mark.parametrize("body", ["time.sleep(60)",
                                  # a plugin that swallows the KeyboardInterrupt, or
                                  # turns it into another error
                                  "try:\n    time.sleep(60)\nexcept KeyboardInterrupt:\n"
                                  "    pass",
                                  "try:\n    time.sleep(60)\nexcept BaseException:\n"
                                  "    raise ImportError('no')"])
def test_a_real_ctrl_c_while_the_plugins_load_is_not_lost(tmp_path, body):
    """A real SIGINT while a plugin imports ends the command (exit 130, one line), even when
    the plugin's code catches the KeyboardInterrupt; a plugin that raises KeyboardInterrupt
    itself is broken (``test_plugin_exiting_at_import_is_broken_not_fatal``)."""
    import signal
    import time

    site = tmp_path / "site"
    site.mkdir()
    mark = tmp_path / "importing"
    (site / "tcsc_slow.py").write_text(
        f"import pathlib, time\npathlib.Path({str(mark)!r}).write_text('x')\n{body}\n")
    info = site / "tcsc_slow-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tcsc-slow\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tcscframe]\nslow = tcsc_slow\n")
    env = {**_with_path(site), "TCSCFRAME_PLUGIN_IMPORT_TIMEOUT": "0"}
    process = subprocess.Popen([sys.executable, "-m", "tcscframe", "plugins"], env=env,
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    try:
        deadline = time.monotonic() + 60
        while not mark.exists() and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.05)
        assert mark.exists(), process.communicate(timeout=30)
        time.sleep(0.2)  # inside the plugin's sleep
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 130, err
    assert err.strip().splitlines()[-1] == "tcscframe: interrupted" and "Traceback" not in err
    assert "slow (tcsc-slow)" not in out  # not listed as a broken plugin: the command stopped


@pytest.mark.slow
def test_a_slow_plugin_import_is_bounded_and_named(tmp_path):
    """What was seen: a plugin whose import sleeps 60 s made ``tcscframe plugins`` and the
    ``validate`` of a case that does not use it take 63 s, silently. Now the wait is bounded
    (here 4 s), the slow plugin is named while it is awaited, and it is listed as broken."""
    import time

    site = tmp_path / "site"
    site.mkdir()
    (site / "tcsc_sleepy.py").write_text("import time\ntime.sleep(60)\n")
    info = site / "tcsc_sleepy-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tcsc-sleepy\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tcscframe]\nsleepy = tcsc_sleepy\n")
    env = {**_with_path(site), "TCSCFRAME_PLUGIN_IMPORT_TIMEOUT": "4"}
    case = tmp_path / "case.yaml"
    case.write_text("name: c\nuncertainty: {name: polytope}\n")
    started = time.perf_counter()
    listing = _cli(["plugins"], env, tmp_path)
    assert time.perf_counter() - started < 40  # start-up and the built-ins under load, + 4 s
    assert "sleepy (tcsc-sleepy)" in listing.stdout and "within 4 s" in listing.stdout
    assert "statespace" in listing.stdout
    started = time.perf_counter()
    validated = _cli(["validate", str(case)], env, tmp_path)
    assert time.perf_counter() - started < 40
    assert validated.returncode == 0 and "case.yaml: ok" in validated.stdout
    assert "plugin 'sleepy' did not import within 4 s" in validated.stderr


def test_cli_with_a_name_conflict_refuses_only_experiments_using_it(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "tcsc_clash.py").write_text(textwrap.dedent("""
        from tcscframe import hookimpl
        from tcscframe_statespace.plugin import LinearisedPolytope

        class Clash(LinearisedPolytope):
            pass

        @hookimpl
        def tcsc_register_uncertainty_sets():
            return [Clash]
        """))
    info = site / "tcsc_clash-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tcsc-clash\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tcscframe]\nclash = tcsc_clash\n")
    env = _with_path(site)
    listing = _cli(["plugins"], env, tmp_path)
    assert listing.returncode == 2, listing.stderr  # a conflict is an installation to repair
    assert "duplicate uncertainty set name 'polytope'" in listing.stdout
    uses = tmp_path / "uses.yaml"
    uses.write_text("name: uses\nuncertainty: {name: polytope}\n")
    other = tmp_path / "other.yaml"
    other.write_text("name: other\nuncertainty: {name: statespace, parameters: {files: "
                     "[absent.npz]}}\n")
    refused = _cli(["validate", str(uses)], env, tmp_path)
    assert refused.returncode == 2
    [line] = refused.stderr.strip().splitlines()
    assert line.startswith(f"{uses}:2: uncertainty.name: duplicate uncertainty set name "
                           f"'polytope'")
    assert "Traceback" not in refused.stderr
    checked = _cli(["validate", str(other)], env, tmp_path)  # gets as far as the file check
    assert checked.returncode == 2 and "absent.npz" in checked.stderr


def test_unknown_name_lists_available(registry):
    with pytest.raises(PluginError, match="installed: polytope, statespace"):
        registry.get("uncertainty set", "nope")


def test_every_kind_has_a_hook():
    from tcscframe.hookspecs import HOOK_KINDS

    assert set(HOOK_KINDS.values()) == set(PLUGIN_KINDS)


PLUGIN_SOURCE = '''
import numpy as np
from tcscframe import hookimpl, LinearModel
from tcscframe.lti.polytope import VertexPolytope


class ThirdPartyPolytope(VertexPolytope):
    """Two first-order vertices, shipped by a third-party distribution."""
    name = "third-party-pair"
    summary = "from an external distribution"

    def _load_vertices(self):
        return [LinearModel([[-1.0]], [[1.0]], [[1.0]], name="a"),
                LinearModel([[-2.0]], [[1.0]], [[1.0]], name="b")]


@hookimpl
def tcsc_register_uncertainty_sets():
    return [ThirdPartyPolytope]
'''


@pytest.fixture
def external_distribution(tmp_path):
    """A real installed distribution (dist-info with entry_points.txt) on a temporary path."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "tcsc_thirdparty.py").write_text(PLUGIN_SOURCE)
    info = site / "tcsc_thirdparty-1.2.3.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tcsc-thirdparty\n"
                                   "Version: 1.2.3\n")
    (info / "entry_points.txt").write_text("[tcscframe]\nthirdparty = tcsc_thirdparty\n")
    (info / "RECORD").write_text("")
    broken = site / "tcsc_broken-0.1.dist-info"
    broken.mkdir()
    (broken / "METADATA").write_text("Metadata-Version: 2.1\nName: tcsc-broken\nVersion: 0.1\n")
    (broken / "entry_points.txt").write_text("[tcscframe]\nbrokenone = tcsc_does_not_exist\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(site), env.get("PYTHONPATH", "")])
    return env


def _cli(args, env, cwd):
    return subprocess.run([sys.executable, "-m", "tcscframe", *args], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def test_external_plugin_through_real_entry_point(external_distribution, tmp_path):
    listing = _cli(["plugins"], external_distribution, tmp_path)
    assert listing.returncode == 2, listing.stderr  # the broken distribution fails the listing
    row = [line for line in listing.stdout.splitlines() if "third-party-pair" in line]
    assert row and "tcsc-thirdparty" in row[0] and "1.2.3" in row[0]
    # the broken distribution is reported by name, and the built-ins still load
    assert "brokenone (tcsc-broken)" in listing.stdout
    assert "ModuleNotFoundError" in listing.stdout
    assert "statespace" in listing.stdout

    experiment = tmp_path / "external.yaml"
    experiment.write_text(textwrap.dedent("""
        name: external
        uncertainty: {name: third-party-pair}
        """))
    checked = _cli(["validate", str(experiment)], external_distribution, tmp_path)
    assert checked.returncode == 0, checked.stderr
    ran = _cli(["run", str(experiment), "--out", str(tmp_path / "out")],
               external_distribution, tmp_path)
    assert ran.returncode == 0, ran.stderr
    import json

    result = read_result(tmp_path / "out")
    assert result["uncertainty"]["vertices"] == ["a", "b"]
    plugins = {p["name"]: p for p in result["software"]["plugins"]}
    assert plugins["third-party-pair"]["distribution"] == "tcsc-thirdparty"
    assert plugins["third-party-pair"]["version"] == "1.2.3"
