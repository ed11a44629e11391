"""The output folder of a study: the same rule as a run folder, for every file in it.

``tcscframe study FILE --out DIR`` writes ``study.md``, ``study.csv``, ``study.json`` and
``study-ranking.png`` at the top of ``DIR``, and one folder per combination under
``DIR/combinations/``. Nothing is ever replaced or deleted that the study did not write:

- ``DIR`` is claimed when it is absent, empty, or carries the marker (:data:`STUDY_MARKER`) of
  the *same* study. The marker lists every top-level file the study wrote with its SHA-256
  (like the manifest of a run folder, :mod:`tcscframe.outdir`).
- Every combination folder is a run folder: written through
  :func:`tcscframe.outdir.output_folder`, with its own manifest, and replaced by a re-run only
  under the rules of :func:`tcscframe.outdir.refusal` (a file you added blocks it, even with
  ``force``; an edited file or another experiment's folder needs ``force``).
- ``combinations/`` holds only combination folders; hidden entries (what a killed run leaves,
  ``.NAME.partial-*``) are never touched.

Anything else — ``.``, the user's home, another study's folder, a file added anywhere in the
tree, a regular file or a symbolic link — is refused with an
:class:`~tcscframe.outdir.OutputFolderError` (exit 2, one line naming the entry) before any
combination runs, and nothing in it changes.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Mapping

from ..outdir import OutputFolderError, not_a_folder, read_manifest, read_marker, refusal

#: Marks a folder as a study folder (names the study and lists its top-level files).
STUDY_MARKER = ".tcscframe-study.json"
_MARK = "tcscframe study folder"

#: What a study writes at the top level of its folder (besides the marker).
STUDY_FILES = ("study.md", "study.csv", "study.json", "study-ranking.png")
COMBINATIONS = "combinations"
_STAGING = ".study.partial-"
STUDY_ENTRIES = STUDY_FILES + (COMBINATIONS,)


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _marker(folder: Path) -> dict | None:
    """The marker of a study folder: ``{"study": NAME, "files": {name: [sha256, ...]}}``."""
    data = read_marker(folder / STUDY_MARKER, _MARK)
    if data is None or not isinstance(data.get("study"), str):
        return None
    files = data.get("files", {})
    if not isinstance(files, dict) or not all(
            isinstance(v, list) and all(isinstance(s, str) for s in v) for v in files.values()):
        return None
    return {"study": data["study"], "files": files}


def _write_marker(folder: Path, study: str, files: Mapping[str, list[str]]) -> None:
    partial = folder / f"{STUDY_MARKER}.partial"
    partial.write_text(json.dumps({"written_by": _MARK, "study": study, "files": dict(files)},
                                  indent=2) + "\n", encoding="utf-8")
    os.replace(partial, folder / STUDY_MARKER)


def _shown(names: list[str]) -> str:
    return ", ".join(names[:3]) + (", ..." if len(names) > 3 else "")


def _top_level_refusal(target: Path, marker: dict) -> str | None:
    foreign, edited = [], []
    for entry in sorted(os.listdir(target)):
        path = target / entry
        if entry == STUDY_MARKER or entry.startswith((_STAGING, f"{STUDY_MARKER}.partial")):
            continue  # ours, or a killed run's staging: never touched, never in the way
        if entry == COMBINATIONS and path.is_dir() and not path.is_symlink():
            continue
        if entry not in marker["files"] or path.is_symlink() or not path.is_file():
            foreign.append(entry)
        elif _digest(path) not in marker["files"][entry]:
            edited.append(entry)
    if foreign:
        return (f"holds {len(foreign)} entr{'y' if len(foreign) == 1 else 'ies'} the study did "
                f"not write ({_shown(foreign)}); move them away first")
    if edited:
        return (f"has files changed since the study wrote them ({_shown(edited)}); move them "
                "away first")
    return None


def _combinations_refusal(folder: Path, labels: Mapping[str, str], force: bool) -> str | None:
    """Why a combination folder (or anything else in ``combinations/``) blocks the run."""
    for entry in sorted(os.listdir(folder)):
        if entry.startswith("."):
            continue  # a killed run's staging: never touched, never in the way
        path = folder / entry
        where = f"{COMBINATIONS}/{entry}"
        if entry in labels:
            reason = refusal(path, labels[entry], force)
            if reason is not None:
                return f"{where} {reason}"
            continue
        # a combination folder of an earlier version of the study: kept as it is
        if not path.is_symlink() and path.is_dir() and read_manifest(path) is not None and \
                refusal(path, "", force=True) is None:
            continue
        return (f"{where} was not written by the study; nothing in the folder is touched: "
                "move it away first")
    return None


def study_folder_refusal(target: str | Path, study: str,
                         labels: Mapping[str, str] | None = None,
                         force: bool = False) -> str | None:
    """Why ``target`` may not receive the results of the study named ``study`` (``None``: it
    may). ``labels`` maps each combination folder's name to the experiment name its manifest
    must carry (:func:`combination_label`)."""
    target = Path(os.path.abspath(target))
    try:
        if not os.path.lexists(target):
            return None
        if (reason := not_a_folder(target)) is not None:
            return reason
        if not os.listdir(target):
            return None
        marker = _marker(target)
        if marker is None:
            return (f"exists and is not a study folder (no {STUDY_MARKER}); nothing in it is "
                    "touched: choose a new folder")
        if marker["study"] != study:
            return (f"holds the results of study {marker['study']!r}, not {study!r}; choose "
                    "another folder")
        if (reason := _top_level_refusal(target, marker)) is not None:
            return reason
        combinations = target / COMBINATIONS
        if combinations.is_dir():
            return _combinations_refusal(combinations, labels or {}, force)
    except OSError as exc:
        return f"cannot be inspected: {exc.strerror or exc}"
    return None


def combination_label(study: str, combination_id: str) -> str:
    """The experiment name in a combination folder's manifest."""
    return f"study {study}: {combination_id}"


def claim_study_folder(target: str | Path, study: str,
                       labels: Mapping[str, str] | None = None, force: bool = False) -> Path:
    """Check ``target`` (:func:`study_folder_refusal`), create it and mark it; return it.

    Raises
    ------
    OutputFolderError
        ``target`` is refused or cannot be created.
    """
    reason = study_folder_refusal(target, study, labels, force)
    if reason is not None:
        raise OutputFolderError(f"--out {target}: {reason}")
    folder = Path(target)
    try:
        (folder / COMBINATIONS).mkdir(parents=True, exist_ok=True)
        if _marker(folder) is None:
            _write_marker(folder, study, {})
    except OSError as exc:
        raise OutputFolderError(f"--out {target}: cannot create the folder: "
                                f"{exc.strerror or exc}") from None
    return folder


def write_study_files(folder: Path, study: str, write) -> None:
    """Write the top-level files: ``write(staging)`` creates them in a hidden staging folder,
    then each is moved into place. The marker lists the old and the new digest while they are
    moved (so a run killed in between leaves a folder that is still the study's), the new ones
    after.

    Raises
    ------
    OutputFolderError
        A file the study did not write appeared at the top level during the run (it is kept),
        or the files cannot be written.
    """
    folder = Path(folder)
    try:
        staging = Path(tempfile.mkdtemp(dir=folder, prefix=_STAGING))
    except OSError as exc:
        raise OutputFolderError(f"--out {folder}: cannot write the tables: "
                                f"{exc.strerror or exc}") from None
    try:
        write(staging)
        marker = _marker(folder)
        reason = None if marker is None else _top_level_refusal(folder, marker)
        if marker is None or marker["study"] != study:
            reason = f"is no longer the folder of study {study!r}"
        if reason is not None:
            raise OutputFolderError(f"--out {folder}: {reason}; the tables were not written")
        new = {p.name: _digest(p) for p in staging.iterdir() if p.name in STUDY_FILES}
        both = {name: sorted(set(marker["files"].get(name, [])) | {digest})
                for name, digest in new.items()}
        _write_marker(folder, study, both)
        for name in new:
            os.replace(staging / name, folder / name)
        _write_marker(folder, study, {name: [digest] for name, digest in new.items()})
    except OSError as exc:
        raise OutputFolderError(f"--out {folder}: cannot write the tables: "
                                f"{exc.strerror or exc}") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)


__all__ = ["STUDY_ENTRIES", "STUDY_FILES", "STUDY_MARKER", "claim_study_folder",
           "combination_label", "study_folder_refusal", "write_study_files"]
