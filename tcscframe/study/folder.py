"""The output folder of a study: claimed only when it cannot cost the user a file.

``tcscframe study FILE --out DIR`` writes ``study.md``, ``study.csv``, ``study.json``,
``study-ranking.png`` and one folder per combination under ``DIR/combinations/``, replacing
the combination folders of an earlier run of the same study (that is what a re-run and
``--resume`` are for). It therefore claims ``DIR`` only when ``DIR``

- does not exist or is an empty folder (it is then marked with :data:`STUDY_MARKER`), or
- carries the marker of the *same* study and holds nothing at its top level but what a study
  writes (:data:`STUDY_ENTRIES`).

Anything else — ``.``, the user's home, ``cases/``, the folder of another study, a study folder
to which the user added a file, a regular file, a symbolic link — is refused with an
:class:`~tcscframe.outdir.OutputFolderError` (exit 2, one line) before any combination runs,
and nothing in it is touched. (The run folders of ``tcscframe run`` follow the stricter rules of
:mod:`tcscframe.outdir`, with a manifest of every file.)
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..outdir import OutputFolderError, not_a_folder, read_marker

#: Marks a folder as a study folder (and names the study).
STUDY_MARKER = ".tcscframe-study.json"
_MARK = "tcscframe study folder"

#: What a study writes at the top level of its folder.
STUDY_ENTRIES = ("study.md", "study.csv", "study.json", "study-ranking.png", "combinations")


def _marked_study(folder: Path) -> str | None:
    """The study named by ``folder``'s marker, or ``None`` when it has no valid marker."""
    data = read_marker(folder / STUDY_MARKER, _MARK)
    study = None if data is None else data.get("study")
    return study if isinstance(study, str) else None


def study_folder_refusal(target: str | Path, study: str) -> str | None:
    """Why ``target`` may not receive the results of the study named ``study`` (``None``: it
    may)."""
    target = Path(os.path.abspath(target))
    try:
        if not os.path.lexists(target):
            return None
        if (reason := not_a_folder(target)) is not None:
            return reason
        entries = sorted(os.listdir(target))
        if not entries:
            return None
        marked = _marked_study(target)
        if marked is None:
            return (f"exists and is not a study folder (no {STUDY_MARKER}); nothing in it is "
                    "touched: choose a new folder")
        if marked != study:
            return (f"holds the results of study {marked!r}, not {study!r}; choose another "
                    "folder")
        foreign = [e for e in entries if not e.startswith(STUDY_MARKER)
                   and e not in STUDY_ENTRIES]
        foreign += [e for e in entries if e in STUDY_ENTRIES and (target / e).is_symlink()]
        if foreign:
            shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            return (f"holds {len(foreign)} entr{'y' if len(foreign) == 1 else 'ies'} a study "
                    f"does not write ({shown}); move them away first")
        combinations = target / "combinations"
        if combinations.exists() and not combinations.is_dir():
            return "holds a 'combinations' that is not a folder; move it away first"
    except OSError as exc:
        return f"cannot be inspected: {exc.strerror or exc}"
    return None


def claim_study_folder(target: str | Path, study: str) -> Path:
    """Check ``target`` (:func:`study_folder_refusal`), create it and mark it; return it.

    Raises
    ------
    OutputFolderError
        ``target`` is refused or cannot be created.
    """
    reason = study_folder_refusal(target, study)
    if reason is not None:
        raise OutputFolderError(f"--out {target}: {reason}")
    folder = Path(target)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        marker = folder / STUDY_MARKER
        if _marked_study(folder) is None:
            partial = folder / f"{STUDY_MARKER}.partial"
            partial.write_text(json.dumps({"written_by": _MARK, "study": study}, indent=2)
                               + "\n", encoding="utf-8")
            os.replace(partial, marker)
    except OSError as exc:
        raise OutputFolderError(f"--out {target}: cannot create the folder: "
                                f"{exc.strerror or exc}") from None
    return folder


__all__ = ["STUDY_ENTRIES", "STUDY_MARKER", "claim_study_folder", "study_folder_refusal"]
