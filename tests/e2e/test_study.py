"""Studies: combinations, the table, failures as rows, time limits, resume, executors.

The combinations are LMI designs on a tiny synthetic polytope (4 states, 2 vertices) read from
files, so that a combination takes a fraction of a second; every number in a row comes from a
real design and verification.
"""

from __future__ import annotations

import json
import time

import pytest
import yaml

from tcscframe.errors import ConfigurationError
from tcscframe.modelio import write_model
from tcscframe.study.spec import load_study
from tcscframe.study.study import run_study
from tcscframe.testing.synthetic import synthetic_polytope

TIMING = {"wall_time_s", "design_time_s", "total_time_s", "folder", "resumed"}


@pytest.fixture()
def workdir(tmp_path):
    for k, model in enumerate(synthetic_polytope(n_states=4, n_vertices=2, seed=3)):
        write_model(model, tmp_path / f"v{k}.npz")
    return tmp_path


BASE = {
    "name": "tiny-base",
    "uncertainty": {"name": "statespace", "parameters": {"files": ["v0.npz", "v1.npz"]}},
    "synthesis": {"name": "dstab-lmi", "specification": {"min_damping_ratio": 0.1},
                  "solver": {"name": "clarabel"}},
    "validation": {"interior_samples": 5, "seed": 1},
    "outputs": {"figures": False, "report": False, "controller_formats": ["npz"]},
}


def write_study(folder, name="study.yaml", **fields):
    document = {"name": "tiny", "base": BASE, **fields}
    path = folder / name
    path.write_text(yaml.safe_dump(document, sort_keys=False), encoding="utf-8")
    return path


def comparable(rows):
    return [{k: v for k, v in row.items() if k not in TIMING} for row in rows]


SWEEPS = [{"label": "spec", "axes": {"synthesis.specification.min_damping_ratio": [0.05, 0.15]}},
          # order 9 > the full controller's 4: the reducer refuses at run time
          {"label": "broken", "combinations": [{"reduction": {"name": "balanced-truncation",
                                                              "order": 9}}]}]


def test_combinations_are_expanded_and_validated(workdir):
    study = load_study(write_study(workdir, sweeps=SWEEPS))
    assert [c.id for c in study.combinations] == ["c000", "c001", "c002"]
    assert [c.values for c in study.combinations][:2] == [
        {"synthesis.specification.min_damping_ratio": 0.05},
        {"synthesis.specification.min_damping_ratio": 0.15}]
    assert study.combinations[0].data["synthesis"]["specification"]["min_damping_ratio"] == 0.05
    # the base's other fields stay
    assert study.combinations[0].data["synthesis"]["solver"] == {"name": "clarabel"}


def test_a_bad_axis_value_is_reported_at_its_study_line(workdir):
    path = write_study(workdir, axes={"synthesis": ["dstab-lmi", "no-such-synthesiser"],
                                      "synthesis.specification.min_damping_ratio": [0.05, 2.0]})
    with pytest.raises(ConfigurationError) as info:
        load_study(path)
    lines = path.read_text().splitlines()
    messages = info.value.format_lines()
    unknown = [m for m in messages if "no-such-synthesiser" in m]
    assert unknown, messages
    number = int(unknown[0].split(":")[1])
    assert "no-such-synthesiser" in lines[number - 1]
    ranged = [m for m in messages if "min_damping_ratio" in m and "less than 1" in m]
    assert ranged and "2.0" in lines[int(ranged[0].split(":")[1]) - 1]


def test_registered_expands_to_installed_plugins(workdir):
    from tcscframe.registry import get_registry

    study = load_study(write_study(workdir, axes={"synthesis.solver": {"registered": True,
                                                                       "exclude": ["scs"]}}))
    registry = get_registry()
    expected = [n for n in registry.names("solver backend")
                if registry.entry("solver backend", n).available and n != "scs"]
    assert [c.values["synthesis.solver"] for c in study.combinations] == expected


def test_failing_combination_is_an_error_row_and_resume_skips_finished(workdir):
    path = write_study(workdir, sweeps=SWEEPS)
    out = workdir / "out"
    rows = run_study(path, out, stream=None)
    assert [r["status"] for r in rows] == ["ok", "ok", "error"]
    assert rows[2]["exit_class"] == "error" and "order" in rows[2]["error"]
    assert (out / "combinations").is_dir() and (out / "study.md").exists()
    ok = rows[0]
    # the row is the record's: a certified design whose checked points meet the spec
    record = json.loads((out / "combinations" / ok["folder"].split("/")[-1] / "result.json"
                         ).read_text())
    assert ok["certified"] is True and ok["zeta_vertices"] >= 0.05
    assert ok["order"] == record["design"]["order"] == 4
    assert ok["peak_gain"] == pytest.approx(
        record["verification"]["controllers"]["full"]["peak_gain"]["value"])
    table = json.loads((out / "study.json").read_text())
    assert [r["id"] for r in table["rows"]] == ["c000", "c001", "c002"]
    assert (out / "study.csv").read_text().count("\n") == 4
    # study.md, the table a person reads, gives damping in % like the reports
    md = (out / "study.md").read_text().splitlines()
    header = next(line for line in md if line.startswith("| id"))
    columns = [c.strip() for c in header.strip("|").split("|")]
    first = next(line for line in md if line.startswith("| c000"))
    cells = dict(zip(columns, (c.strip() for c in first.strip("|").split("|"))))
    assert float(cells["zeta_vertices (%)"]) == pytest.approx(100 * ok["zeta_vertices"], abs=0.006)
    # resume: nothing re-runs (the finished rows come back as they were)
    marker = out / "combinations" / ok["folder"].split("/")[-1] / "result.json"
    before = marker.stat().st_mtime_ns
    again = run_study(path, out, resume=True, stream=None)
    assert all(r.get("resumed") for r in again)
    assert marker.stat().st_mtime_ns == before
    assert comparable(again) == comparable(rows)


def test_resume_reruns_a_changed_combination(workdir):
    out = workdir / "out"
    run_study(write_study(workdir, axes={"synthesis.specification.min_damping_ratio": [0.05]}),
              out, stream=None)
    rows = run_study(write_study(workdir, axes={
        "synthesis.specification.min_damping_ratio": [0.15]}), out, resume=True, stream=None)
    assert not rows[0].get("resumed") and rows[0]["status"] == "ok"


def test_time_limit_stops_a_runaway_combination(workdir):
    # SCS asked for an accuracy it cannot reach and almost unlimited iterations: it would run
    # for hours; the limit stops it while the fast combination finishes in its child process
    runaway = {"name": "scs", "options": {"eps_abs": 1e-15, "eps_rel": 1e-15,
                                          "max_iters": 10 ** 9}}
    # 20 s: the fast combination's child interpreter starts in 3-8 s on a loaded 2-core
    # machine and designs in 3-4 s; with 8 s it was sometimes stopped too
    path = write_study(workdir, max_wall_time=20.0,
                       axes={"synthesis.solver": [{"name": "clarabel"}, runaway]})
    started = time.perf_counter()
    rows = run_study(path, workdir / "out", stream=None)
    assert time.perf_counter() - started < 90
    assert rows[0]["status"] == "ok" and rows[0]["certified"] is True
    assert rows[1]["status"] == "time limit" and rows[1]["exit_class"] == "time limit"
    assert 20.0 <= rows[1]["wall_time_s"] < 35.0
    leftovers = [p.name for p in (workdir / "out" / "combinations").iterdir()
                 if p.name.startswith(".")]
    assert leftovers == []


@pytest.mark.slow
def test_same_table_in_process_process_pool_and_dask(workdir):
    path = write_study(workdir, sweeps=SWEEPS)
    reference = comparable(run_study(path, workdir / "a", stream=None))
    pool = comparable(run_study(path, workdir / "b", executor="process", jobs=2, stream=None))
    dask = comparable(run_study(path, workdir / "c", executor="dask", jobs=2, stream=None))
    assert pool == reference
    assert dask == reference
    meta = json.loads((workdir / "c" / "study.json").read_text())["meta"]
    assert meta["executor"] == "dask" and meta["workers"] == 2


def test_cli_study_prints_the_summary(workdir, capsys):
    from tcscframe.cli import main

    path = write_study(workdir, axes={"synthesis.specification.min_damping_ratio": [0.15]})
    assert main(["study", str(path), "--out", str(workdir / "cli")]) == 0
    out = capsys.readouterr()
    assert "1 combinations, 0 not ok" in out.out
    assert "[1/1] c000" in out.err  # plain progress lines when stderr is not a terminal
    assert (workdir / "cli" / "study-ranking.png").exists()


def test_a_registered_plugin_that_does_not_validate_is_an_error_row(workdir):
    from tcscframe.registry import get_registry

    # every registered reducer at an order without 'order' or 'selection' cannot validate:
    # the user wrote none of these values, so each is a configuration row, not a refusal
    path = write_study(workdir, axes={"reduction": {"registered": True}})
    study = load_study(path)
    names = [n for n in get_registry().names("reducer")
             if get_registry().entry("reducer", n).available]
    assert [c.values["reduction"] for c in study.combinations] == names
    assert all(c.invalid and "exactly one of 'order' or 'selection'" in c.invalid
               for c in study.combinations)
    rows = run_study(path, workdir / "out", stream=None)
    assert {(r["status"], r["exit_class"]) for r in rows} == {("error", "configuration")}



def test_cli_dry_run_lists_and_runs_nothing(workdir, capsys):
    from tcscframe.cli import main

    path = write_study(workdir, sweeps=SWEEPS)
    assert main(["study", str(path), "--dry-run", "--out", str(workdir / "dry")]) == 0
    out = capsys.readouterr().out
    assert "c002  broken" in out and "3 combinations" in out
    assert not (workdir / "dry").exists()
    bad = write_study(workdir, name="bad.yaml", axes={"synthesis.solver": ["no-such-backend"]})
    assert main(["study", str(bad), "--dry-run"]) == 2
    assert f"{bad}:" in capsys.readouterr().err


def test_study_limit_applies_to_every_combination(workdir, capsys):
    """``study --limit NAME=VALUE`` replaces a limit of every combination's ``limits:``: the
    base's 5 LMI unknowns refuse every design (an error row naming the count); raised by the
    flag, every combination is designed. A misspelt limit is named, also by ``--dry-run``."""
    from tcscframe.cli import main

    base = {**BASE, "limits": {"lmi_unknowns": 5}}
    path = write_study(workdir, base=base,
                       axes={"synthesis.specification.min_damping_ratio": [0.05, 0.15]})
    assert main(["study", str(path), "--out", str(workdir / "low")]) == 0
    rows = json.loads((workdir / "low" / "study.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["error", "error"]
    assert all("scalar unknowns" in r["error"] and "--limit lmi_unknowns=" in r["error"]
               for r in rows)
    assert main(["study", str(path), "--out", str(workdir / "raised"), "--limit",
                 "lmi_unknowns=100000"]) == 0
    assert "2 combinations, 0 not ok" in capsys.readouterr().out
    rows = json.loads((workdir / "raised" / "study.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for args in ([], ["--dry-run"]):
        assert main(["study", str(path), "--out", str(workdir / "typo"), "--limit",
                     "lmi_unknown=100000", *args]) == 2
        [line] = [e for e in capsys.readouterr().err.splitlines() if not e.startswith("[")]
        assert "lmi_unknown" in line
    assert not (workdir / "typo").exists()


def _snapshot(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*")
            if p.is_file()}


@pytest.mark.parametrize("setup", ["user-folder", "other-study", "added-file", "regular-file",
                                   "symlink"])
def test_study_out_never_costs_the_user_a_file(workdir, capsys, setup):
    """``--out`` of a study: a folder that is not this study's is refused before anything runs
    (exit 2, one line naming the folder), and nothing in it changes."""
    from tcscframe.cli import main

    path = write_study(workdir, axes={"synthesis.specification.min_damping_ratio": [0.15]})
    out = workdir / "target"
    if setup == "user-folder":  # e.g. --out . or --out cases/: a user's folder
        (out / "combinations").mkdir(parents=True)
        (out / "notes.txt").write_text("mine")
        (out / "combinations" / "c000-0.15").mkdir()
        (out / "combinations" / "c000-0.15" / "thesis.tex").write_text("mine too")
    elif setup == "other-study":
        other = write_study(workdir, name="other.yaml",
                            axes={"synthesis.specification.min_damping_ratio": [0.15]})
        document = yaml.safe_load(other.read_text())
        document["name"] = "another-study"
        other.write_text(yaml.safe_dump(document))
        assert main(["study", str(other), "--out", str(out)]) == 0
    elif setup == "added-file":  # this study's folder, with a file of the user's added
        assert main(["study", str(path), "--out", str(out)]) == 0
        (out / "my-notes.md").write_text("mine")
    elif setup == "regular-file":
        out.write_text("not a folder")
    else:
        (workdir / "elsewhere").mkdir()
        out.symlink_to(workdir / "elsewhere")
    before = _snapshot(out) if out.is_dir() and not out.is_symlink() else None
    capsys.readouterr()
    assert main(["study", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(out) in err[0] and "Traceback" not in err[0]
    if before is not None:
        assert _snapshot(out) == before
    if setup == "added-file":  # once the user's file is moved away, the study re-runs
        (out / "my-notes.md").unlink()
        assert main(["study", str(path), "--out", str(out)]) == 0


def test_a_study_folder_is_marked_and_reruns_into_itself(workdir):
    from tcscframe.study.folder import STUDY_MARKER

    path = write_study(workdir, axes={"synthesis.specification.min_damping_ratio": [0.15]})
    out = workdir / "out"
    out.mkdir()  # an empty folder may be claimed
    first = run_study(path, out, stream=None)
    assert json.loads((out / STUDY_MARKER).read_text())["study"] == "tiny"
    again = run_study(path, out, stream=None)
    assert comparable(again) == comparable(first)


def _one_combination_study(workdir):
    return write_study(workdir, axes={"synthesis.specification.min_damping_ratio": [0.15]})


@pytest.mark.parametrize("where", ["file-in-combination", "folder-in-combination",
                                   "file-in-combinations", "edited-table"])
def test_a_file_added_anywhere_in_a_study_folder_blocks_the_rerun(workdir, capsys, where):
    """A study folder is the user's too: a file the study did not write, at any depth, blocks
    the re-run (exit 2, one line naming it) and nothing in the folder changes."""
    from tcscframe.cli import main

    path = _one_combination_study(workdir)
    out = workdir / "r"
    assert main(["study", str(path), "--out", str(out)]) == 0
    combination = out / "combinations" / "c000-0.15"
    assert (combination / ".tcscframe-manifest.json").is_file()
    if where == "file-in-combination":
        added = combination / "notes.txt"
        added.write_text("notes")
    elif where == "folder-in-combination":
        added = combination / "drafts" / "notes.txt"
        added.parent.mkdir()
        added.write_text("notes")
    elif where == "file-in-combinations":
        added = out / "combinations" / "notes.txt"
        added.write_text("notes")
    else:
        added = out / "study.md"
        added.write_text("my edits")
    before = _snapshot(out)
    capsys.readouterr()
    assert main(["study", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    assert added.name in err[0] or added.parent.name in err[0]
    assert _snapshot(out) == before
    added.unlink()
    if where == "folder-in-combination":
        added.parent.rmdir()
    assert main(["study", str(path), "--out", str(out)]) == 0


def test_an_edited_combination_file_needs_force(workdir, capsys):
    from tcscframe.cli import main

    path = _one_combination_study(workdir)
    out = workdir / "r"
    assert main(["study", str(path), "--out", str(out)]) == 0
    record = out / "combinations" / "c000-0.15" / "result.json"
    record.write_text(record.read_text() + " ")
    assert main(["study", str(path), "--out", str(out)]) == 2
    assert "result.json" in capsys.readouterr().err
    assert main(["study", str(path), "--out", str(out), "--force"]) == 0
    assert json.loads(record.read_text())["status"] == "ok"


def test_atomic_directory_is_gone_from_every_path():
    import tcscframe.results

    assert not hasattr(tcscframe.results, "atomic_directory")


CRASHING_PLUGIN = '''
import os
import signal

from tcscframe import hookimpl
from tcscframe.interfaces import Synthesiser


class Crashing(Synthesiser):
    """Ends its process the way compiled code does: a segfault or os._exit."""
    name = "crashing"
    summary = "crashes (tests)"

    def synthesise(self, uncertainty, specification, backend):
        if os.environ.get("CRASH_HOW") == "exit":
            os._exit(3)
        os.kill(os.getpid(), signal.SIGSEGV)


@hookimpl
def tcsc_register_synthesisers():
    return [Crashing]
'''


@pytest.fixture()
def crashing_plugin(tmp_path):
    site = tmp_path / "site"
    site.mkdir()
    (site / "tcsc_crashing.py").write_text(CRASHING_PLUGIN)
    info = site / "tcsc_crashing-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tcsc-crashing\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tcscframe]\ncrashing = tcsc_crashing\n")
    import os

    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(site),
                                                         os.environ.get("PYTHONPATH", "")])}


@pytest.mark.slow
@pytest.mark.parametrize("jobs, limit, how", [(1, None, "segv"), (2, None, "segv"),
                                              (1, 60.0, "segv"), (1, None, "exit")])
def test_a_crashing_combination_is_a_row(workdir, crashing_plugin, jobs, limit, how):
    """A synthesiser that segfaults (or calls os._exit) is a row ``crashed (signal 11)``, with
    or without max_wall_time, with --jobs 1 and 2: the study finishes, the other combination
    is ok, no staging folder is left."""
    import subprocess
    import sys

    fields = {"max_wall_time": limit} if limit else {}
    path = write_study(workdir, axes={"synthesis.name": ["dstab-lmi", "crashing"]}, **fields)
    out = workdir / "r"
    done = subprocess.run([sys.executable, "-m", "tcscframe", "study", str(path), "--out",
                           str(out), "--jobs", str(jobs)], env={**crashing_plugin,
                                                              "CRASH_HOW": how},
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "BrokenProcessPool" not in done.stderr
    rows = json.loads((out / "study.json").read_text())["rows"]
    expected = "crashed (signal 11)" if how == "segv" else "crashed (exit 3)"
    assert [r["status"] for r in rows] == ["ok", expected]
    assert rows[1]["exit_class"] == "crashed"
    assert [p.name for p in (out / "combinations").iterdir() if p.name.startswith(".")] == []
    crashed = out / "combinations" / rows[1]["folder"].split("/")[-1]
    assert (crashed / "error.txt").is_file() and (crashed / "study-row.json").is_file()


@pytest.fixture()
def not_dask_service():
    """A TCP service that answers with bytes that are not Dask's protocol (what an SSH or web
    server does), on a free local port."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()

    def answer():
        while True:
            try:
                connection, _ = server.accept()
            except OSError:
                return
            with connection:
                connection.sendall(b"\xff" * 64)
                connection.recv(1024)
    threading.Thread(target=answer, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:1", "not-an-address",
                                     "tcp://host:not-a-port", "service"])
def test_a_bad_scheduler_is_one_line_within_seconds(workdir, capsys, address,
                                                    not_dask_service):
    """What was seen: a refused address took 32 s and ended in ``OSError: Timed out``;
    ``not-an-address`` was a ``ValueError``; an address of another service ``Unable to
    allocate 3.07 EiB``. Each is one line, exit 2, within 10 s."""
    pytest.importorskip("distributed")
    from tcscframe.cli import main

    address = not_dask_service if address == "service" else address
    path = _one_combination_study(workdir)
    started = time.perf_counter()
    assert main(["study", str(path), "--out", str(workdir / "r"), "--executor", "dask",
                 "--scheduler", address]) == 2
    assert time.perf_counter() - started < 10
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--scheduler" in err[0] and address in err[0], err
