"""Compare two ``result.json`` files (or two folders of runs) modulo timings and new fields.

Usage::

    python tools/compare_results.py OLD NEW [--rtol 1e-9] [--atol 1e-12] [--ignore KEY ...]

``OLD`` and ``NEW`` are either two ``result.json`` files or two folders; for folders every
``<case>/result.json`` under ``OLD`` is compared with the same case under ``NEW``. A difference
is a value that changed (numbers beyond ``atol + rtol * |old|``), a key or list entry that
disappeared, or a type that changed. Keys present only in ``NEW`` are new fields: counted and
listed, not differences; so are new names in the list of files a run writes (``files``,
compared as a set). Wall-clock timings and the software versions are ignored
(``IGNORED``), and so is a simulation run that hit its wall-clock limit in both files (where it
stopped depends on the machine's load). Both files are read through the typed record
(:func:`tcscframe.results.load`): a malformed file, or one of another schema version, is
refused in one line naming the file and the field. Exit status 0 when every pair agrees, 1
when one differs, 2 when a file cannot be read.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from pydantic import BaseModel

from tcscframe.errors import ResultError
from tcscframe.record import SimulationRun
from tcscframe.results import load

# Keys whose values differ from run to run by nature: wall-clock times, versions, the host.
IGNORED = {"timings_s", "wall_time_s", "solve_time_s", "setup_time_s", "construction_time_s",
           "time_s", "software", "platform"}
#: Lists compared as sets: the files a run writes (a file written only by NEW is a new field,
#: one NEW no longer writes a difference).
SET_VALUED = {".files"}

#: A simulation stopped by its wall-clock limit ends wherever the machine's load let it get to:
#: such a run is compared only for having hit the limit in both files.
WALL_TIME_LIMIT = "wall time exceeded"


def _wall_time_limited(run) -> bool:
    return isinstance(run, SimulationRun) and WALL_TIME_LIMIT in run.diagnostic_message


def _fields(model: BaseModel) -> dict:
    """A record model's fields by name, the ones it does not have (None) left out: a section
    one file has and the other not is then missing or new, as a key would be."""
    return {name: value for name in type(model).model_fields
            if (value := getattr(model, name)) is not None}


def compare(old, new, path="", *, rtol=1e-9, atol=1e-12, ignored=IGNORED):
    """Yield ``("changed" | "missing" | "new", path, detail)`` for every difference between
    two records (:class:`tcscframe.record.RunRecord`, attribute by attribute) or two JSON
    values."""
    if _wall_time_limited(old) and _wall_time_limited(new):
        yield "skipped", path, "both runs stopped by their wall-time limit"
        return
    if isinstance(old, BaseModel) and isinstance(new, BaseModel):
        if type(old) is not type(new):
            yield "changed", path, f"{type(old).__name__} -> {type(new).__name__}"
            return
        old, new = _fields(old), _fields(new)
    if isinstance(old, dict) and isinstance(new, dict):
        for key in old:
            if key in ignored:
                continue
            if key not in new:
                yield "missing", f"{path}.{key}", repr(old[key])[:80]
            else:
                yield from compare(old[key], new[key], f"{path}.{key}", rtol=rtol, atol=atol,
                                   ignored=ignored)
        for key in new:
            if key not in old and key not in ignored:
                yield "new", f"{path}.{key}", repr(new[key])[:80]
        return
    if path in SET_VALUED and isinstance(old, list) and isinstance(new, list):
        for name in old:
            if name not in new:
                yield "missing", f"{path}[{name!r}]", "no longer written"
        for name in new:
            if name not in old:
                yield "new", f"{path}[{name!r}]", "newly written"
        return
    if isinstance(old, (list, tuple)) and isinstance(new, (list, tuple)):
        if len(old) != len(new):
            yield "changed", path, f"length {len(old)} -> {len(new)}"
        for k, (a, b) in enumerate(zip(old, new)):
            yield from compare(a, b, f"{path}[{k}]", rtol=rtol, atol=atol, ignored=ignored)
        return
    numbers = (int, float)
    if (isinstance(old, numbers) and isinstance(new, numbers) and not isinstance(old, bool)
            and not isinstance(new, bool)):
        if math.isnan(old) and math.isnan(new):
            return
        if not abs(new - old) <= atol + rtol * abs(old):
            yield "changed", path, f"{old!r} -> {new!r}"
        return
    if old != new:
        yield "changed", path, f"{old!r:.80} -> {new!r:.80}"


def compare_files(old: Path, new: Path, **options) -> tuple[list, list]:
    """The differences and the new fields between two result files, read as records."""
    found = list(compare(load(old), load(new), **options))
    return ([f for f in found if f[0] in ("changed", "missing")],
            [f for f in found if f[0] in ("new", "skipped")])


def _pairs(old: Path, new: Path):
    if old.is_file():
        yield old.parent.name, old, new
        return
    for result in sorted(old.glob("*/result.json")):
        yield result.parent.name, result, new / result.parent.name / "result.json"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    parser.add_argument("--rtol", type=float, default=1e-9)
    parser.add_argument("--atol", type=float, default=1e-12)
    parser.add_argument("--ignore", nargs="*", default=[], help="more keys to ignore")
    args = parser.parse_args(argv)
    ignored = IGNORED | set(args.ignore)
    status = 0
    for case, old, new in _pairs(args.old, args.new):
        if not new.exists():
            print(f"{case}: MISSING {new}")
            status = 1
            continue
        try:
            differences, new_fields = compare_files(old, new, rtol=args.rtol, atol=args.atol,
                                                    ignored=ignored)
        except ResultError as error:
            print(f"{case}: {error}")
            status = 2
            continue
        verdict = "same" if not differences else f"{len(differences)} differences"
        added = [f for f in new_fields if f[0] == "new"]
        print(f"{case}: {verdict}; {len(added)} new fields")
        for kind, path, detail in differences[:40] + new_fields[:20]:
            print(f"  {kind:8s}{path}: {detail}")
        status = max(status, int(bool(differences)))
    return status


if __name__ == "__main__":
    sys.exit(main())
