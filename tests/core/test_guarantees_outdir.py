"""``--out`` never removes anything of the user's; impossible output folders are one line and
exit 2; SIGTERM and SIGINT leave nothing half-written (docs/guarantees.md)."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tcscframe.cli import main
from tcscframe.modelio import write_model
from tcscframe.outdir import MANIFEST, OutputFolderError, output_folder
from tcscframe.results import write_json
from tcscframe.testing.synthetic import synthetic_polytope

from conftest import REPO
from support.results import read_result


@pytest.fixture
def quick_case(tmp_path):
    """A run of about a second: two model files, no plant, no figures."""
    folder = tmp_path / "case"
    folder.mkdir()
    for model in synthetic_polytope(n_states=3, n_vertices=2, seed=1):
        write_model(model, folder / f"{model.name}.npz")

    def write(name="quick"):
        path = folder / f"{name}.yaml"
        path.write_text(textwrap.dedent(f"""\
            name: {name}
            uncertainty:
              name: statespace
              parameters: {{files: [vertex-1.npz, vertex-2.npz]}}
            outputs: {{figures: false, report: false}}
            """), encoding="utf-8")
        return path

    return write


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("where", ["folder-with-files", "cwd"])
def test_out_never_deletes_a_folder_of_the_users(quick_case, tmp_path, capsys, monkeypatch,
                                                 where):
    """What was seen 1: ``--out DIR`` with DIR an existing folder (or ``.``) deleted it."""
    users = tmp_path / "thesis"
    (users / "chapter").mkdir(parents=True)
    (users / "notes.txt").write_text("three years of work")
    (users / "chapter" / "draft.tex").write_text("\\section{}")
    before = _snapshot(users)
    case = quick_case()
    if where == "cwd":
        monkeypatch.chdir(users)
        out = "."
    else:
        out = str(users)
    assert main(["run", str(case), "--out", out]) == 2
    line = _one_line(capsys)
    assert "not written by tcscframe" in line
    assert main(["run", str(case), "--out", out, "--force"]) == 2
    _one_line(capsys)
    assert _snapshot(users) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case", "thesis"]


def test_out_never_replaces_a_regular_file(quick_case, tmp_path, capsys):
    """What was seen 1: an existing regular file was replaced by a folder."""
    target = tmp_path / "results.csv"
    target.write_text("a,b\n1,2\n")
    assert main(["run", str(quick_case()), "--out", str(target), "--force"]) == 2
    assert "not a folder" in _one_line(capsys)
    assert target.read_text() == "a,b\n1,2\n"


def test_own_folder_is_replaced_and_user_additions_block_it(quick_case, tmp_path, capsys):
    case = quick_case()
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out)]) == 0
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["experiment"] == "quick" and "result.json" in manifest["files"]
    assert main(["run", str(case), "--out", str(out)]) == 0  # a re-run replaces its own folder
    (out / "my-notes.md").write_text("keep me")
    capsys.readouterr()
    for extra in ([], ["--force"]):
        assert main(["run", str(case), "--out", str(out), *extra]) == 2
        assert "did not write (my-notes.md)" in _one_line(capsys)
    assert (out / "my-notes.md").read_text() == "keep me"
    assert (out / "result.json").exists()


def test_force_replaces_only_tcscframe_folders(quick_case, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(quick_case("first")), "--out", str(out)]) == 0
    other = quick_case("second")
    capsys.readouterr()
    assert main(["run", str(other), "--out", str(out)]) == 2
    assert "results of experiment 'first'" in _one_line(capsys)
    (out / "result.json").write_text("{}")  # edited by hand: tcscframe's no more without force
    assert main(["run", str(quick_case("first")), "--out", str(out)]) == 2
    assert "changed since tcscframe wrote them (result.json)" in _one_line(capsys)
    assert main(["run", str(other), "--out", str(out), "--force"]) == 0
    assert read_result(out)["experiment"] == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case", "out"]


def test_failed_block_keeps_the_old_result(tmp_path):
    target = tmp_path / "out"
    with output_folder(target, "x") as staging:
        write_json(staging / "result.json", {"run": 1})
    with pytest.raises(RuntimeError):
        with output_folder(target, "x") as staging:
            write_json(staging / "result.json", {"run": 2})
            raise RuntimeError("stage failed")
    assert json.loads((target / "result.json").read_text()) == {"run": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    with output_folder(target, "x") as staging:
        write_json(staging / "result.json", {"run": 3})
    assert json.loads((target / "result.json").read_text()) == {"run": 3}


def test_a_file_appearing_in_the_old_folder_during_the_run_is_kept(tmp_path):
    """The check happens before the run and again at the move; a file that slips in between
    keeps the old folder (renamed) instead of being deleted."""
    target = tmp_path / "out"
    with output_folder(target, "x") as staging:
        write_json(staging / "result.json", {"run": 1})
    warnings = []
    with pytest.raises(OutputFolderError, match="did not write"):
        with output_folder(target, "x", warn=warnings.append) as staging:
            (target / "late.txt").write_text("user's")
    assert (target / "late.txt").read_text() == "user's"


@pytest.mark.parametrize("where", ["below-a-file", "pseudo-filesystem", "no-permission"])
def test_impossible_out_is_one_line_and_exit_2(quick_case, tmp_path, capsys, monkeypatch,
                                               where):
    """What was seen 5: FileExistsError, PermissionError, FileNotFoundError tracebacks."""
    if where == "below-a-file":
        (tmp_path / "plain").write_text("x")
        out = tmp_path / "plain" / "out"
    elif where == "pseudo-filesystem":
        if not Path("/proc/self").exists():
            pytest.skip("no /proc")
        out = Path("/proc/self/tcscframe-out")
    else:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        out = locked / "out"
        if os.geteuid() == 0:  # root ignores the mode: simulate what the kernel says to others
            def refuse(*args, **kwargs):
                raise PermissionError(13, "Permission denied")
            monkeypatch.setattr("tcscframe.outdir.make_folder", refuse)
    try:
        assert main(["run", str(quick_case()), "--out", str(out)]) == 2
    finally:
        if where == "no-permission":
            (tmp_path / "locked").chmod(0o700)
    assert "cannot create the folder" in _one_line(capsys)


_SLOW_RUN = """
import sys, time
import tcscframe.pipeline as pipeline
def slow(self):
    print("STARTED", flush=True)
    time.sleep(60)
pipeline.Pipeline.run = slow
from tcscframe.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signals_clean_up_and_exit_128_plus_signal(quick_case, tmp_path, signum, code):
    """What was seen 7: SIGTERM left a hidden ``.DIR.partial-*`` folder behind."""
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO / "tests"),
                                                        os.environ.get("PYTHONPATH", "")])}
    process = subprocess.Popen([sys.executable, "-c", _SLOW_RUN, "run", str(quick_case()),
                                "--out", str(out)], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert process.stdout.readline().strip() == "STARTED"
        assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".out.partial-")]
        process.send_signal(signum)
        _, err = process.communicate(timeout=30)
    finally:
        process.kill()
    assert process.returncode == code, err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case"]


def test_outputs_follow_the_users_umask(quick_case, tmp_path):
    """A colleague on the same server can read a run: under umask 0022 the run folder is 0755
    and every file 0644 (tempfile's 0700 folders and 0600 files would lock them out)."""
    out = tmp_path / "shared-run"
    previous = os.umask(0o022)
    try:
        assert main(["run", str(quick_case()), "--out", str(out)]) == 0
    finally:
        os.umask(previous)
    assert out.stat().st_mode & 0o777 == 0o755
    files = [p for p in out.rglob("*") if p.is_file()]
    assert {p.name for p in files} >= {"result.json", MANIFEST}
    assert {p.name: p.stat().st_mode & 0o777 for p in files} == {p.name: 0o644 for p in files}
    previous = os.umask(0o077)
    try:
        write_json(tmp_path / "private.json", {"a": 1})
    finally:
        os.umask(previous)
    assert (tmp_path / "private.json").stat().st_mode & 0o777 == 0o600


@pytest.mark.parametrize("error", [errno.ENOSPC, errno.EACCES, errno.EROFS])
def test_a_failed_write_is_one_line_and_keeps_the_old_result(quick_case, tmp_path, capsys,
                                                             monkeypatch, error):
    """What was seen: a full disk was an ``OSError: [Errno 28]`` traceback (the clean-up
    itself was correct). Any OSError while the results are written is one line naming the
    file and the cause, exit 2; the previous result stays as it was, no staging folder."""
    case = quick_case()
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out)]) == 0
    before = _snapshot(out)

    def fail(path, data):
        raise OSError(error, os.strerror(error), str(path))
    monkeypatch.setattr("tcscframe.run.outputs.write_json", fail)
    capsys.readouterr()
    assert main(["run", str(case), "--out", str(out)]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("[")]
    assert len(err) == 1 and "Traceback" not in err[0], err  # besides the progress lines
    line = err[0]
    assert "result.json" in line and os.strerror(error) in line and str(out) in line
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case", "out"]
