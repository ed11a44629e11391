"""SIGINT and SIGTERM at every moment of a run: during the fork of the verify stage's workers,
inside a worker, and at every phase boundary. Each time: exit 130 or 143 (or 0 when the run
finished first), no worker left, no staging folder left, the previous result untouched."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import time
import uuid
from pathlib import Path

import pytest

from tcscframe.errors import Terminated
from tcscframe.modelio import write_model
from tcscframe.testing.synthetic import synthetic_polytope

needs_fork = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="the workers are forked on Linux")

CASE = """\
name: signals
uncertainty:
  name: statespace
  parameters: {files: [vertex-1.npz, vertex-2.npz]}
synthesis:
  name: dstab-lmi
  specification: {min_damping_ratio: 0.05}
  solver: {name: clarabel}
reduction: {name: balanced-truncation, order: 2}
validation: {interior_samples: 5, seed: 1}
outputs: {figures: false, report: false, controller_formats: [npz]}
"""

#: Runs the CLI and sends ``SIGNAL_NUM`` to itself from an at-fork hook at the
#: ``SIGNAL_AT_FORK``-th fork (before it, or in the parent right after it): the signal arrives
#: exactly while the verify stage forks its workers.
_AT_FORK = """
import os, signal, sys
count, at = [0], int(os.environ["SIGNAL_AT_FORK"])
def hook():
    count[0] += 1
    if count[0] == at:
        os.kill(os.getpid(), int(os.environ["SIGNAL_NUM"]))
os.register_at_fork(**{os.environ["SIGNAL_WHEN"]: hook})
from tcscframe.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.fixture()
def case(tmp_path):
    folder = tmp_path / "case"
    folder.mkdir()
    for model in synthetic_polytope(n_states=3, n_vertices=2, seed=1):
        write_model(model, folder / f"{model.name}.npz")
    path = folder / "signals.yaml"
    path.write_text(CASE, encoding="utf-8")
    return path


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _processes_with(token: str) -> list[int]:
    """Live processes whose environment holds ``token`` (the run and its workers)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if token.encode() in (entry / "environ").read_bytes():
                    state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
                    if state != "Z":
                        found.append(int(entry.name))
            except OSError:
                continue
    return found


def _environment(token: str, **extra) -> dict:
    return {**os.environ, "TCSCFRAME_WORKERS": "2", "SIGNALS_TEST_TOKEN": token, **extra}


def _previous_result(case, tmp_path):
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "tcscframe", "run", str(case), "--out",
                           str(out)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return out, _snapshot(out)


def _assert_clean(process_result, out, before, tmp_path, token, allowed=(130, 143)):
    code, err = process_result
    assert code in allowed, err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert _snapshot(out) == before  # the previous result, untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case", "out"]  # no staging
    deadline = time.monotonic() + 10
    while _processes_with(token) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _processes_with(token) == []  # every worker gone


@needs_fork
@pytest.mark.slow
@pytest.mark.parametrize("signum, when, at", [(signal.SIGINT, "before", 1),
                                              (signal.SIGINT, "after_in_parent", 1),
                                              (signal.SIGTERM, "before", 2),
                                              (signal.SIGINT, "after_in_parent", 2)])
def test_a_signal_during_the_fork_of_the_workers_stops_the_run(case, tmp_path, signum, when,
                                                               at):
    """What was seen: a Ctrl-C while "verifying the full controller" forked its workers was
    printed as ``Exception ignored in: _releaseLock``, and the run went on and replaced the
    previous result."""
    out, before = _previous_result(case, tmp_path)
    token = uuid.uuid4().hex
    done = subprocess.run([sys.executable, "-c", _AT_FORK, "run", str(case), "--out", str(out)],
                          capture_output=True, text=True, timeout=300, env=_environment(
                              token, SIGNAL_AT_FORK=str(at), SIGNAL_NUM=str(int(signum)),
                              SIGNAL_WHEN=when))
    _assert_clean((done.returncode, done.stderr), out, before, tmp_path, token,
                  allowed=(128 + signum,))


_IN_WORKER = """
import os, signal, sys
import tcscframe.run.concurrent as concurrent
child = concurrent._child
def signalled(task, connection, parent):
    def task_then_signal():
        os.kill(os.getpid(), int(os.environ["SIGNAL_NUM"]))
        return task()
    child(task_then_signal, connection, parent)
concurrent._child = signalled
from tcscframe.cli import main
sys.exit(main(sys.argv[1:]))
"""


@needs_fork
@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_in_a_worker_stops_the_run(case, tmp_path, signum):
    """A worker that receives SIGINT/SIGTERM stops the run (it used to be re-run here)."""
    out, before = _previous_result(case, tmp_path)
    token = uuid.uuid4().hex
    done = subprocess.run([sys.executable, "-c", _IN_WORKER, "run", str(case), "--out",
                           str(out)], capture_output=True, text=True, timeout=300,
                          env=_environment(token, SIGNAL_NUM=str(int(signum))))
    _assert_clean((done.returncode, done.stderr), out, before, tmp_path, token,
                  allowed=(128 + signum,))


#: Runs the CLI with every process of the run (the workers inherit it) ready to print its
#: Python stacks on SIGUSR1: what a run that does not end is waiting for.
_STACKS_ON_SIGUSR1 = """
import faulthandler, signal, sys
faulthandler.register(signal.SIGUSR1, all_threads=True)
from tcscframe.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _stacks_of(token: str) -> str:
    """Each live process of the run (``token``): its state, kernel wait channel and command;
    and SIGUSR1 sent to it (it prints its Python stacks on the run's stderr)."""
    described = []
    for pid in _processes_with(token):
        try:
            status = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()
            wchan = (Path("/proc") / str(pid) / "wchan").read_text()
            described.append(f"pid {pid} (parent {status[1]}): state {status[0]}, "
                             f"waiting in {wchan or '-'}")
            os.kill(pid, signal.SIGUSR1)
        except OSError:
            continue
    time.sleep(1)  # the stacks are printed by the processes themselves
    return "\n".join(described)


@needs_fork
@pytest.mark.slow
def test_signals_at_every_phase_boundary(case, tmp_path):
    """The signal is sent as each progress line (each phase's start) appears, SIGINT and
    SIGTERM in turn; bounded: one run per boundary, until the run writes its result."""
    out, before = _previous_result(case, tmp_path)
    boundary, signums = 0, [signal.SIGINT, signal.SIGTERM]
    while True:
        token = uuid.uuid4().hex
        process = subprocess.Popen([sys.executable, "-c", _STACKS_ON_SIGUSR1, "run", str(case),
                                    "--out", str(out)], stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True, env=_environment(token))
        lines, sent = [], False
        try:
            for line in process.stderr:
                lines.append(line)
                if line.startswith("[") and " wrote " in line:
                    break  # the result is in place: the run is over
                if line.startswith("[") and len(lines) > boundary:
                    process.send_signal(signums[boundary % 2])
                    sent = True
                    break
            try:
                _, rest = process.communicate(timeout=120)
            except subprocess.TimeoutExpired:
                waiting = _stacks_of(token)
                for pid in _processes_with(token):
                    with contextlib.suppress(OSError):
                        os.kill(pid, signal.SIGKILL)
                _, rest = process.communicate(timeout=30)
                pytest.fail(f"boundary {boundary}: the run did not end within 120 s of "
                            f"{signums[boundary % 2]!r}:\n{waiting}\n" + "".join(lines) + rest)
        finally:
            process.kill()
        err = "".join(lines) + rest
        if not sent or process.returncode == 0:  # the run finished before this boundary
            assert process.returncode == 0, err
            break
        _assert_clean((process.returncode, err), out, before, tmp_path, token,
                      allowed=(128 + signums[boundary % 2],))
        boundary += 1
        assert boundary < 20
    assert boundary >= 3


@needs_fork
@pytest.mark.slow
@pytest.mark.parametrize("signum, at", [(signal.SIGINT, 1), (signal.SIGTERM, 2)])
def test_a_signal_during_a_study_stops_it_and_keeps_the_previous_folder(tmp_path, signum, at):
    """The same for a study: at the fork of a combination's process (1) or of its verify
    workers (2), the study stops with 130/143, its previous folder as it was."""
    import yaml

    folder = tmp_path / "case"
    folder.mkdir()
    for model in synthetic_polytope(n_states=3, n_vertices=2, seed=1):
        write_model(model, folder / f"{model.name}.npz")
    base = yaml.safe_load(CASE)
    study = folder / "study.yaml"
    study.write_text(yaml.safe_dump({"name": "signals-study", "base": base, "axes": {
        "synthesis.specification.min_damping_ratio": [0.05]}}), encoding="utf-8")
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "tcscframe", "study", str(study), "--out",
                           str(out)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    before = _snapshot(out)
    token = uuid.uuid4().hex
    done = subprocess.run([sys.executable, "-c", _AT_FORK, "study", str(study), "--out",
                           str(out)], capture_output=True, text=True, timeout=300,
                          env=_environment(token, SIGNAL_AT_FORK=str(at),
                                           SIGNAL_NUM=str(int(signum)),
                                           SIGNAL_WHEN="after_in_parent"))
    assert done.returncode == 128 + signum, done.stderr
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr
    assert _snapshot(out) == before
    hidden = [p for p in out.rglob(".*") if p.name != ".tcscframe-study.json"
              and p.name != ".tcscframe-manifest.json"]
    assert hidden == [] and sorted(p.name for p in tmp_path.iterdir()) == ["case", "out"]
    deadline = time.monotonic() + 10
    while _processes_with(token) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _processes_with(token) == []


SLEEPY_PLUGIN = """
import os
import pathlib
import time

from tcscframe import hookimpl
from tcscframe_dstab.two_stage import DStabilityLmi


class Sleepy(DStabilityLmi):
    \"\"\"The dstab-lmi design; with SLEEPY_MARK set, it says so in that file and sleeps.\"\"\"
    name = "sleepy"
    summary = "dstab-lmi that sleeps on request (tests)"

    def synthesise(self, uncertainty, specification, backend):
        if os.environ.get("SLEEPY_MARK"):
            pathlib.Path(os.environ["SLEEPY_MARK"]).write_text(str(os.getpid()))
            time.sleep(120)
        return super().synthesise(uncertainty, specification, backend)


@hookimpl
def tcsc_register_synthesisers():
    return [Sleepy]
"""


@pytest.mark.slow
@pytest.mark.parametrize("signum, to_group", [(signal.SIGINT, True), (signal.SIGTERM, False)])
def test_a_signal_during_a_dask_task_stops_the_study(tmp_path, signum, to_group):
    """A study on Dask (a LocalCluster) is stopped while a combination runs in a worker: by
    Ctrl-C (SIGINT to the terminal's process group: the study, the cluster's processes) or by
    SIGTERM to the study alone. Exit 130/143, one line, every process gone (the workers and
    the combination's child interpreter), no staging folder, the previous folder as it was."""
    pytest.importorskip("distributed")
    import yaml

    folder = tmp_path / "case"
    site = folder / "site"
    site.mkdir(parents=True)
    (site / "tcsc_sleepy.py").write_text(SLEEPY_PLUGIN)
    info = site / "tcsc_sleepy-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: tcsc-sleepy\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[tcscframe]\nsleepy = tcsc_sleepy\n")
    for model in synthetic_polytope(n_states=3, n_vertices=2, seed=1):
        write_model(model, folder / f"{model.name}.npz")
    base = yaml.safe_load(CASE)
    base["synthesis"]["name"] = "sleepy"
    study = folder / "study.yaml"
    study.write_text(yaml.safe_dump({"name": "dask-signals", "base": base, "axes": {
        "synthesis.specification.min_damping_ratio": [0.05]}}), encoding="utf-8")
    out = tmp_path / "out"
    token = uuid.uuid4().hex
    env = {**_environment(token), "PYTHONPATH": os.pathsep.join(
        [str(site), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-m", "tcscframe", "study", str(study), "--out",
                           str(out)], capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr
    before = _snapshot(out)
    mark = tmp_path / "running"
    process = subprocess.Popen([sys.executable, "-m", "tcscframe", "study", str(study),
                                "--out", str(out), "--executor", "dask", "--jobs", "1"],
                               env={**env, "SLEEPY_MARK": str(mark)}, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not mark.exists() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        assert mark.exists(), process.communicate(timeout=60)
        if to_group:
            os.killpg(process.pid, signum)
        else:
            process.send_signal(signum)
        started = time.monotonic()
        _, err = process.communicate(timeout=60)
        stopped_in = time.monotonic() - started
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert process.returncode == 128 + signum, err
    said = "interrupted" if signum == signal.SIGINT else "terminated"
    assert [line for line in err.splitlines() if line.strip() and not line.startswith("[")
            ] == [f"tcscframe: {said}"], err  # one line: no traceback, no Dask warnings
    assert stopped_in < 30, stopped_in
    deadline = time.monotonic() + 10
    while _processes_with(token) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _processes_with(token) == [], err  # the workers and the child interpreter
    assert _snapshot(out) == before
    hidden = [p for p in out.rglob(".*") if p.name not in (".tcscframe-study.json",
                                                            ".tcscframe-manifest.json")]
    assert hidden == [] and sorted(p.name for p in tmp_path.iterdir()) == [
        "case", "out", "running"]


@pytest.mark.parametrize("signal_error, code, line", [
    (KeyboardInterrupt(), 130, "tcscframe: interrupted"),
    (Terminated(signal.SIGTERM), 143, "tcscframe: terminated")])
def test_a_signal_a_library_turned_into_another_error_is_still_the_signal(
        monkeypatch, capsys, signal_error, code, line):
    """What was seen: Ctrl-C as the reduction stage imported scipy.optimize, inside the
    initialisation of its compiled HiGHS module, came out as ``ImportError: initialization
    failed`` (from the KeyboardInterrupt): an internal error with a traceback, exit 1."""
    from tcscframe import cli

    def interrupted_import(args, stream=None):
        try:
            raise signal_error
        except KeyboardInterrupt as exc:
            raise ImportError("initialization failed") from exc

    monkeypatch.setattr(cli, "cmd_validate", interrupted_import)
    assert cli.main(["validate", "experiment.yaml"]) == code
    assert capsys.readouterr().err.splitlines() == [line]
