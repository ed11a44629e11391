"""Reading and writing results: :func:`load` reads a ``result.json`` back into the typed record
(:class:`tcscframe.record.RunRecord`); JSON encoding of numpy data and atomic JSON files
(output folders, of runs and of study combinations alike, are :mod:`tcscframe.outdir`'s)."""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import json
import os
import secrets
from pathlib import Path
from typing import Any, Mapping

import numpy as np


def to_jsonable(value: Any) -> Any:
    """Convert numpy arrays and scalars, complex numbers, enums, dataclasses and mappings into
    plain JSON types. Complex numbers become ``{"real": .., "imag": ..}``; non-finite floats
    become ``None`` (JSON has no NaN)."""
    if isinstance(value, enum.Enum):
        return value.value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (complex, np.complexfloating)):
        return {"real": to_jsonable(float(value.real)), "imag": to_jsonable(float(value.imag))}
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if np.isfinite(value) else None
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    return value


def arrays_as_dict(fields: Mapping[str, Any]) -> dict:
    """Numeric fields (scalars, real or complex arrays) as plain JSON types: a complex array
    becomes ``{"re": [...], "im": [...]}``. The inverse is :func:`arrays_from_dict`; plants use
    the pair to store their operating-point setpoints in ``Equilibrium.diagnostics``."""
    out = {}
    for key, value in fields.items():
        if np.iscomplexobj(value):
            out[key] = {"re": np.real(value).tolist(), "im": np.imag(value).tolist()}
        else:
            out[key] = np.asarray(value).tolist() if np.ndim(value) else float(value)
    return out


def arrays_from_dict(raw: Mapping[str, Any], boolean: tuple[str, ...] = ()) -> dict:
    """Inverse of :func:`arrays_as_dict`: lists become float arrays (bool arrays for the keys
    in ``boolean``), ``{"re", "im"}`` mappings complex arrays, the rest floats."""
    values = {}
    for key, value in raw.items():
        if isinstance(value, Mapping):
            values[key] = np.asarray(value["re"], float) + 1j * np.asarray(value["im"], float)
        elif key in boolean:
            values[key] = np.asarray(value, bool)
        else:
            values[key] = (np.asarray(value, float) if isinstance(value, (list, tuple))
                           else float(value))
    return values


def unique_name(parent: Path, prefix: str, suffix: str = "") -> Path:
    return Path(parent, f"{prefix}{secrets.token_hex(6)}{suffix}")


def make_folder(parent: str | Path, prefix: str) -> Path:
    """A new, empty folder in ``parent`` with a unique name starting with ``prefix``, created
    with the user's umask (0755 under umask 0022).

    Written by hand because :func:`tempfile.mkdtemp` creates mode 0700 whatever the umask: the
    staging folder becomes the result folder by a rename, and a colleague on the same server
    could then not read it."""
    for _ in range(100):
        candidate = unique_name(Path(parent), prefix)
        try:
            os.mkdir(candidate, 0o777)
        except FileExistsError:
            continue
        return candidate
    raise FileExistsError(f"no free name for a folder {prefix}* in {parent}")


def create_file_exclusively(parent: str | Path, prefix: str, suffix: str) -> tuple[int, Path]:
    """A new file in ``parent`` opened for writing (its descriptor and path), created with the
    user's umask (0644 under umask 0022); :func:`tempfile.mkstemp` would make it 0600."""
    for _ in range(100):
        candidate = unique_name(Path(parent), prefix, suffix)
        try:
            return os.open(candidate, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666), candidate
        except FileExistsError:
            continue
    raise FileExistsError(f"no free name for a file {prefix}*{suffix} in {parent}")


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON through a temporary file and an atomic rename (the file
    gets the user's umask, as any file the user writes)."""
    path = Path(path)
    fd, tmp = create_file_exclusively(path.parent, f".{path.name}.", ".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            json.dump(to_jsonable(data), handle, indent=2, allow_nan=False)
            handle.write("\n")
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def load(path: str | Path):
    """The record of a run read back from its ``result.json`` (or the run folder holding it),
    validated: a :class:`tcscframe.record.RunRecord`.

    Raises
    ------
    tcscframe.errors.ResultError
        One line naming the file and the first field at fault: the file is not JSON, a field
        is missing, unknown (misspelt) or of the wrong type, or the file was written under
        another version of the result schema.
    """
    from pydantic import ValidationError

    from .errors import ResultError
    from .record import RESULT_SCHEMA_VERSION, RunRecord

    path = Path(path)
    if path.is_dir():
        path = path / "result.json"
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ResultError(f"{path}: cannot be read: {exc.strerror or exc}") from None
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultError(f"{path}:{exc.lineno}: not JSON: {exc.msg}") from None
    version = raw.get("schema_version") if isinstance(raw, dict) else None
    if isinstance(raw, dict) and version != RESULT_SCHEMA_VERSION:
        raise ResultError(f"{path}: field schema_version: {version!r}, but this tcscframe "
                          f"reads result schema version {RESULT_SCHEMA_VERSION!r}")
    try:
        return RunRecord.model_validate(raw)
    except ValidationError as exc:
        raise ResultError(f"{path}: {validation_summary(exc)}") from None


def validation_summary(error) -> str:
    """The problems of a pydantic ``ValidationError`` in one line: ``field a.b.c: message``
    for the first two (an unknown field first: a misspelt name is an unknown field and a
    missing one, and the unknown one says what was typed) and how many more there are."""
    from . import record

    def where(problem) -> str:
        # pydantic names the member of a union it tried (SynthesisedDesign): not a field
        return ".".join(str(part) for part in problem["loc"]
                        if not isinstance(getattr(record, str(part), None), type)
                        ) or "(the whole file)"

    problems = sorted(error.errors(include_url=False),
                      key=lambda p: p["type"] != "extra_forbidden")
    shown = "; ".join(f"field {where(p)}: {p['msg']}" for p in problems[:2])
    more = f" (and {len(problems) - 2} more)" if len(problems) > 2 else ""
    return shown + more
