"""A strict reader for the matrix-assignment subset of MATLAB that PST case files use.

PST case files (``data16m.m``, ``datane.m``...) are MATLAB scripts, but all that a case needs
from them is a handful of numeric matrices. This module reads exactly that subset and refuses
everything else with ``FILE:LINE: message``, so that a file using a MATLAB feature we do not
evaluate is never half-read. It is not a MATLAB interpreter.

Grammar (one statement per line, a statement may span lines inside ``[...]`` or after ``...``)::

    statement  := NAME '=' value [';'] | "disp(" QUOTED ")" [';']
    value      := number | '[' rows ']' ["'"]
    rows       := row { (';' | newline) row }
    row        := number { (',' | blank) number }
    number     := [+-] (digits ['.' digits] | '.' digits) [(e|E) [+-] digits]

- ``%`` starts a comment that runs to the end of the line;
- ``...`` continues a line (the rest of that line is a comment);
- inside brackets a newline ends a row like ``;``; empty rows are skipped; every row of a
  matrix must have the same number of entries;
- ``'`` after ``]`` transposes the matrix (``ibus_con = [0 1]';``);
- ``disp('...')`` only prints in MATLAB and is skipped.

A sign directly in front of a number belongs to it (``5 -5`` is two numbers, as in MATLAB); a
sign followed by a blank is an arithmetic operator, which is refused (``5 - 5`` is one number
in MATLAB).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tcscframe.errors import ModelError

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NAME = re.compile(r"[A-Za-z]\w*")
_DISP = re.compile(r"\s*disp\s*\(\s*'[^']*'\s*\)\s*;?\s*(%.*)?$")


class CaseFileError(ModelError):
    """A case file uses something the reader does not understand: ``FILE:LINE: message``."""

    def __init__(self, file, line, message):
        self.file, self.line = str(file), line
        super().__init__(f"{file}:{line}: {message}")


@dataclass(frozen=True)
class Table:
    """One matrix of a case file.

    Attributes
    ----------
    name : str
        The MATLAB variable name (``bus``, ``mac_con``...).
    values : ndarray (rows, columns)
        A scalar assignment is a 1 x 1 table, ``[]`` a 0 x 0 one.
    line : int
        1-based line of the assignment.
    row_lines : tuple of int
        1-based line where each row starts (for error messages naming a row).
    """

    name: str
    values: np.ndarray
    line: int
    row_lines: tuple[int, ...] = field(default=())

    def row_line(self, row: int) -> int:
        return self.row_lines[row] if row < len(self.row_lines) else self.line


def _strip_comment(text: str) -> str:
    # Case files carry no strings outside disp(...), handled before this is called.
    cut = text.find("%")
    return text if cut < 0 else text[:cut]


def _tokenise_matrix(lines, first, column, file):
    """Parse ``[ ... ]`` starting at ``lines[first][column]`` (just after ``[``).

    Returns ``(rows, row_lines, last_line_index, rest_of_last_line)``.
    """
    rows, row_lines, current, current_line = [], [], [], None
    index, pos = first, column
    while index < len(lines):
        code = _strip_comment(lines[index])
        while pos < len(code):
            ch = code[pos]
            if ch in " \t,":
                pos += 1
                continue
            if code.startswith("...", pos):
                pos = len(code)  # continuation: the row goes on on the next line
                break
            if ch == ";":
                if current:
                    rows.append(current)
                    row_lines.append(current_line)
                current, pos = [], pos + 1
                continue
            if ch == "]":
                if current:
                    rows.append(current)
                    row_lines.append(current_line)
                return rows, row_lines, index, code[pos + 1:]
            match = _NUMBER.match(code, pos)
            if not match:
                raise CaseFileError(file, index + 1, f"unexpected {code[pos:].strip()[:20]!r} "
                                    "inside [...]: only numbers, blanks, commas, ';' and '...' "
                                    "are understood")
            end = match.end()
            if end < len(code) and code[end] not in " \t,;]" and not code.startswith("...", end):
                raise CaseFileError(file, index + 1, f"unexpected {code[pos:end + 1]!r}: an "
                                    "expression, not a number (arithmetic is not evaluated)")
            if not current:
                current_line = index + 1
            value = float(match.group())
            if not math.isfinite(value):  # 1e400: beyond a double, it would read as inf
                raise CaseFileError(file, index + 1, f"{match.group()!r} is not a finite "
                                    "number (beyond the largest double, about 1.8e308)")
            current.append(value)
            pos = end
        else:
            # End of a physical line without '...': inside brackets this ends the row.
            if current:
                rows.append(current)
                row_lines.append(current_line)
                current = []
        index, pos = index + 1, 0
    raise CaseFileError(file, first + 1, "'[' is never closed")


def read_case_file(path: str | Path) -> dict[str, Table]:
    """Read every matrix assignment of a PST case file.

    Returns
    -------
    dict name -> Table
        In file order; a later assignment of the same name replaces an earlier one (as MATLAB
        would), e.g. ``data16m.m`` assigns ``exc_con1`` and then ``exc_con``.

    Raises
    ------
    CaseFileError
        ``FILE:LINE: message`` for anything outside the grammar of the module docstring.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError:
        text = path.read_text(encoding="latin-1")
    except OSError as exc:
        raise ModelError(f"cannot read PST case file {path}: {exc.strerror}") from None
    return parse_case_text(text, str(path))


def parse_case_text(text: str, file: str = "<text>") -> dict[str, Table]:
    """:func:`read_case_file` on a string (``file`` names it in errors)."""
    lines = text.splitlines()
    tables: dict[str, Table] = {}
    index = 0
    while index < len(lines):
        raw = lines[index]
        if _DISP.match(raw):
            index += 1
            continue
        code = _strip_comment(raw).strip()
        if not code:
            index += 1
            continue
        name_match = _NAME.match(code)
        rest = code[name_match.end():].lstrip() if name_match else ""
        if not name_match or not rest.startswith("=") or rest.startswith("=="):
            raise CaseFileError(file, index + 1, f"not a matrix assignment: {code[:40]!r} "
                                "(only 'name = [...]', 'name = number' and disp(...) are read)")
        name = name_match.group()
        rest = rest[1:].lstrip()
        column = raw.find(rest) if rest else -1
        if rest.startswith("["):
            rows, row_lines, last, tail = _tokenise_matrix(lines, index, column + 1, file)
            tail = tail.strip()
            transpose = tail.startswith("'")
            if transpose:
                tail = tail[1:].strip()
            if tail not in ("", ";"):
                raise CaseFileError(file, last + 1, f"unexpected {tail!r} after ']'")
            widths = {len(r) for r in rows}
            if len(widths) > 1:
                expected = len(rows[0])
                bad = next(k for k, r in enumerate(rows) if len(r) != expected)
                raise CaseFileError(file, row_lines[bad], f"{name}: row {bad + 1} has "
                                    f"{len(rows[bad])} entries, row 1 has {expected}")
            values = np.array(rows, float) if rows else np.zeros((0, 0))
            if transpose:
                values, row_lines = values.T.copy(), [index + 1] * values.shape[1]
            tables[name] = Table(name, values, index + 1, tuple(row_lines))
            index = last + 1
            continue
        match = _NUMBER.fullmatch(rest.rstrip(";").strip())
        if not match:
            raise CaseFileError(file, index + 1, f"{name} = {rest[:30]!r}: only a number or "
                                "a [...] matrix can be assigned (no MATLAB expressions)")
        tables[name] = Table(name, np.array([[float(match.group())]]), index + 1,
                             (index + 1,))
        index += 1
    return tables
