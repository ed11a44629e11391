"""A strict reader of PSS/E dynamics data files (``.dyr``): records, not models.

A DYR file is a list of records ``IBUS 'MODEL' ID  p1 p2 ... /``, blank separated, a record
running over as many lines as it needs and ending with ``/`` (PSS/E Program Operation Manual,
"Dynamic Simulation Data"; comments after the ``/``). This module splits the file into
:class:`DyrRecord` s with the line each starts on; which models a plant supports, and what their
parameters mean, is the plant's (a record of an unsupported model is the plant's error, with
this line).
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tcscframe.errors import ModelError


@dataclass(frozen=True)
class DyrRecord:
    """One DYR record.

    Attributes
    ----------
    file : str
    line : int
        1-based line the record starts on.
    bus : int
        ``IBUS``, the bus of the generator (or device) it belongs to.
    model : str
        Model name, upper case (``GENCLS``, ``GENROU``, ``SEXS``...).
    identifier : str
        Machine identifier ``ID`` (as in the RAW generator record).
    values : ndarray of float
        The model's parameters in the file's order, units as the model defines them.
    """

    file: str
    line: int
    bus: int
    model: str
    identifier: str
    values: np.ndarray

    @property
    def where(self) -> str:
        return f"{self.file}:{self.line}"


def read_dyr(path) -> tuple[DyrRecord, ...]:
    """The records of a DYR file (module docstring).

    Raises
    ------
    ModelError
        ``FILE:LINE`` for a record that is cut off, lacks its bus, model or identifier, or
        has a value that is not a number.
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: cannot read the DYR file ({exc})") from None
    records, tokens, start = [], [], None
    for number, text in enumerate(lines, start=1):
        body, slash, _ = text.partition("/")
        lexer = shlex.shlex(body.replace(",", " "), posix=True)
        lexer.whitespace_split, lexer.quotes = True, "'\""
        words = list(lexer)
        if words and start is None:
            start = number
        tokens += words
        if slash:
            if tokens:
                records.append(_record(path, start, tokens))
            tokens, start = [], None
    if tokens:
        raise ModelError(f"{path}:{start}: record not ended by '/' before the end of the file")
    return tuple(records)


def _record(path, line, tokens) -> DyrRecord:
    where = f"{path}:{line}"
    if len(tokens) < 3:
        raise ModelError(f"{where}: a DYR record needs IBUS 'MODEL' ID and parameters")
    try:
        bus = int(tokens[0])
    except ValueError:
        raise ModelError(f"{where}: bus {tokens[0]!r} is not an integer") from None
    try:
        values = np.array([float(t) for t in tokens[3:]], float)
    except ValueError as exc:
        raise ModelError(f"{where}: {tokens[1]} record: {exc}") from None
    return DyrRecord(str(path), line, bus, tokens[1].upper(), tokens[2], values)
