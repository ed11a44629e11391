"""A structured KKT solver for CVXOPT: the Schur complement of LMI problems from Kronecker
products of the factored terms ``L X R`` instead of sparse algebra over every entry.

CVXOPT's ``conelp`` accepts a user ``kktsolver`` (Andersen, Dahl & Vandenberghe, "CVXOPT user's
guide", sec. "Exploiting structure"). With only PSD blocks ``G x + s = h`` the KKT system reduces
to ``H ux = bx + G^T (W^T W)^-1 bz`` with ``H = sum_k F_k^T (V_k kron V_k) F_k`` and
``V_k = rti_k rti_k^T`` (Nesterov-Todd scaling ``W_k(U) = r_k^T U r_k``, ``rti_k = r_k^-T``).

For an unknown matrix ``X`` entering a block as ``sum_t L_t X R_t`` (our LMIs: ``P A``, ``W B
Cc``, ``G``, ``H C``... placed in the sector's 2 x 2 pattern), the entries of ``H`` are

    tr(L_t E_ab R_t V L_s E_cd R_s V) = (R_t V L_s)[b, c] * (R_s V L_t)[d, a],

so ``H`` for two unknowns is a sum over term pairs of outer products of the small matrices
``R_t V L_s``: one GEMM with ``T^2`` inner dimension and ``n^4`` outputs, ``O(T^2 n^4)`` flops,
against ``O(m^2 k^2) = O(n^6)`` for the generic formula. This is the structure the LMI Control
Toolbox exploits (Gahinet & Nemirovski 1997). Scalars (and anything without factored terms)
are handled column by column: ``H[:, j] = F^T vec(V F_j V)``.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import scipy.linalg

from .statuses import CHOLESKY_SHIFTS, regularised_cholesky


def _normalised(L, R):
    """Move the scale of ``L`` into ``R`` so that equal selector patterns compare equal."""
    flat = L.ravel()
    nonzero = np.flatnonzero(flat)
    if nonzero.size == 0:
        return None
    scale = flat[nonzero[np.argmax(np.abs(flat[nonzero]))]]
    return L / scale, R * scale


def merge_terms(terms, symmetric):
    """Group ``(L, u, R, transposed)`` terms: same ``(u, flag, L)`` -> sum of ``R``; then same
    ``(u, flag, R)`` -> sum of ``L``. ``symmetric[u]`` makes the flag irrelevant."""
    groups = {}
    for L, u, R, transposed in terms:
        flag = False if symmetric[u] else bool(transposed)
        normal = _normalised(L, R)
        if normal is None:
            continue
        L, R = normal
        key = (u, flag, L.tobytes())
        if key in groups:
            groups[key][2] = groups[key][2] + R
        else:
            groups[key] = [L, u, R, flag]
    second = {}
    for L, u, R, flag in groups.values():
        normal = _normalised(R.T, L.T)  # normalise on R now
        if normal is None:
            continue
        Rt, Lt = normal
        R, L = Rt.T, Lt.T
        key = (u, flag, R.tobytes())
        if key in second:
            second[key][0] = second[key][0] + L
        else:
            second[key] = [L, u, R, flag]
    return [tuple(v) for v in second.values()]


def _duplication(n):
    """``(first, second, diagonal)`` such that ``D^T M = M[first] + M[second]`` with the rows
    ``diagonal`` halved, for ``D`` with ``vec(X) = D svec(X)`` (our symmetric
    parametrisation: upper triangle, row-major order of ``numpy.triu_indices``): the two
    ``vec`` positions of each ``svec`` entry. Row gathers of a C-ordered ``M`` copy contiguous
    rows; the sparse product with ``D^T`` (and its transposed copy for the columns) took a
    third of the pair's time at 46 states."""
    rows, cols = np.triu_indices(n)
    return rows + cols * n, cols + rows * n, np.flatnonzero(rows == cols)


def _reduced(M, duplication, axis):
    """``D^T M`` (``axis=0``) or ``M D`` (``axis=1``), see :func:`_duplication`; ``M``
    C-ordered (gathers along contiguous rows)."""
    first, second, diagonal = duplication
    out = np.take(M, first, axis=axis)
    out += np.take(M, second, axis=axis)
    if axis == 0:
        out[diagonal] *= 0.5
    else:
        out[:, diagonal] *= 0.5
    return out


class StructuredSchur:
    """Precomputed block structure of an :class:`tcscframe.lmi.problem.LmiProblem` for the Schur
    complement ``H(V_1..V_K)``."""

    def __init__(self, problem):
        self.problem = problem
        self.m = problem.n_unknowns
        unknowns = problem.unknowns
        self.symmetric = [u.kind == "symmetric" for u in unknowns]
        self.duplication = {i: _duplication(u.shape[0]) for i, u in enumerate(unknowns)
                            if u.kind == "symmetric" and u.size > 1}
        self._buffers = {}
        c, blocks = problem.standard_form()
        self.blocks = []
        for block, (_name, k, F, _F0) in zip(problem.blocks, blocks):
            expression = block.expression
            if expression.terms is None:
                terms, opaque_units = [], None
            else:
                terms = merge_terms(expression.terms, self.symmetric)
                opaque_units = expression.opaque
            if opaque_units is None:
                opaque = np.unique(F.indices)
            else:
                opaque = np.concatenate([np.arange(unknowns[u].offset, unknowns[u].offset +
                                                   unknowns[u].size) for u in opaque_units]
                                        ) if opaque_units else np.zeros(0, int)
            groups = defaultdict(list)  # (unknown, flag) -> [(L, R)]
            for L, u, R, flag in terms:
                groups[(u, flag)].append((L, R))
            layout, L_parts, R_parts, l0, r0 = {}, [], [], 0, 0
            for key in sorted(groups):
                Ls = [L for L, _R in groups[key]]
                Rs = [R for _L, R in groups[key]]
                width, height = Ls[0].shape[1], Rs[0].shape[0]
                layout[key] = (len(Ls), slice(l0, l0 + width * len(Ls)),
                               slice(r0, r0 + height * len(Rs)), width, height)
                l0 += width * len(Ls)
                r0 += height * len(Rs)
                L_parts += Ls
                R_parts += Rs
            structured = np.setdiff1d(np.unique(F.indices), opaque)
            self.blocks.append({
                "k": k, "F": F, "FT": F.T.tocsr(), "layout": layout,
                "L": np.hstack(L_parts) if L_parts else np.zeros((k, 0)),
                "R": np.vstack(R_parts) if R_parts else np.zeros((0, k)),
                "units": sorted({u for u, _f in layout}), "opaque": opaque,
                "structured": structured, "n_terms": len(terms)})

    @property
    def term_counts(self):
        return [b["n_terms"] for b in self.blocks]

    def schur(self, V_list):
        """``H = sum_k F_k^T (V_k kron V_k) F_k`` (dense, symmetric).

        The Kronecker factors of every block are gathered first and each pair of unknowns is
        then formed by one GEMM over all blocks: per block, the GEMMs were small and the
        ``n^4`` transposed additions dominated (7x slower on the paper's stage 2).
        """
        H = np.zeros((self.m, self.m))
        unknowns = self.problem.unknowns
        factors = {}  # (u, flag_t, v, flag_s) -> (A rows, B rows, (beta, gamma, delta, alpha))
        for block, V in zip(self.blocks, V_list):
            if block["units"]:
                Q = block["R"] @ V @ block["L"]  # every R_t V L_s at once
                self._gather(factors, Q, block["layout"])
            self._opaque_columns(H, block, V)
        pairs = defaultdict(list)
        for (u, flag_t, v, flag_s), (A, B, sizes) in factors.items():
            pairs[(u, v)].append((flag_t, flag_s, np.vstack(A), np.vstack(B), sizes))
        for (u, v), products in pairs.items():
            piece = self._pair(products, unknowns[u].shape, unknowns[v].shape)
            if u in self.duplication:
                piece = _reduced(piece, self.duplication[u], axis=0)
            if v in self.duplication:
                piece = _reduced(piece, self.duplication[v], axis=1)
            ou, ov = unknowns[u].offset, unknowns[v].offset
            H[ou:ou + piece.shape[0], ov:ov + piece.shape[1]] += piece
            if u != v:
                H[ov:ov + piece.shape[1], ou:ou + piece.shape[0]] += piece.T
        return H

    @staticmethod
    def _gather(factors, Q, layout):
        """Append this block's ``A[t, s, beta, gamma] = (R_t V L_s)`` and ``B[t, s, delta,
        alpha] = (R_s V L_t)`` for every pair ``u <= v`` of its unknowns (and flags)."""
        for (u, flag_t), (Tu, lu, rsl_u, na, nb) in layout.items():
            for (v, flag_s), (Tv, lv, rsl_v, ng, nd) in layout.items():
                if v < u:
                    continue
                A = Q[rsl_u, lv].reshape(Tu, nb, Tv, ng).transpose(0, 2, 1, 3)
                B = Q[rsl_v, lu].reshape(Tv, nd, Tu, na).transpose(2, 0, 1, 3)
                rows, columns, _sizes = factors.setdefault((u, flag_t, v, flag_s),
                                                           ([], [], (nb, ng, nd, na)))
                rows.append(A.reshape(Tu * Tv, nb * ng))
                columns.append(B.reshape(Tu * Tv, nd * na))

    def _buffer(self, name, shape):
        """A scratch array kept between iterations (the ``n^4`` arrays of :meth:`_pair`: fresh
        ones cost page faults on every Schur complement)."""
        key = (name, shape)
        if key not in self._buffers:
            self._buffers[key] = np.empty(shape)
        return self._buffers[key]

    def _pair(self, products, shape_u, shape_v):
        """``H_uv[(a,b), (c,d)]`` for column-major parameter indices of ``X_u`` and ``X_v``,
        returned C-ordered over ``(b, a), (d, c)`` (a scratch buffer: use before the next
        call)."""
        ru, cu = shape_u
        rv, cv = shape_v
        total = self._buffer("total", (cu, ru, cv, rv))
        for index, (flag_t, flag_s, A, B, sizes) in enumerate(products):
            K = self._buffer("K", (A.shape[1], B.shape[1]))
            np.matmul(A.T, B, out=K)
            K = K.reshape(sizes)  # [beta, gamma, delta, alpha]
            # to [b, a, d, c]: (alpha, beta) = (a, b) or (b, a) when transposed
            first = (0, 3) if not flag_t else (3, 0)
            second = (2, 1) if not flag_s else (1, 2)
            if index == 0:
                np.copyto(total, K.transpose(first + second))
            else:
                total += K.transpose(first + second)
        return total.reshape(ru * cu, rv * cv)

    @staticmethod
    def _opaque_columns(H, block, V):
        k, F, FT = block["k"], block["F"], block["FT"]
        structured = block["structured"]
        for j in block["opaque"]:
            column = F[:, j].toarray().reshape(k, k, order="F")
            Y = V @ column @ V
            values = FT @ Y.ravel(order="F")
            H[:, j] += values
            H[j, structured] += values[structured]


#: Shifted factorisations allowed per solve. On the 23-state stand-in a shifted CVXOPT did not
#: recover but wandered (primal residual growing) to its iteration limit, 4x the time of
#: stopping: past this budget the solve stops as singular, with its last point.
SHIFTED_FACTORISATIONS = 3


def _regularised_cholesky(matrix, budget):
    """``(factor, lower)`` of ``matrix`` for ``scipy.linalg.cho_solve``, shifted by the one
    table (:data:`.statuses.CHOLESKY_SHIFTS`: on the paper's stage 2 with a trace objective
    CVXOPT stopped one iteration short of its tolerances, "singular KKT matrix", and, shifted,
    ended "optimal" one iteration later) while ``budget[0] > 0``."""
    shifts = CHOLESKY_SHIFTS if budget[0] > 0 else CHOLESKY_SHIFTS[:1]
    try:
        factor, shift = regularised_cholesky(matrix, shifts)
    except ArithmeticError as exc:
        raise ArithmeticError(f"singular KKT matrix (structured, after "
                              f"{SHIFTED_FACTORISATIONS} shifted factorisations): {exc}") from exc
    budget[0] -= 1 if shift else 0
    return factor, True


def structured_kktsolver(schur: StructuredSchur, F_stack, sizes):
    """A ``kktsolver`` for ``cvxopt.solvers.conelp`` with ``dims = {'l': 0, 'q': [], 's':
    sizes}`` and no equality constraints. ``F_stack`` is the sparse ``G``."""
    import cvxopt

    offsets = np.concatenate([[0], np.cumsum([k * k for k in sizes])])
    budget = [SHIFTED_FACTORISATIONS]

    def factor(W):
        rti = [np.array(r) for r in W["rti"]]
        V_list = [r @ r.T for r in rti]
        H = schur.schur(V_list)
        # Jacobi equilibration before Cholesky: the normal equations square the conditioning
        # and without it CVXOPT stalled near the optimum where its QR-based solver did not
        diagonal = np.sqrt(np.maximum(np.diag(H), np.finfo(float).tiny))
        equilibrated = H / diagonal[:, None] / diagonal[None, :]
        cholesky = _regularised_cholesky(equilibrated, budget)

        def solve(x, y, z):
            bx = np.array(x).ravel()
            bz = np.array(z).ravel()
            blocks = []
            rhs = bx.copy()
            for i, k in enumerate(sizes):
                U = bz[offsets[i]:offsets[i + 1]].reshape(k, k, order="F")
                U = np.tril(U) + np.tril(U, -1).T
                blocks.append(U)
                rhs += schur.blocks[i]["FT"] @ (V_list[i] @ U @ V_list[i]).ravel(order="F")
            ux = scipy.linalg.cho_solve(cholesky, rhs / diagonal, check_finite=False) / diagonal
            Gx = F_stack @ ux
            out = np.empty_like(bz)
            for i, k in enumerate(sizes):
                residual = Gx[offsets[i]:offsets[i + 1]].reshape(k, k, order="F") - blocks[i]
                out[offsets[i]:offsets[i + 1]] = (rti[i].T @ residual @ rti[i]).ravel(order="F")
            x[:] = cvxopt.matrix(ux)
            z[:] = cvxopt.matrix(out)

        return solve

    return factor

