"""One combination of a study: a normal experiment run into its own folder, and its table row.

:func:`run_task` is what every executor runs. The combination never runs in the executor's own
process, so that a crash (a segfault in compiled code, ``os._exit``, the out-of-memory killer)
is a row ``crashed (signal 11)``, never the end of the study:

- without limits, in a forked copy of the process (:func:`run_forked`: no start-up cost);
- with a wall-time or memory limit, or where forking is not possible (a daemonic Dask worker),
  in a child interpreter (``python -m tcscframe.study.runner TASK.json``) in its own process
  group, with its address space capped, killed with its group when the time is up: a solver
  stuck in compiled code cannot be interrupted from inside.

A child interpreter is in a session of its own, so a Ctrl-C at the terminal does not reach it:
an interrupted study stops it (:func:`stop_children`, which the Dask executor runs on every
worker before the cluster closes), and it dies with the thread that started it (Linux
``PR_SET_PDEATHSIG``: a worker killed outright). Stopped, it removes its staging folder and
writes nothing; its combination's previous folder stays as it was.

Either way the folder is written like a run folder (:func:`tcscframe.outdir.output_folder`,
with its manifest) and holds ``experiment.yaml`` (the combination's document), the run's
``result.json`` and report, or ``error.txt``; and ``study-row.json``, which is what
``--resume`` looks for.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
import traceback
from pathlib import Path

import yaml

from tcscframe.results import write_json
from ..run.children import (CHILDREN, CHILDREN_LOCK, STOPPED_RUNS, StudyInterrupted, clean_stagings,
                       stagings)
from .table import row_from_result

ROW_FILE = "study-row.json"
TIME_LIMIT = "time limit"
MEMORY_LIMIT = "memory limit"
def _exit_class(exc: BaseException) -> str:
    from tcscframe.errors import ConfigurationError, InfeasibleError, TcscframeError

    if isinstance(exc, ConfigurationError):
        return "configuration"
    if isinstance(exc, InfeasibleError):
        return "infeasible"
    if isinstance(exc, TcscframeError):
        return "error"
    return "bug"


def _base_row(task: dict) -> dict:
    return {"id": task["id"], "sweep": task["sweep"], "values": task["values"],
            "digest": task["digest"], "folder": task["folder"]}


def _error_row(task: dict, status: str, exit_class: str, message: str, wall: float) -> dict:
    return {**_base_row(task), "status": status, "exit_class": exit_class, "error": message,
            "wall_time_s": wall}


def write_combination_folder(task: dict, row: dict, files: dict[str, str]) -> dict:
    """The folder of a combination that did not finish: ``files`` (name: text) and its row,
    through :func:`tcscframe.outdir.output_folder` like every folder of a study. Returns the
    row (saying so when the folder itself could not be written)."""
    from tcscframe.outdir import OutputFolderError, output_folder

    try:
        with output_folder(task["folder"], task["label"], task.get("force", False)) as staging:
            for name, text in files.items():
                (Path(staging) / name).write_text(text, encoding="utf-8")
            write_json(Path(staging) / ROW_FILE, row)
    except OutputFolderError as exc:
        row = {**row, "error": f"{row.get('error')}; {exc}"}
    return row


def run_in_process(task: dict) -> dict:
    """Run the combination here; return its row (never raises for a failing combination).
    The folder is written like a run's (:func:`tcscframe.pipeline.execute` into a staging
    folder of :func:`tcscframe.outdir.output_folder`), with ``experiment.yaml`` and the row."""
    from tcscframe.limits import raised
    from tcscframe.outdir import output_folder
    from tcscframe.pipeline import Progress, execute
    from tcscframe.schema import validate_experiment

    started = time.perf_counter()
    text = yaml.safe_dump(task["data"], sort_keys=False)
    try:
        # validated with file:line by the study before anything ran; here only re-checked
        overrides = task.get("limits")
        loaded = validate_experiment(task["data"], {}, task["base_path"], limits=overrides)
        limits = raised(loaded.experiment.limits, overrides)
        with output_folder(task["folder"], task["label"], task.get("force", False)) as staging:
            (Path(staging) / "experiment.yaml").write_text(text, encoding="utf-8")
            _state, result = execute(loaded, staging, task.get("workers"),
                                     progress=Progress(None), limits=limits)
            row = {**_base_row(task), **row_from_result(result, task.get("settling_output")),
                   "wall_time_s": time.perf_counter() - started}
            row["exit_class"] = "infeasible" if result.status == "infeasible" else "ok"
            write_json(Path(staging) / ROW_FILE, row)
        return row
    except Exception as exc:  # noqa: BLE001 - a failing combination is a row, never a crash
        status = MEMORY_LIMIT if isinstance(exc, MemoryError) else "error"
        row = _error_row(task, status, MEMORY_LIMIT if status == MEMORY_LIMIT
                         else _exit_class(exc), f"{type(exc).__name__}: {exc}",
                         time.perf_counter() - started)
        return write_combination_folder(task, row, {
            "experiment.yaml": text, "error.txt": "".join(traceback.format_exception(exc))})


def crash_status(returncode: int) -> str:
    """The status of a combination whose process ended without a row: ``crashed (signal
    11)`` for a signal (a segfault, the kernel's out-of-memory killer), ``crashed (exit 3)``
    for ``os._exit(3)``."""
    if returncode < 0:
        return f"crashed (signal {-returncode})"
    return f"crashed (exit {returncode})"


def _crash_row(task: dict, returncode: int, wall: float, detail: str = "") -> dict:
    status = crash_status(returncode)
    message = f"the combination's process {status.removeprefix('crashed ').strip('()')}" + \
        (f": {detail}" if detail else "")
    return write_combination_folder(task, _error_row(task, status, "crashed", message, wall),
                                    {"error.txt": message + "\n"})


def _forked_child(task: dict, connection, parent: int) -> None:
    try:
        _forked_child_work(task, connection, parent)
    except BaseException:  # noqa: BLE001 - a second signal while unwinding: quiet
        os._exit(1)


def _forked_child_work(task: dict, connection, parent: int) -> None:
    from tcscframe.errors import Terminated
    from tcscframe.run.concurrent import _die_with_parent, resume_signals_in_child

    _die_with_parent()
    code = 0
    try:
        resume_signals_in_child()  # held during the fork (signals_deferred)
        if os.getppid() != parent:  # the parent died before the request took effect
            code = 1
        else:
            connection.send(run_in_process(task))
    except Terminated as exc:  # the staging folder is gone: it unwound
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        code = 128 + exc.signum
    except KeyboardInterrupt:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        code = 128 + signal.SIGINT
    except BaseException:  # noqa: BLE001 - the parent reports the exit code as a crash row
        code = 1
    finally:
        connection.close()
    os._exit(code)  # no atexit handlers, no traceback of multiprocessing's bootstrap


def run_forked(task: dict) -> dict:
    """Run the combination in a forked copy of this process (no interpreter start-up): a
    crash (a segfault in a compiled solver, ``os._exit``, the out-of-memory killer) is then a
    row ``crashed (signal 11)`` instead of the end of the study. A child stopped by SIGINT or
    SIGTERM stops the study the same way."""
    import multiprocessing

    from tcscframe.run.concurrent import interruption, signals_deferred

    folder = Path(task["folder"])
    context = multiprocessing.get_context("fork")
    before = stagings(folder)
    started = time.perf_counter()
    receiver, sender = context.Pipe(duplex=False)
    process = context.Process(target=_forked_child, args=(task, sender, os.getpid()))
    row = None
    try:
        # a signal during the fork is raised at the end of the block: the child is stopped
        with signals_deferred():
            process.start()
        sender.close()
        try:
            row = receiver.recv()
        except (EOFError, OSError):
            pass
        process.join()
    except BaseException:
        if process.pid is not None:
            process.terminate()
            process.join()
        clean_stagings(folder, before)
        raise
    finally:
        sender.close()
        receiver.close()
    if row is not None:
        return row
    clean_stagings(folder, before)
    if process.exitcode in (128 + signal.SIGINT, 128 + signal.SIGTERM):
        raise interruption(process.exitcode - 128)
    if process.exitcode in (-signal.SIGINT, -signal.SIGTERM):  # no handler (the API)
        raise interruption(-process.exitcode)
    return _crash_row(task, process.exitcode, time.perf_counter() - started)


def _child_setup(megabytes: float | None):
    """A ``preexec_fn``: the child dies with the thread that starts it (``PR_SET_PDEATHSIG``,
    kept across ``exec``: a Dask worker killed outright leaves no combination computing for
    nobody), and its address space is capped (``RLIMIT_AS``): an allocation beyond it fails
    (``MemoryError`` in numpy, an abort in a compiled solver) instead of one combination
    taking the memory of a shared machine (Clarabel passes 9 GB on the paper's polytope)."""
    import ctypes  # noqa: F401 - imported here: an import in the forked child may deadlock
    import resource  # noqa: F401

    from tcscframe.run.concurrent import _die_with_parent

    limit = int(megabytes * 2 ** 20) if megabytes else None

    def apply():
        _die_with_parent()
        if limit is not None:
            import resource

            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return apply


def run_limited(task: dict) -> dict:
    """Run the combination in a child interpreter, stopped after ``task["max_wall_time"]`` s
    (none: no limit) and capped at ``task["max_memory_mb"]``."""
    folder = Path(task["folder"])
    folder.parent.mkdir(parents=True, exist_ok=True)
    task_file = folder.parent / f".{folder.name}.task.json"
    row_file = folder.parent / f".{folder.name}.row.json"
    task_file.write_text(json.dumps({**task, "row_file": str(row_file)}), encoding="utf-8")
    row_file.unlink(missing_ok=True)
    before = stagings(folder)
    started = time.perf_counter()
    try:
        with CHILDREN_LOCK:
            if task.get("run") in STOPPED_RUNS:
                raise StudyInterrupted("the study was interrupted")
            process = subprocess.Popen(
                [sys.executable, "-m", "tcscframe.study.runner", str(task_file)],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
                preexec_fn=_child_setup(task.get("max_memory_mb")))
            CHILDREN[process.pid] = (task.get("run"), process, folder, before)
        try:
            _, stderr = process.communicate(timeout=task.get("max_wall_time"))
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
            clean_stagings(folder, before)
            row = _error_row(task, TIME_LIMIT, TIME_LIMIT, f"stopped after "
                             f"{task['max_wall_time']:g} s (max_wall_time)",
                             time.perf_counter() - started)
            return write_combination_folder(task, row, {"error.txt": row["error"] + "\n"})
        except BaseException:  # interrupted: the child (in its own session) goes too
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
            clean_stagings(folder, before)
            raise
        finally:
            with CHILDREN_LOCK:
                CHILDREN.pop(process.pid, None)
        if process.returncode == 0 and row_file.exists():
            return json.loads(row_file.read_text(encoding="utf-8"))
    finally:
        task_file.unlink(missing_ok=True)
        row_file.unlink(missing_ok=True)
    wall = time.perf_counter() - started
    clean_stagings(folder, before)
    _raise_if_stopped(process.returncode, task.get("run") in STOPPED_RUNS)
    message = stderr.decode(errors="replace").strip().splitlines()[-1:] or [""]
    # an allocation refused under max_memory_mb aborts a compiled solver (Rust, C): say so
    if task.get("max_memory_mb") and "memory allocation" in message[0]:
        row = _error_row(task, MEMORY_LIMIT, MEMORY_LIMIT,
                         f"child exited with {process.returncode}: {message[0]}", wall)
        return write_combination_folder(task, row, {"error.txt": row["error"] + "\n"})
    return _crash_row(task, process.returncode, wall, message[0])


def _raise_if_stopped(returncode: int, stopped: bool) -> None:
    """A child stopped by :func:`stop_children` or by a signal is no row (its folder stays as
    it was): in the main thread the study unwinds as interrupted; elsewhere (a Dask worker's
    thread) the task fails, for a study that is being stopped anyway."""
    from tcscframe.run.concurrent import interruption

    signum = {128 + signal.SIGINT: signal.SIGINT, -signal.SIGINT: signal.SIGINT,
              128 + signal.SIGTERM: signal.SIGTERM, -signal.SIGTERM: signal.SIGTERM
              }.get(returncode)
    if signum is None and not stopped:
        return
    if threading.current_thread() is threading.main_thread():
        raise interruption(signum or signal.SIGTERM)
    raise StudyInterrupted(f"the study was interrupted (the combination's process ended "
                           f"with {returncode})")


def run_task(task: dict) -> dict:
    """What executors run for one combination."""
    if task.get("invalid"):
        row = _error_row(task, "error", "configuration", task["invalid"], 0.0)
        return write_combination_folder(task, row, {"error.txt": task["invalid"] + "\n"})
    if task.get("max_wall_time") or task.get("max_memory_mb"):
        return run_limited(task)
    from tcscframe.run.concurrent import can_fork

    # never in this process: a crash of the combination must not end the study
    return run_forked(task) if can_fork() else run_limited(task)


def main(argv=None) -> int:
    """The child's entry point: ``python -m tcscframe.study.runner TASK.json``."""
    from tcscframe.errors import Terminated

    def terminated(signum, frame):  # unwinds: the staging folder is removed
        raise Terminated(signum)

    argv = sys.argv[1:] if argv is None else argv
    signal.signal(signal.SIGTERM, terminated)
    # started from a LocalCluster's worker, which ignores SIGINT (executors.dask_setup): the
    # child is stopped by its study (stop_children), but Ctrl-C works here as anywhere
    signal.signal(signal.SIGINT, signal.default_int_handler)
    task = json.loads(Path(argv[0]).read_text(encoding="utf-8"))
    try:
        write_json(Path(task["row_file"]), run_in_process(task))
    except Terminated as exc:
        return 128 + exc.signum
    except KeyboardInterrupt:
        return 128 + signal.SIGINT
    return 0


if __name__ == "__main__":  # pragma: no cover - the child process
    sys.exit(main())
