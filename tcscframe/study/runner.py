"""One combination of a study: a normal experiment run into its own folder, and its table row.

:func:`run_task` is what every executor runs. Without limits it runs the experiment where it is
(this process, a pool worker, a Dask worker). With a wall-time or memory limit it starts a child
interpreter (``python -m tcscframe.study.runner TASK.json``) in its own process group, with its
address space capped, and kills the group when the time is up: a solver stuck in compiled code cannot be interrupted from
inside, and a subprocess (unlike a :mod:`multiprocessing` child) may be started from a daemonic
Dask worker too. Either way the folder holds ``experiment.yaml`` (the combination's document),
the run's ``result.json`` and report, or ``error.txt``; and ``study-row.json``, written last,
which is what ``--resume`` looks for.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path

import yaml

from tcscframe.results import write_json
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


def run_in_process(task: dict) -> dict:
    """Run the combination here; return its row (never raises for a failing combination)."""
    from tcscframe.pipeline import Pipeline, Progress
    from tcscframe.report.document import write_outputs
    from tcscframe.results import atomic_directory
    from tcscframe.schema import validate_experiment

    folder = Path(task["folder"])
    started = time.perf_counter()
    result = None
    try:
        text = yaml.safe_dump(task["data"], sort_keys=False)
        # validated with file:line by the study before anything ran; here only re-checked
        loaded = validate_experiment(task["data"], {}, task["base_path"])
        with atomic_directory(folder) as staging:
            (Path(staging) / "experiment.yaml").write_text(text, encoding="utf-8")
            pipeline = Pipeline(loaded, progress=Progress(None), workers=task.get("workers"))
            state = pipeline.run()
            result = pipeline.record(state)
            write_outputs(state, result, Path(staging), task.get("workers"))
    except Exception as exc:  # noqa: BLE001 - a failing combination is a row, never a crash
        wall = time.perf_counter() - started
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "error.txt").write_text("".join(traceback.format_exception(exc)),
                                          encoding="utf-8")
        status = MEMORY_LIMIT if isinstance(exc, MemoryError) else "error"
        row = _error_row(task, status, MEMORY_LIMIT if status == MEMORY_LIMIT
                         else _exit_class(exc), f"{type(exc).__name__}: {exc}", wall)
    else:
        row = {**_base_row(task), **row_from_result(result, task.get("settling_output")),
               "wall_time_s": time.perf_counter() - started}
        row["exit_class"] = "infeasible" if result["status"] == "infeasible" else "ok"
    write_json(folder / ROW_FILE, row)
    return row


def _clean_partial(folder: Path) -> None:
    """Remove what a killed run leaves beside its folder (atomic_directory's staging)."""
    for leftover in folder.parent.glob(f".{folder.name}.*"):
        shutil.rmtree(leftover, ignore_errors=True) if leftover.is_dir() \
            else leftover.unlink(missing_ok=True)


def _memory_limit(megabytes: float | None):
    """A ``preexec_fn`` capping the child's address space (``RLIMIT_AS``): an allocation
    beyond it fails (``MemoryError`` in numpy, an abort in a compiled solver) instead of one
    combination taking the memory of a shared machine (Clarabel passes 9 GB on the paper's
    polytope)."""
    if not megabytes:
        return None
    limit = int(megabytes * 2 ** 20)

    def apply():
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return apply


def run_limited(task: dict) -> dict:
    """Run the combination in a child interpreter stopped after ``task["max_wall_time"]`` s."""
    folder = Path(task["folder"])
    folder.parent.mkdir(parents=True, exist_ok=True)
    task_file = folder.parent / f".{folder.name}.task.json"
    task_file.write_text(json.dumps(task), encoding="utf-8")
    started = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "tcscframe.study.runner", str(task_file)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               start_new_session=True,
                               preexec_fn=_memory_limit(task.get("max_memory_mb")))
    try:
        _, stderr = process.communicate(timeout=task.get("max_wall_time"))
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        wall = time.perf_counter() - started
        _clean_partial(folder)
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
        row = _error_row(task, TIME_LIMIT, TIME_LIMIT, f"stopped after {task['max_wall_time']:g} "
                         "s (max_wall_time)", wall)
        write_json(folder / ROW_FILE, row)
        return row
    finally:
        task_file.unlink(missing_ok=True)
    row_file = folder / ROW_FILE
    if process.returncode == 0 and row_file.exists():
        return json.loads(row_file.read_text(encoding="utf-8"))
    wall = time.perf_counter() - started
    _clean_partial(folder)
    folder.mkdir(parents=True, exist_ok=True)
    message = stderr.decode(errors="replace").strip().splitlines()[-1:] or ["(no message)"]
    # an allocation refused under max_memory_mb aborts a compiled solver (Rust, C): say so
    out_of_memory = task.get("max_memory_mb") and "memory allocation" in message[0]
    status = MEMORY_LIMIT if out_of_memory else "error"
    row = _error_row(task, status, MEMORY_LIMIT if out_of_memory else "bug",
                     f"child exited with {process.returncode}: {message[0]}", wall)
    write_json(row_file, row)
    return row


def run_task(task: dict) -> dict:
    """What executors run for one combination."""
    if task.get("invalid"):
        row = _error_row(task, "error", "configuration", task["invalid"], 0.0)
        Path(task["folder"]).mkdir(parents=True, exist_ok=True)
        write_json(Path(task["folder"]) / ROW_FILE, row)
        return row
    if task.get("max_wall_time") or task.get("max_memory_mb"):
        return run_limited(task)
    return run_in_process(task)


def main(argv=None) -> int:
    """The child's entry point: ``python -m tcscframe.study.runner TASK.json``."""
    argv = sys.argv[1:] if argv is None else argv
    task = json.loads(Path(argv[0]).read_text(encoding="utf-8"))
    run_in_process(task)
    return 0


if __name__ == "__main__":  # pragma: no cover - the child process
    sys.exit(main())
