"""Output folders that never cost the user a file.

``tcscframe run --out DIR`` writes into a fresh staging folder beside ``DIR`` and moves it into
place only when the run succeeded, and only when ``DIR``

- does not exist, or is an empty folder, or
- is a folder that tcscframe itself wrote: it holds a manifest (:data:`MANIFEST`) naming the
  experiment and every file written with its size and SHA-256, and nothing else.

A tcscframe folder of *another* experiment, or one whose files were edited since, is replaced
only with ``force=True``. Anything else (a regular file, a symbolic link, a folder with files
tcscframe did not write: the user's home, ``.``, ``cases/``) is refused with an
:class:`OutputFolderError` even with ``force``. When an old result is replaced, only the files
its manifest lists are deleted; should anything else have appeared meanwhile, the old folder
is kept under a hidden name and the fact is reported, never removed.

The guarantees are listed, each with the test that holds it, in ``docs/guarantees.md``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import shutil
from pathlib import Path

from .errors import TcscframeError
from .results import make_folder, unique_name

#: Name of the manifest that marks a folder as written by tcscframe.
MANIFEST = ".tcscframe-manifest.json"
_MARK = "tcscframe output folder"


class OutputFolderError(TcscframeError):
    """The output folder cannot be written, or writing it could lose files of the user's."""

    exit_code = 2


class OutputWriteError(OutputFolderError):
    """Writing a result failed (a full disk, a read-only file system, a permission)."""


@contextlib.contextmanager
def writing_results(folder: str | Path):
    """Turn an :class:`OSError` raised while writing into ``folder`` (ENOSPC, EACCES, EROFS,
    EDQUOT...) into one line naming the file and the cause, instead of a traceback."""
    try:
        yield
    except OSError as exc:
        name = exc.filename
        if name is not None:
            with contextlib.suppress(ValueError, TypeError):
                name = Path(os.fsdecode(name)).relative_to(folder).as_posix()
        where = f" {name}" if name else ""
        raise OutputWriteError(f"cannot write{where}: {exc.strerror or exc}") from None


def _digest(path: Path) -> str:
    sha = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            sha.update(block)
    return sha.hexdigest()


def _tree(folder: Path) -> list[str]:
    """Every entry below ``folder`` (files, links, folders), as POSIX paths relative to it,
    without following symbolic links."""
    entries = []
    for root, dirs, files in os.walk(folder, followlinks=False):
        for name in dirs + files:
            entries.append(Path(root, name).relative_to(folder).as_posix())
    return sorted(entries)


def read_marker(path: Path, mark: str) -> dict | None:
    """The JSON object in ``path`` when it is a regular file (not a symbolic link) whose
    ``written_by`` is ``mark``; ``None`` otherwise (absent, unreadable, someone else's)."""
    try:
        if path.is_symlink() or not path.is_file():
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("written_by") == mark else None


def read_manifest(folder: Path) -> dict | None:
    """The manifest of a tcscframe output folder, or ``None`` when ``folder`` has none (or an
    unreadable one: then it is not known to be ours)."""
    data = read_marker(Path(folder) / MANIFEST, _MARK)
    if data is None:
        return None
    files = data.get("files")
    if not isinstance(files, dict) or not all(
            isinstance(k, str) and isinstance(v, dict) for k, v in files.items()):
        return None
    return data


def _write_manifest(folder: Path, experiment: str) -> None:
    from . import __version__

    files = {}
    for relative in _tree(folder):
        path = folder / relative
        if path.is_file() and not path.is_symlink():
            files[relative] = {"bytes": path.stat().st_size, "sha256": _digest(path)}
    manifest = {"written_by": _MARK, "tcscframe": __version__, "experiment": experiment,
                "files": files}
    (folder / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")


def not_a_folder(target: Path) -> str | None:
    """Why an existing ``target`` cannot be an output folder at all (a symbolic link, a file),
    or ``None`` for a real folder."""
    if target.is_symlink():
        return "is a symbolic link; tcscframe writes only folders it created"
    if not target.is_dir():
        return "exists and is not a folder"
    return None


def refusal(target: str | Path, experiment: str, force: bool = False) -> str | None:
    """Why ``target`` may not receive the results of ``experiment`` (``None``: it may)."""
    target = Path(os.path.abspath(target))
    try:
        if not os.path.lexists(target):
            return None
        if (reason := not_a_folder(target)) is not None:
            return reason
        entries = _tree(target)
        if not entries:
            return None
        manifest = read_manifest(target)
        if manifest is None:
            return (f"exists and was not written by tcscframe (no {MANIFEST}); nothing in it "
                    f"is touched: choose a new folder")
        listed = manifest["files"]
        foreign = _foreign(target, entries, listed)
        if foreign:
            shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            return (f"holds {len(foreign)} file(s) tcscframe did not write ({shown}); move "
                    f"them away first (even --force never removes them)")
        if force:
            return None
        if manifest.get("experiment") != experiment:
            return (f"holds the results of experiment {manifest.get('experiment')!r}, not "
                    f"{experiment!r}; use --force to replace them")
        edited = [name for name, info in listed.items()
                  if not (target / name).is_file() or (target / name).stat().st_size
                  != info.get("bytes") or _digest(target / name) != info.get("sha256")]
        if edited:
            shown = ", ".join(sorted(edited)[:3]) + (", ..." if len(edited) > 3 else "")
            return (f"has files changed since tcscframe wrote them ({shown}); use --force to "
                    f"replace them")
    except OSError as exc:
        return f"cannot be inspected: {exc.strerror or exc}"
    return None


def _foreign(target: Path, entries, listed) -> list[str]:
    """Entries tcscframe did not write: not in the manifest, or no longer a regular file.
    Folders are implied by the files in them."""
    foreign = []
    for entry in entries:
        path = target / entry
        if entry == MANIFEST or (path.is_dir() and not path.is_symlink()):
            continue
        if entry not in listed or path.is_symlink():
            foreign.append(entry)
    return foreign


def check_output_folder(target: str | Path, experiment: str, force: bool = False) -> None:
    """Raise :class:`OutputFolderError` now (before any work) when ``target`` is refused."""
    reason = refusal(target, experiment, force)
    if reason is not None:
        raise OutputFolderError(f"--out {target}: {reason}")


def _remove_old(old: Path, manifest: dict) -> str | None:
    """Delete exactly the files the old manifest lists, then the folders left empty. Returns a
    warning when something else was there (the old folder is then kept)."""
    for name in list(manifest["files"]) + [MANIFEST]:
        with contextlib.suppress(FileNotFoundError, IsADirectoryError, NotADirectoryError):
            (old / name).unlink()
    for folder in sorted((old / e for e in _tree(old)), key=lambda p: -len(p.parts)):
        with contextlib.suppress(OSError):
            if folder.is_dir() and not folder.is_symlink():
                folder.rmdir()
    try:
        old.rmdir()
    except OSError:
        return f"kept {old}: it holds files tcscframe did not write"
    return None


@contextlib.contextmanager
def output_folder(target: str | Path, experiment: str, force: bool = False, warn=None):
    """Yield a staging folder that becomes ``target`` when the block succeeds.

    On any exception (``KeyboardInterrupt`` and SIGTERM included) the staging folder is removed
    and ``target`` is left as it was. ``warn`` receives a line when an old folder had to be kept.

    Raises
    ------
    OutputFolderError
        ``target`` is refused (see the module docstring) or cannot be created (permissions, a
        regular file on the path, a read-only or pseudo file system), or the block raised an
        :class:`OutputWriteError` (see :func:`writing_results`).
    """
    given = target
    target = Path(os.path.abspath(target))
    check_output_folder(given, experiment, force)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        staging = make_folder(target.parent, f".{target.name}.partial-")
    except OSError as exc:
        raise OutputFolderError(f"--out {given}: cannot create the folder: "
                                f"{exc.strerror or exc}") from None
    logging.getLogger("tcscframe").debug("writing into the staging folder %s", staging)
    try:
        try:
            yield staging
            with writing_results(staging):
                _write_manifest(staging, experiment)
        except OutputWriteError as exc:
            raise OutputFolderError(f"--out {given}: {exc}; nothing was changed") from None
        _commit(staging, target, given, experiment, force, warn)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _commit(staging: Path, target: Path, given, experiment: str, force: bool, warn) -> None:
    check_output_folder(given, experiment, force)  # the target may have changed during the run
    try:
        if os.path.lexists(target) and _tree(target):
            manifest = read_manifest(target) or {"files": {}}
            old = unique_name(target.parent, f".{target.name}.old-")
            os.rename(target, old)
            os.rename(staging, target)
            message = _remove_old(old, manifest)
            if message and warn is not None:
                warn(message)
        else:
            # rename() replaces an empty folder and refuses a non-empty one: nothing is lost
            # even when the folder appeared after the check above
            os.rename(staging, target)
    except OSError as exc:
        raise OutputFolderError(f"--out {given}: cannot move the results into place: "
                                f"{exc.strerror or exc}") from None
