"""The verification LMI in closed-loop modal coordinates, with a structured Lyapunov matrix.

At the scale of real grids (a 120-state plant and a 10-state controller: a closed loop of 130
states) the quadratic D-stability LMI of :mod:`tcscframe.analysis.verification` has a dense Lyapunov
matrix of ``130 * 131 / 2 = 8515`` unknowns. An interior-point method then factors a dense
8515 x 8515 Schur complement at every iteration (``m^3 / 3 = 2e11`` flops) after forming it from
``n^4`` terms: minutes and gigabytes on this machine (``docs/scaling.md``).

Two remedies, combined here:

- **Conditioning.** In the real modal coordinates of the mean closed loop ``M_bar = T Lambda
  T^-1`` (``Lambda`` block diagonal with ``[[sigma, omega], [-omega, sigma]]`` per complex pair,
  scipy's ``cdf2rdf``), every vertex is ``T^-1 M_i T = Lambda + Delta_i`` with a small
  ``Delta_i``. For one model (``Delta = 0``) the block-diagonal ``X = I`` is already a
  certificate whenever the eigenvalues lie in the region, since each 2 x 2 block is normal;
  diagonal balancing (:mod:`tcscframe.lti.scaling`) only equilibrates rows and columns and leaves a
  non-normal matrix whose Lyapunov matrices span many decades.
- **Structure.** The Lyapunov matrix is restricted to ``X_m = blkdiag(X_S, X_1, X_2, ...)``:
  a full block on the *critical* modes ``S`` (the least damped, where the coupling by
  ``Delta_i`` matters) and one 2 x 2 (or 1 x 1) block per other mode. The LMI keeps its meaning
  (any ``X > 0`` that satisfies every vertex's block certifies the hull, Chilali & Gahinet 1996)
  and only becomes more conservative; the unknowns drop from ``N(N+1)/2`` to
  ``|S|(|S|+1)/2 + 3 (pairs) + (real modes)``. ``full_block`` = all states gives the dense LMI in
  modal coordinates.

The certificate is ``X = T X_m T^T``, checked by eigenvalues in the original coordinates
(:func:`tcscframe.lmi.regions.region_certificate_margins`); the same blocks are also checked in the
modal coordinates, where they are well conditioned, and a certificate that passes only there
is reported as such (with the condition number of ``T``), never silently.

References
----------
M. Chilali, P. Gahinet, "H-infinity design with pole placement constraints: an LMI approach",
IEEE Trans. Automatic Control 41(3), 1996.
P. Gahinet, A. Nemirovski, "The projective method for solving linear matrix inequalities",
Mathematical Programming 77 (1997) 163-190 (structure of Lyapunov-type LMIs).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import scipy.linalg as sla

from ..lmi.problem import LmiProblem, bmat, solve_lmi, symmetrise
from ..lmi.regions import (block_margins, certificate_check, condition_number, region_blocks,
                           region_certificate_margins)
from ..lti.scaling import time_scale
from ..types import Certificate, Specification, damping_ratio
from .certificates import best_margin_note, solve_note

#: Names of the structures offered by :func:`modal_certificate`.
STRUCTURES = ("blocks", "full")


@dataclass(frozen=True)
class ModalBasis:
    """Real modal coordinates ``x = T z`` of a matrix: ``T^-1 M T`` is block diagonal.

    ``groups`` lists the coordinate indices of each mode (two for a complex pair, one for a
    real eigenvalue), ``eigenvalues`` one eigenvalue per group (``Im >= 0``).
    """

    T: np.ndarray
    T_inv: np.ndarray
    groups: tuple[tuple[int, ...], ...]
    eigenvalues: np.ndarray

    @property
    def condition(self) -> float:
        return float(np.linalg.cond(self.T))


#: Eigenvalues closer than this (relative to the largest) whose eigenvectors are parallel to
#: within :data:`PARALLEL` are one defective eigenvalue split by rounding: a Jordan block of
#: size k (e.g. two identical lead-lag stages in series) becomes k eigenvalues about
#: ``eps^(1/k) |M|`` apart with almost the same eigenvector, and no eigenvector basis exists.
CLUSTER_TOLERANCE = 1e-3
PARALLEL = 1 - 1e-6


def real_modal_basis(M: np.ndarray) -> ModalBasis:
    """Real block-diagonalising coordinates of ``M`` (eigenvectors of unit norm; the phase of
    each complex one makes its real and imaginary parts orthogonal, which minimises the
    condition of its 2 x 2 block of ``T``).

    A defective ``M`` (or one within rounding of it) has no eigenvector basis; then each
    cluster of nearly equal eigenvalues gets one block spanned by an orthonormal basis of its
    invariant subspace (a sorted real Schur form, Golub & Van Loan 2013, sec. 7.6), and its
    group's eigenvalue is the cluster's least damped one. A diagonalisable ``M`` keeps its
    eigenvector basis, however ill-conditioned.

    Raises
    ------
    numpy.linalg.LinAlgError
        When not even clustered blocks give an invertible ``T``.
    """
    M = np.asarray(M, float)
    eigenvalues, vectors = np.linalg.eig(M)
    scale = max(float(np.max(np.abs(eigenvalues))), 1e-300) if eigenvalues.size else 1.0
    tolerance = CLUSTER_TOLERANCE * scale
    basis = None
    if not _defective(eigenvalues, vectors, tolerance):
        basis = _eigenvector_basis(eigenvalues, vectors, scale)
    if basis is None:
        basis = _clustered_basis(M, eigenvalues, tolerance)
    if basis is None:
        raise np.linalg.LinAlgError(
            "no real modal basis: repeated eigenvalues whose invariant subspaces cannot be "
            "separated in working precision")
    return basis


def _defective(eigenvalues, vectors, tolerance) -> bool:
    """Whether two eigenvalues (a complex one and its own conjugate included) are within
    ``tolerance`` with parallel eigenvectors."""
    unit = vectors / np.linalg.norm(vectors, axis=0)
    for i in range(len(eigenvalues)):
        near = np.abs(eigenvalues - eigenvalues[i]) <= tolerance
        near[: i + 1] = False
        if np.any(np.abs(unit[:, near].conj().T @ unit[:, i]) >= PARALLEL):
            return True
        if 0 < abs(eigenvalues[i].imag) <= tolerance and \
                abs(unit[:, i] @ unit[:, i]) >= PARALLEL:  # v and conj(v) parallel
            return True
    return False


def _eigenvector_basis(eigenvalues, vectors, scale) -> ModalBasis | None:
    columns, groups, values = [], [], []
    used = np.zeros(len(eigenvalues), bool)
    for k in range(len(eigenvalues)):
        if used[k]:
            continue
        lam, v = eigenvalues[k], vectors[:, k]
        if abs(lam.imag) <= 1e-12 * scale:
            used[k] = True
            groups.append((len(columns),))
            columns.append(np.real(v) / np.linalg.norm(np.real(v)))
            values.append(complex(lam.real, 0.0))
            continue
        distance = np.abs(eigenvalues - np.conj(lam))
        distance[used] = np.inf
        distance[k] = np.inf
        used[k] = used[int(np.argmin(distance))] = True
        if lam.imag < 0:
            lam, v = np.conj(lam), np.conj(v)
        v = v * np.exp(-0.5j * np.angle(v @ v))
        v = v / np.linalg.norm(v)
        groups.append((len(columns), len(columns) + 1))
        # M (a + jb) = (s + jw)(a + jb)  =>  M [a, b] = [a, b] [[s, w], [-w, s]]
        columns += [np.real(v), np.imag(v)]
        values.append(lam)
    T = np.column_stack(columns)
    if np.linalg.cond(T) > 1 / np.finfo(float).eps:
        return None
    return ModalBasis(T, np.linalg.inv(T), tuple(groups), np.array(values))


def _clusters(eigenvalues: np.ndarray, tolerance: float) -> list[np.ndarray]:
    """Eigenvalues joined (transitively) when closer than ``tolerance``, each cluster closed
    under conjugation; the clusters as arrays of eigenvalues."""
    n = len(eigenvalues)
    label = np.arange(n)
    for i in range(n):
        for j in range(i + 1, n):
            if abs(eigenvalues[i] - eigenvalues[j]) <= tolerance or \
                    abs(eigenvalues[i] - np.conj(eigenvalues[j])) <= tolerance:
                label[label == label[j]] = label[i]
    return [eigenvalues[label == k] for k in np.unique(label)]


def _clustered_basis(M, eigenvalues, tolerance) -> ModalBasis | None:
    columns, groups, values = [], [], []
    for cluster in _clusters(eigenvalues, tolerance):
        def member(re, im, cluster=cluster):
            return bool(np.min(np.abs(cluster - complex(re, im))) <= tolerance)

        _schur, Z, size = sla.schur(M, output="real", sort=member)
        if size != cluster.size:  # the Schur form's eigenvalues fell outside the tolerance
            return None
        groups.append(tuple(range(len(columns), len(columns) + size)))
        columns += list(Z[:, :size].T)
        upper = cluster[cluster.imag >= 0]
        value = complex(upper[np.argmin(damping_ratio(upper))])
        values.append(complex(value.real, 0.0) if abs(value.imag) <= tolerance else value)
    T = np.column_stack(columns)
    if np.linalg.cond(T) > 1 / np.finfo(float).eps:
        return None
    return ModalBasis(T, np.linalg.inv(T), tuple(groups), np.array(values))


def critical_groups(basis: ModalBasis, matrices: Mapping[str, np.ndarray],
                    specification: Specification, full_block: int) -> list[int]:
    """Indices of the groups that get the full block: the modes nearest the boundary of the
    specification's region (:meth:`Specification.region_margin`, worst over the vertices,
    matched to the mean's modes by the modal coordinates' diagonal blocks) until
    ``full_block`` coordinates are taken. With a damping ratio alone these are the least
    damped modes; a decay-rate strip or a disk makes the slow or the fast modes critical."""
    worst = np.full(len(basis.groups), np.inf)
    for M in matrices.values():
        modal = basis.T_inv @ M @ basis.T
        for g, idx in enumerate(basis.groups):
            worst[g] = min(worst[g], specification.region_margin(
                np.linalg.eigvals(modal[np.ix_(idx, idx)])))
    chosen, size = [], 0
    for g in np.argsort(worst, kind="stable"):
        width = len(basis.groups[g])
        if size + width > full_block:
            break
        chosen.append(int(g))
        size += width
    return sorted(chosen)


def modal_certificate(matrices: Mapping[str, np.ndarray], specification: Specification,
                      backend, *, structure: str = "blocks", full_block: int = 30,
                      margin: float = 1e-6, bound: float = 1e4) -> Certificate:
    """Quadratic D-stability of the state matrices ``matrices`` in modal coordinates.

    Parameters
    ----------
    matrices : mapping str -> ndarray
        Closed-loop state matrices of the vertices.
    specification : Specification
    backend : SolverBackend
    structure : {"blocks", "full"}
        ``"blocks"``: full block on ``full_block`` critical coordinates, 2 x 2 / 1 x 1 blocks on
        the others; ``"full"``: a dense Lyapunov matrix (the generic LMI, conditioned).
    full_block : int
    margin, bound : float
        As in :func:`tcscframe.analysis.certificates.quadratic_certificate`: every region
        block ``<= -margin I`` with ``I <= X_m <= bound I``; certified when the blocks check
        out by eigenvalues (:func:`tcscframe.lmi.regions.certificate_check`) in the original
        or, within the rounding of ``T``, the modal coordinates, whatever the solver's status.

    Returns
    -------
    Certificate
        ``condition`` is ``"quadratic-d-stability (modal, <structure>)"``; ``lyapunov["X"]`` is
        in the original coordinates; ``condition_numbers`` include that of ``T``.
    """
    if structure not in STRUCTURES:
        raise ValueError(f"structure must be one of {STRUCTURES}")
    start = time.perf_counter()
    names = list(matrices)
    mean = sum(np.asarray(matrices[k], float) for k in names) / len(names)
    basis = real_modal_basis(mean)
    # time scale (the family scaling's, tcscframe.lti.scaling): the cone is invariant, strip
    # and disk bounds scale with it
    w = time_scale(basis.eigenvalues)
    n = mean.shape[0]
    if structure == "full" or full_block >= n:
        order, critical = list(range(n)), [tuple(range(n))]
        rest = []
    else:
        chosen = critical_groups(basis, matrices, specification, full_block)
        critical = [tuple(i for g in chosen for i in basis.groups[g])]
        rest = [basis.groups[g] for g in range(len(basis.groups)) if g not in chosen]
        order = [i for idx in critical + rest for i in idx]
    T = basis.T[:, order]
    T_inv = basis.T_inv[order]
    problem = LmiProblem("verification (modal)")
    pieces = []
    for k, idx in enumerate([c for c in critical if c] + rest):
        pieces.append(problem.symmetric(f"X{k}", len(idx)))
    X = bmat([[pieces[i] if i == j else None for j in range(len(pieces))]
              for i in range(len(pieces))]) if len(pieces) > 1 else pieces[0]
    rate = (lambda v: None if v is None else v / w)  # noqa: E731
    modal = {}
    for name in names:
        M_m = T_inv @ np.asarray(matrices[name], float) @ T / w
        modal[name] = M_m
        for block_name, block in region_blocks(M_m @ X, X, specification.min_damping_ratio,
                                               rate(specification.min_decay_rate),
                                               rate(specification.max_pole_magnitude),
                                               prefix=f"{name}:").items():
            problem.require_negative(block_name, block, margin)
    problem.require_positive("X>=I", X, 1.0)
    built = time.perf_counter() - start
    # Feasibility first (every region block <= -margin I, I <= X_m <= bound I, no objective):
    # a certificate needs a point, not an optimum, and the bounded feasibility problem
    # converged in fewer iterations than the best-margin one (docs/scaling.md). Only when it
    # fails is the best-margin problem solved, to say by how much.
    for k, piece in enumerate(pieces):
        problem.require_negative(f"X{k}<=bound", piece - bound * np.eye(piece.shape[0]),
                                 kind="bound")
    # rounding in T^-1 M T is about eps cond(T) |M|: a modal margin well beyond it is a proof
    modal_tolerance = -max(1e-9, 1e3 * np.finfo(float).eps * basis.condition)

    def margins_at(values):
        """``(X_m, X_o, margins, modal margins)`` of the block-diagonal ``X_m`` in
        ``values``: the blocks rebuilt in the original and in the modal coordinates."""
        X_m = symmetrise(sla.block_diag(*[values[f"X{k}"] for k in range(len(pieces))]))
        X_o = T @ X_m @ T.T
        original = region_certificate_margins(matrices, X_o, specification, form="X")
        negative = {}
        for name, M_m in modal.items():
            negative.update(region_blocks(M_m @ X_m, X_m, specification.min_damping_ratio,
                                          rate(specification.min_decay_rate),
                                          rate(specification.max_pole_magnitude),
                                          prefix=f"{name}:"))
        return X_m, X_o, original, block_margins(negative, {"lyapunov>0": X_m})

    def accepted(values):
        _X_m, _X_o, original, in_modal = margins_at(values)
        return certificate_check(original).holds or \
            certificate_check(in_modal, modal_tolerance).holds

    problem.accept_when(accepted)
    solution = solve_lmi(problem, backend)
    best = None  # the feasibility solve meets -margin by construction
    if solution.x is None or not solution.report.status.solved:
        relaxed, slack = problem.with_slack(bound=bound)
        solution = solve_lmi(relaxed, backend)
        best = None if solution.x is None else float(slack.value(solution.x)[0, 0])
    margins, modal_margins, conditions, lyapunov = {}, {}, {}, {}
    conditions["T"] = basis.condition
    if solution.x is not None:
        X_m, X_o, margins, modal_margins = margins_at(solution.values)
        conditions.update({"X": condition_number(X_o), "X (modal)": condition_number(X_m)})
        lyapunov = {"X": X_o, "X (modal)": X_m, "T": T}
    solved = solution.x is not None and solution.report.status.solved
    original_check = certificate_check(margins if solution.x is not None else {})
    modal_check = certificate_check(modal_margins if solution.x is not None else {},
                                    modal_tolerance)
    in_original, in_modal = original_check.holds, modal_check.holds
    feasible = bool(in_original or in_modal)
    label = "dense" if structure == "full" or full_block >= n else \
        f"blocks, full block of {len(critical[0])}"
    condition = f"quadratic-d-stability (modal, {label})"
    if feasible:
        message = "certified" + solve_note(solution.report) if in_original else (
            "certified in the closed-loop modal coordinates (worst margin "
            f"{max(modal_margins.values()):.3g}); the check in the original coordinates is "
            f"inconclusive (cond T = {basis.condition:.3g})")
    elif not solved:
        message = (f"numerical failure: solver {solution.report.backend} status "
                   f"{solution.report.status.value} ({solution.report.message})")
    elif best is None or best < -margin:
        message = ("numerical failure: the solver's point meets the LMIs to its tolerance "
                   f"but fails the eigenvalue check (worst block "
                   f"{max(margins.values()):.3g}, modal {max(modal_margins.values()):.3g})")
    else:
        message = ("not certified: no Lyapunov matrix of this structure"
                   + (" (a sufficient test: the dense one may still succeed)"
                      if label != "dense" else "") + " within the bounds")
    if not feasible:
        message += best_margin_note(best, "no such matrix")
    message += (f"; {problem.n_unknowns} unknowns, {time.perf_counter() - start:.2f} s "
                f"({built:.2f} s construction)")
    checked_by = original_check.describe() if in_original or not in_modal else \
        f"in the closed-loop modal coordinates: {modal_check.describe()}"
    return Certificate(feasible, condition, specification, margins or modal_margins,
                       conditions, lyapunov, solution.report, message, checked_by=checked_by)


__all__ = ["ModalBasis", "critical_groups", "modal_certificate", "real_modal_basis"]
