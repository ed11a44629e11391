"""A strict reader and a writer of the SDPA sparse format (``.dat-s``), and its cvxpy form.

The format is that of SDPLIB (Borchers, "SDPLIB 1.2, a library of semidefinite programming
test problems", Optimization Methods and Software 11, 1999) and of SDPA (Fujisawa, Kojima &
Nakata, "SDPA user's manual", Tokyo Institute of Technology report B-308, 1998). A file
states SDPA's primal

    minimise  c^T x  subject to  X = sum_i F_i x_i - F_0,  X >= 0      (dual: maximise
                                                                        tr(F_0 Y), tr(F_i Y)
                                                                        = c_i, Y >= 0)

with ``F_0 .. F_m`` symmetric and block diagonal with the same blocks; a negative block size
``-k`` is a ``k x k`` diagonal block (``k`` nonnegative scalars). The file holds

1. any number of comment lines starting with ``"`` or ``*`` (only before the data);
2. ``m`` (the first number of its line; the rest of the line is ignored);
3. the number of blocks (likewise);
4. the block sizes, then the ``m`` entries of ``c`` (read as numbers across lines, each part
   ending at a line end; ``,``, ``(``, ``)``, ``{``, ``}`` are separators);
5. one line per nonzero entry ``matno blkno i j value`` (1-based block and indices, ``matno``
   0 for ``F_0``), upper triangle (a lower one is mirrored), no entry given twice.

:func:`read_sdpa` refuses anything else with a one-line :class:`SdpaFormatError` naming the
file and line; :func:`write_sdpa` writes a file it reads back exactly (``repr`` of every
float; written atomically); :func:`sdpa_to_cvxpy` poses the primal as a ``cvxpy.Problem``,
:func:`sdpa_dual_to_cvxpy` the dual (a second formulation for cross-checks); a registered
solver backend solves such a problem through the solver plugin's cvxpy adapter
(``tcscframe_solvers.cvxpy_adapter.solve_cvxpy``: the core's solver contract takes a cone
program, not a modelling layer's problem).
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

__all__ = ["SdpaFormatError", "SdpaProblem", "read_sdpa", "parse_sdpa", "write_sdpa",
           "format_sdpa", "sdpa_to_cvxpy", "sdpa_dual_to_cvxpy"]

_SEPARATORS = re.compile(r"[,(){}]")
_INTEGER = re.compile(r"[+-]?\d+\Z")
_LEADING_INTEGER = re.compile(r"[+-]?\d+(?![\d.eE])")


class SdpaFormatError(ValueError):
    """A malformed SDPA sparse file; the message is ``file:line: what is wrong``."""


@dataclass(frozen=True, eq=False)
class SdpaProblem:
    """SDPA's primal ``min c^T x  s.t.  sum_i F_i x_i - F_0 >= 0`` (dimensionless data).

    Parameters
    ----------
    c : ndarray, shape (m,)
        Objective.
    block_sizes : tuple of int
        Block sizes as in the file: ``k > 0`` a ``k x k`` symmetric block, ``-k`` a diagonal
        one.
    matrix, block, row, column : ndarray of int
        One nonzero entry each: the matrix (0 for ``F_0``, ``1..m``), the block (0-based) and
        the 0-based position, ``row <= column`` (``row == column`` in a diagonal block), no
        position twice.
    value : ndarray of float
        The entries' values.
    """

    c: np.ndarray
    block_sizes: tuple[int, ...]
    matrix: np.ndarray
    block: np.ndarray
    row: np.ndarray
    column: np.ndarray
    value: np.ndarray

    @classmethod
    def from_blocks(cls, c, block_sizes, matrices) -> SdpaProblem:
        """From dense blocks: ``matrices[i][b]`` the block ``b`` of ``F_i`` (``i = 0..m``),
        symmetric ``k x k`` (a diagonal block: ``k x k`` diagonal or its ``k`` diagonal
        entries). Exact zeros are left out."""
        c = np.asarray(c, dtype=float)
        block_sizes = tuple(int(k) for k in block_sizes)
        if len(matrices) != len(c) + 1:
            raise ValueError(f"{len(matrices)} matrices for m = {len(c)} (F_0..F_m needed)")
        entries = []
        for i, blocks in enumerate(matrices):
            for b, (size, M) in enumerate(zip(block_sizes, blocks, strict=True)):
                M = np.asarray(M, dtype=float)
                if size < 0:
                    M = np.diag(M) if M.ndim == 1 else M
                    if np.any(M != np.diag(np.diag(M))):
                        raise ValueError(f"F_{i} block {b + 1} is declared diagonal")
                if M.shape != (abs(size), abs(size)) or np.any(M != M.T):
                    raise ValueError(f"F_{i} block {b + 1} is not a symmetric {abs(size)} x "
                                     f"{abs(size)} matrix")
                rows, columns = np.nonzero(np.triu(M))
                entries.append((np.full(rows.size, i), np.full(rows.size, b), rows, columns,
                                M[rows, columns]))
        # arrays per matrix and block (tuples per entry took a minute on SDPLIB's sizes)
        parts = [np.concatenate(part) if entries else np.zeros(0) for part in zip(*entries)] \
            if entries else [np.zeros(0)] * 5
        return cls(c, block_sizes, *(part.astype(np.int64) for part in parts[:4]),
                   parts[4].astype(float))

    @property
    def m(self) -> int:
        """Number of unknowns ``x``."""
        return len(self.c)

    def block_operator(self, b: int):
        """``(A, f0)``: the block ``b`` of ``sum_i F_i x_i - F_0`` is ``A @ x - f0``, as the
        column-major ``vec`` of the ``k x k`` matrix (``A`` sparse, ``k^2 x m``) or, for a
        diagonal block, its diagonal (``k x m``)."""
        k = abs(self.block_sizes[b])
        diagonal = self.block_sizes[b] < 0
        mask = self.block == b
        mat, i, j, v = self.matrix[mask], self.row[mask], self.column[mask], self.value[mask]
        if diagonal:
            positions = i
        else:  # both triangles of the symmetric matrix
            off = i != j
            positions = np.concatenate([i + k * j, (j + k * i)[off]])
            mat, v = np.concatenate([mat, mat[off]]), np.concatenate([v, v[off]])
        size = k if diagonal else k * k
        full = sp.csc_matrix((v, (positions, mat)), shape=(size, self.m + 1))
        return full[:, 1:], np.asarray(full[:, 0].todense()).ravel()

    def min_eigenvalue(self, x) -> float:
        """The smallest eigenvalue of ``sum_i F_i x_i - F_0`` over all blocks (``>= 0``: ``x``
        is feasible), from numpy's ``eigvalsh``."""
        worst = np.inf
        for b, size in enumerate(self.block_sizes):
            A, f0 = self.block_operator(b)
            X = A @ np.asarray(x, dtype=float) - f0
            worst = min(worst, X.min() if size < 0 else
                        np.linalg.eigvalsh(X.reshape(size, size, order="F")).min())
        return float(worst)

    def dense_matrix(self, i: int, b: int) -> np.ndarray:
        """The block ``b`` of ``F_i`` as a dense ``k x k`` array (also for a diagonal block)."""
        k = abs(self.block_sizes[b])
        out = np.zeros((k, k))
        mask = (self.matrix == i) & (self.block == b)
        out[self.row[mask], self.column[mask]] = self.value[mask]
        out[self.column[mask], self.row[mask]] = self.value[mask]
        return out

    def same_data(self, other: SdpaProblem) -> bool:
        """Whether ``other`` holds exactly the same problem (entries in any order)."""
        if self.block_sizes != other.block_sizes or not np.array_equal(self.c, other.c):
            return False
        return _sorted_entries(self) == _sorted_entries(other)


def _sorted_entries(problem):
    return sorted(zip(problem.matrix.tolist(), problem.block.tolist(), problem.row.tolist(),
                      problem.column.tolist(), problem.value.tolist()))


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------
def read_sdpa(path) -> SdpaProblem:
    """Read an SDPA sparse file (format in the module docstring).

    Raises
    ------
    SdpaFormatError
        ``file:line: reason`` for the first thing wrong; OSError if the file cannot be read.
    """
    path = Path(path)
    return parse_sdpa(path.read_text(encoding="ascii", errors="replace"), str(path))


def parse_sdpa(text: str, source: str = "<string>") -> SdpaProblem:
    """:func:`read_sdpa` of a file's text; ``source`` names it in errors."""
    lines = iter(_data_lines(text, source))

    def fail(number, message):
        raise SdpaFormatError(f"{source}:{number}: {message}")

    def header(what):
        try:
            number, tokens = next(lines)
        except StopIteration:
            fail(len(text.splitlines()) + 1, f"file ends before {what}")
        # the rest of the line is ignored, also when glued on ("2=mdim")
        leading = _LEADING_INTEGER.match(" ".join(tokens))
        if tokens and not leading:
            fail(number, f"{what} must be an integer, got {tokens[0]!r}")
        value = int(leading.group()) if leading else None
        if value is None or value <= 0:
            fail(number, f"{what} must be a positive integer, got {' '.join(tokens)!r}")
        return value

    m = header("the number of constraint matrices m")
    nblocks = header("the number of blocks")
    end = len(text.splitlines())
    sizes = []
    for number, token in _numbers(lines, nblocks, "block sizes", fail, end):
        sizes.append(_integer(token, "a block size", number, fail))
        if sizes[-1] == 0:
            fail(number, f"block size {len(sizes)} is 0")
    c = np.array([_real(t, "an entry of c", n, fail)
                  for n, t in _numbers(lines, m, "entries of the objective c", fail, end)])
    entries = _entries(lines, m, sizes, fail)
    columns = list(zip(*entries)) if entries else [(), (), (), (), ()]
    integer = [np.array(column, dtype=np.int64) for column in columns[:4]]
    return SdpaProblem(c, tuple(sizes), *integer, np.array(columns[4], dtype=float))


def _entries(lines, m, sizes, fail):
    """The nonzero ``(matno, block, i, j, value)`` (0-based block and position, ``i <= j``)
    of the entry lines, each checked."""
    entries, seen = [], {}
    for number, tokens in lines:
        if len(tokens) != 5:
            fail(number, f"an entry needs 5 fields 'matno blkno i j value', got {len(tokens)}")
        matno, blkno, i, j = (_integer(t, name, number, fail) for t, name in
                              zip(tokens, ("matno", "blkno", "i", "j")))
        value = _real(tokens[4], "the value", number, fail)
        if not 0 <= matno <= m:
            fail(number, f"matno {matno} outside 0..{m}")
        if not 1 <= blkno <= len(sizes):
            fail(number, f"blkno {blkno} outside 1..{len(sizes)}")
        k = abs(sizes[blkno - 1])
        if not (1 <= i <= k and 1 <= j <= k):
            fail(number, f"position ({i}, {j}) outside block {blkno} of size {k}")
        if sizes[blkno - 1] < 0 and i != j:
            fail(number, f"off-diagonal position ({i}, {j}) in diagonal block {blkno}")
        i, j = min(i, j), max(i, j)
        key = (matno, blkno, i, j)
        if key in seen:
            fail(number, f"entry ({i}, {j}) of block {blkno} of F_{matno} given again (first "
                 f"on line {seen[key]})")
        seen[key] = number
        if value != 0.0:
            entries.append((matno, blkno - 1, i - 1, j - 1, value))
    return entries


def _data_lines(text, source):
    """``(line number, tokens)`` of the non-blank lines after the leading comments."""
    header_done = False
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped[0] in "\"*":
            if header_done:
                raise SdpaFormatError(f"{source}:{number}: a comment after the data begins "
                                      "(comments only at the top)")
            continue
        header_done = True
        yield number, _SEPARATORS.sub(" ", stripped).split()


def _numbers(lines, count, what, fail, end):
    """``count`` numbers read across lines; the last must end its line."""
    out = []
    while len(out) < count:
        try:
            number, tokens = next(lines)
        except StopIteration:
            fail(end + 1, f"file ends after {len(out)} of the {count} {what}")
        if len(out) + len(tokens) > count:
            fail(number, f"{len(out) + len(tokens)} {what} where {count} are declared")
        out.extend((number, t) for t in tokens)
    return out


def _integer(token, what, number, fail):
    if not _INTEGER.match(token):
        fail(number, f"{what} must be an integer, got {token!r}")
    return int(token)


def _real(token, what, number, fail):
    try:
        value = float(token)
    except ValueError:
        fail(number, f"{what} must be a number, got {token!r}")
    if not math.isfinite(value):
        fail(number, f"{what} must be finite, got {token!r}")
    return value


# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------
def format_sdpa(problem: SdpaProblem, comment: str | None = None) -> str:
    """The SDPA sparse text of ``problem`` (every float as its ``repr``: read back exactly)."""
    out = [f'"{line}' for line in (comment.splitlines() if comment else ())]
    out.append(f"{problem.m} =mdim")
    out.append(f"{len(problem.block_sizes)} =nblocks")
    out.append("{" + ", ".join(str(k) for k in problem.block_sizes) + "}")
    out.append(" ".join(repr(float(v)) for v in problem.c))
    order = np.lexsort((problem.column, problem.row, problem.block, problem.matrix))
    for e in order:
        out.append(f"{problem.matrix[e]} {problem.block[e] + 1} {problem.row[e] + 1} "
                   f"{problem.column[e] + 1} {float(problem.value[e])!r}")
    return "\n".join(out) + "\n"


def write_sdpa(problem: SdpaProblem, path, comment: str | None = None) -> Path:
    """Write ``problem`` to ``path`` atomically (a temporary file in the same directory, then
    renamed); ``comment`` lines go at the top. Returns the path."""
    path = Path(path)
    text = format_sdpa(problem, comment)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(handle, "w", encoding="ascii") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return path


# --------------------------------------------------------------------------------------------
# cvxpy forms
# --------------------------------------------------------------------------------------------
def sdpa_to_cvxpy(problem: SdpaProblem):
    """``(cvxpy_problem, x)``: SDPA's primal ``min c^T x  s.t.  sum_i F_i x_i - F_0 >= 0``, one
    PSD constraint per block (a diagonal block: its ``k`` entries ``>= 0``). Its optimal value
    is SDPLIB's "optimal objective value"."""
    import cvxpy as cp

    x = cp.Variable(problem.m, name="x")
    constraints = []
    for b, size in enumerate(problem.block_sizes):
        A, f0 = problem.block_operator(b)
        expression = A @ x - f0
        if size < 0:
            constraints.append(expression >= 0)
        else:
            constraints.append(cp.reshape(expression, (size, size), order="F") >> 0)
    return cp.Problem(cp.Minimize(problem.c @ x), constraints), x


def sdpa_dual_to_cvxpy(problem: SdpaProblem):
    """``(cvxpy_problem, Y)``: SDPA's dual ``max tr(F_0 Y)  s.t.  tr(F_i Y) = c_i, Y >= 0``
    posed directly on block variables (symmetric PSD ``Y_b``, a nonnegative vector for a
    diagonal block): a second formulation whose optimum equals the primal's under strong
    duality (both strictly feasible)."""
    import cvxpy as cp

    Y, vecs, psd = [], [], []
    for size in problem.block_sizes:
        if size < 0:
            Yb = cp.Variable(-size, nonneg=True)
            vecs.append(Yb)
        else:
            Yb = cp.Variable((size, size), symmetric=True)
            psd.append(Yb >> 0)
            vecs.append(cp.vec(Yb, order="F"))
        Y.append(Yb)
    traces = 0
    objective = 0
    for b, vector in enumerate(vecs):
        A, f0 = problem.block_operator(b)
        traces = traces + A.T @ vector  # tr(F_i Y_b) for every i at once
        objective = objective + f0 @ vector
    constraints = [traces == problem.c, *psd]
    return cp.Problem(cp.Maximize(objective), constraints), Y
