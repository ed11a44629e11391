"""The study driver: validate every combination, run them on an executor, write the table.

At most ``executor.workers`` combinations are in flight at once, so the ones submitted are the
ones running: that is what the progress shows (done/total, the running ones, an estimate of the
time left from the mean time per finished combination). With ``resume`` a combination whose
folder holds a ``study-row.json`` for the same experiment document (same digest) is not run
again.
"""

from __future__ import annotations

import json
import sys
import signal
import time
import uuid
from pathlib import Path

from ..run.executors import make_executor
from .folder import claim_study_folder, combination_label, write_study_files
from .progress import StudyProgress
from .runner import ROW_FILE, run_task
from .spec import LoadedStudy, load_study
from .table import write_tables


def combination_folder(out: Path, combination) -> Path:
    slug = "-".join(str(v) for v in combination.values.values())
    slug = "".join(c if c.isalnum() or c in ".+-" else "-" for c in slug)[:60].strip("-")
    return out / "combinations" / (f"{combination.id}-{slug}" if slug else combination.id)


def _finished(folder: Path, task: dict) -> dict | None:
    path = folder / ROW_FILE
    if not path.exists():
        return None
    try:
        row = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if row.get("digest") != task["digest"]:
        return None
    record = folder / "result.json"
    if record.exists():
        # the table's columns from the record again: a newer tcscframe may tabulate more (a
        # record this version cannot read keeps the row it was tabulated with)
        from ..errors import ResultError
        from ..results import load
        from .table import row_from_result

        try:
            row.update(row_from_result(load(record), task["settling_output"]))
        except ResultError:
            pass
    return row


def tasks_of(study: LoadedStudy, out: Path, jobs: int = 1, force: bool = False,
             limits: dict | None = None) -> list[dict]:
    """One task per combination. With ``jobs > 1`` combinations already run side by side,
    so each runs its own stages one after the other (``workers: 1``): no processes of
    processes competing for the same cores. ``limits``: the ``--limit`` overrides, applied to
    every combination."""
    spec = study.spec
    run = uuid.uuid4().hex  # names this run's combinations, to stop them if it is interrupted
    return [{"run": run, "workers": 1 if jobs > 1 else None, "id": c.id, "sweep": c.sweep, "values": c.values, "data": c.data,
             "base_path": c.base_path, "digest": c.digest,
             "folder": str(combination_folder(out, c).resolve()),
             "max_wall_time": spec.max_wall_time, "max_memory_mb": spec.max_memory_mb,
             "settling_output": spec.settling_output,
             "invalid": c.invalid, "label": combination_label(spec.name, c.id),
             "force": force, "limits": dict(limits or {})}
            for c in study.combinations]


def run_study(path, out, executor: str = "inprocess", jobs: int = 1,
              scheduler: str | None = None, resume: bool = False, stream=None,
              registry=None, force: bool = False, limits: dict | None = None) -> list[dict]:
    """Run the study file ``path`` into ``out``; return its rows (in combination order).
    ``force`` lets a re-run replace combination folders whose files were edited (never one
    holding a file the study did not write). ``limits``: values that replace those of every
    combination's ``limits:`` section (``--limit NAME=VALUE``), checked with each
    combination before anything runs.

    Raises
    ------
    ConfigurationError
        When the study or any combination is invalid (nothing runs).
    OutputFolderError
        When ``out`` may not be claimed (:func:`.folder.claim_study_folder`; nothing runs).
    """
    study = load_study(path, registry, limits)
    labels = {combination_folder(Path(out), c).name: combination_label(study.spec.name, c.id)
              for c in study.combinations}
    out = claim_study_folder(out, study.spec.name, labels, force)
    tasks = tasks_of(study, out, jobs, force, limits)
    rows: dict[str, dict] = {}
    if resume:
        for task in tasks:
            row = _finished(Path(task["folder"]), task)
            if row is not None:
                rows[task["id"]] = {**row, "resumed": True}
    pending = [t for t in tasks if t["id"] not in rows]
    started = time.perf_counter()
    engine = make_executor(executor, jobs, scheduler)
    progress = StudyProgress(len(tasks), len(rows), engine.workers, stream or sys.stderr)
    try:
        in_flight = {}
        queue = list(pending)
        while queue or in_flight:
            while queue and len(in_flight) < engine.workers:
                task = queue.pop(0)
                progress.started(task["id"])
                in_flight[task["id"]] = engine.submit(run_task, task)
            done = [cid for cid, future in in_flight.items() if future.done()]
            if not done:
                time.sleep(0.2)
                progress.tick()
                continue
            for cid in done:
                rows[cid] = in_flight.pop(cid).result()
                progress.finished(cid, rows[cid])
    except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM: the combinations running stop too
        stop = getattr(engine, "stop", None)
        if stop is not None and tasks:
            stop(tasks[0]["run"], getattr(exc, "signum", signal.SIGINT))
        raise
    finally:
        engine.close()
        progress.close()
    ordered = [rows[t["id"]] for t in tasks]
    meta = {"executor": engine.name, "workers": engine.workers,
            "wall_time_s": time.perf_counter() - started, "resumed": len(tasks) - len(pending),
            "source": str(Path(path))}
    write_study_files(out, study.spec.name,
                      lambda staging: write_tables(staging, study, ordered, meta))
    return ordered
