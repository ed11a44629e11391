"""The child interpreters of a study's combinations in this process, and how an interrupted
study stops them (:func:`stop_children`; the Dask executor runs it on every worker).

Kept apart from :mod:`tcscframe.study.runner`, in the runner's layer, so that the executors
(:mod:`.executors`) can stop children without importing the study or the
pipeline (the import contracts in ``pyproject.toml``).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import threading
import time
from pathlib import Path

#: Seconds a stopped child interpreter has to remove its staging folder before it is killed.
STOP_GRACE_S = 5.0

#: The child interpreters running in this process: (study run, process, folder, stagings
#: before it); and the study runs stopped (a worker of a remote cluster outlives them).
CHILDREN: dict[int, tuple[str | None, subprocess.Popen, Path, set]] = {}
CHILDREN_LOCK = threading.Lock()
STOPPED_RUNS: set[str] = set()


class StudyInterrupted(RuntimeError):
    """The study was interrupted while this combination ran (nothing of it was written)."""


def stagings(folder: Path) -> set[Path]:
    """The staging folders of ``folder``'s run that exist now (``output_folder``'s)."""
    return set(folder.parent.glob(f".{folder.name}.partial-*"))


def clean_stagings(folder: Path, before: set[Path]) -> None:
    """Remove the staging folders a killed child left (those that appeared since ``before``);
    anything else beside the folder is never touched."""
    for leftover in stagings(folder) - before:
        shutil.rmtree(leftover, ignore_errors=True)


def stop_children(run: str, signum: int = signal.SIGTERM) -> int:
    """Stop the child interpreters of the study run ``run`` (``task["run"]``) in this process:
    ``signum`` to each one's process group, :data:`STOP_GRACE_S` to unwind (it removes its
    staging folder), then SIGKILL; the staging folders left are removed. Returns how many were
    running. No combination of that run started afterwards in this process runs."""
    with CHILDREN_LOCK:
        STOPPED_RUNS.add(run)
        children = [child[1:] for child in CHILDREN.values() if child[0] == run]
    for process, _, _ in children:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signum)
    deadline = time.monotonic() + STOP_GRACE_S
    for process, folder, before in children:
        try:
            process.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait()
        clean_stagings(folder, before)
    return len(children)
