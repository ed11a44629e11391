"""D-stability certificates of a fixed family: the quadratic and the vertex-dependent test.

Both tests take a family of state matrices (the closed loops of a fixed controller on the
vertices of a polytope), balance it once (:func:`tcscframe.lti.scaling.scale_state_matrices`),
solve their LMI in the best-margin form (:func:`solve_best_margin`), map the solution back to
the original coordinates and decide by one rule (:func:`lmi_certificate`: every block negative
definite by eigenvalues, :func:`tcscframe.lmi.regions.certificate_check`, whatever the solver's
status). The modal test of
:mod:`tcscframe.analysis.modal_lmi` uses the same rule.

The quadratic test (:func:`quadratic_certificate`: one Lyapunov matrix for a whole polytope,
Chilali & Gahinet 1996) certifies more than the hull needs: it proves D-stability for
arbitrarily fast *time variation* inside the hull. For a time-invariant uncertain model a
Lyapunov matrix that depends on the point of the hull suffices. Peaucelle, Arzelier,
Bachelier & Bernussou (2000) give an "extended" LMI in which the Lyapunov matrix ``P_i`` may
differ from vertex to vertex because the dynamics enter only through a product with slack
matrices shared by all vertices (:func:`vertex_dependent_certificate`).

Derivation (the one implemented, checked numerically in ``tests/core/test_robust_lmi.py``). An LMI
region of Chilali & Gahinet is ``D = {s : R11 + R12 s + R12^T conj(s) < 0}`` with ``R11``
symmetric ``d x d``. A matrix ``M`` has every eigenvalue in ``D`` iff some ``P > 0`` gives
(dual, "P" form)::

    Q(P, M) = R11 (x) P + R12 (x) (P M) + R12^T (x) (M^T P) < 0.             (quadratic)

With ``N = [I_d (x) M, -I_dn]`` and ``W = [I; I_d (x) M]`` (a basis of the kernel of ``N``),
``Q = W^T Theta W`` for ``Theta = [[R11 (x) P, R12 (x) P], [R12^T (x) P, 0]]``. Finsler's lemma
makes ``Q < 0`` equivalent to ``Theta + He(H N) < 0`` for some slack ``H`` (``2dn x dn``). We
restrict the slack to ``H = [R12 (x) F1 + I_d (x) F; I_d (x) G]`` (``F1, F, G`` are ``n x n``)::

    [[R11 (x) P + He((R12 (x) F1 + I (x) F)(I (x) M)),  R12 (x) (P - F1) - I (x) F
                                                           + I (x) M^T G^T],
     [(.)^T,                                           -I (x) (G + G^T)]] < 0.

Three facts make it the right test, each checked in the tests:

1. *Sufficient.* Multiplying by ``W^T`` and ``W`` gives back ``Q(P, M) < 0``.
2. *Exact for one model.* Finsler's multiplier form ``Theta - mu N^T N < 0`` is the slack
   ``F1 = 0, F = -mu M^T / 2, G = mu I / 2``.
3. *Never more conservative than the quadratic test.* A common ``P`` for the whole family
   gives ``F1 = P, F = 0, G = eps P``: the block becomes ``[[Q, eps I (x) M^T P], [., -2 eps
   I (x) P]]``, negative for ``eps`` small enough. (:func:`quadratic_certificate` puts its
   Lyapunov matrix on the right, ``N = M X``; with ``P = X^-1`` its blocks are congruent, by
   ``I (x) P``, to those of ``N = P M``, so it certifies exactly the families with a common
   ``P`` here.)

The point is the polytope: the block is affine in ``(P, M)`` for fixed slacks, so if every
vertex ``M_i`` satisfies it with its own ``P_i`` and *common* ``F1, F, G``, every convex
combination ``M(lambda) = sum lambda_i M_i`` satisfies it with ``P(lambda) = sum lambda_i P_i``:
the whole hull is D-stable (not only the vertices), with a parameter-dependent Lyapunov
function. This is the construction of Peaucelle, Arzelier, Bachelier & Bernussou (2000). Their
paper was not available to us while writing this module: the slack structure above was derived
from Finsler's lemma as shown and validated numerically (facts 1-3 and a hull sampled densely),
not copied; for ``d = 1`` (the strip) ``F1`` is redundant with ``F`` and is left out.

Each region piece (sector, strip, disk) is certified with its own Lyapunov matrices and slacks:
the eigenvalues lie in an intersection of regions iff they lie in each.

Also here: :func:`max_certified_damping`, a generic bisection on the damping ratio for any
monotone check (every smaller cone contains the larger one's poles).

References
----------
D. Peaucelle, D. Arzelier, O. Bachelier, J. Bernussou, "A new robust D-stability condition for
real convex polytopic uncertainty", Systems & Control Letters 40 (2000) 21-30.
M. Chilali, P. Gahinet, "H-infinity design with pole placement constraints: an LMI approach",
IEEE Trans. Automatic Control 41(3), 1996.
M. C. de Oliveira, R. E. Skelton, "Stability tests for constrained linear systems", in
Perspectives in Robust Control, LNCIS 268, Springer 2001 (Finsler's lemma in this use).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from ..errors import ConfigurationError, ModelError, NumericalError
from ..lmi.problem import Affine, LmiProblem, bmat, solve_lmi
from ..lmi.regions import (block_margins, certificate_check, condition_number, region_blocks,
                           region_certificate_margins)
from ..lti.loops import closed_loop
from ..lti.scaling import PolytopeScaling, scale_state_matrices
from ..types import Certificate, LinearModel, SolverStatus, Specification, damping_ratio

VERTEX_DEPENDENT = "vertex-dependent"
QUADRATIC = "quadratic-d-stability"


# --------------------------------------------------------------------------------------------
# Region characteristic matrices
# --------------------------------------------------------------------------------------------
def region_characteristics(specification: Specification, rate_scale: float = 1.0
                           ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{piece: (R11, R12)}`` of every region piece of ``specification``.

    ``D = {s : R11 + R12 s + R12^T conj(s) < 0}`` (Chilali & Gahinet 1996). The matrices match
    :func:`tcscframe.lmi.regions.region_blocks` (``N = P M``) term by term, so that the
    extended block projected on the kernel equals the quadratic block of
    :mod:`tcscframe.lmi.problem`. Rates (decay, disk radius) are divided by ``rate_scale``
    (the time scaling of :class:`PolytopeScaling`); the cone does not change under a time scaling.
    """
    theta = specification.sector_half_angle
    s, c = np.sin(theta), np.cos(theta)
    pieces = {"sector": (np.zeros((2, 2)), np.array([[s, c], [-c, s]]))}
    if specification.min_decay_rate is not None:
        alpha = specification.min_decay_rate / rate_scale
        pieces["strip"] = (np.array([[2.0 * alpha]]), np.array([[1.0]]))
    if specification.max_pole_magnitude is not None:
        radius = specification.max_pole_magnitude / rate_scale
        pieces["disk"] = (-radius * np.eye(2), np.array([[0.0, 1.0], [0.0, 0.0]]))
    return pieces


def _kron(R, X):
    """``R (x) X`` for a numeric ``R`` and a numeric or affine ``X``."""
    R = np.atleast_2d(R)
    if not isinstance(X, Affine):
        return np.kron(R, X)
    return bmat([[X * float(R[a, b]) for b in range(R.shape[1])] for a in range(R.shape[0])])


def _product(left, right):
    if isinstance(left, Affine) and isinstance(right, Affine):
        raise ValueError("extended block: the slack and the dynamics cannot both be unknown "
                         "(the product would be bilinear)")
    return left @ right


def extended_region_block(lyapunov, slack_f, slack_g, matrix, R11, R12, slack_r=None):
    """The extended (slack-variable) LMI block of one region piece for one model ``M``.

    With ``H1 = R12 (x) F1 + I (x) F`` (``F1 = slack_r``, omitted when ``None``) and
    ``H2 = I (x) G``::

        [[R11 (x) P + He(H1 (I (x) M)),  R12 (x) P - H1 + (I (x) M^T) H2^T],
         [(.)^T,                         -He(H2)                          ]]  < 0

    (module docstring). Each of ``P, F, F1, G, M`` may be numeric or
    :class:`~tcscframe.lmi.problem.Affine`, as long as no product of two unknowns appears (a
    slack and ``M`` not both unknown).
    """
    d = np.atleast_2d(R11).shape[0]
    identity = np.eye(d)
    FM = _product(slack_f, matrix)
    MtGt = _product(matrix.T, slack_g.T)
    top_left = _kron(R11, lyapunov) + _kron(identity, FM + FM.T)
    top_right = _kron(R12, lyapunov) - _kron(identity, slack_f) + _kron(identity, MtGt)
    if slack_r is not None:
        RM = _kron(R12, _product(slack_r, matrix))
        top_left = top_left + RM + RM.T
        top_right = top_right - _kron(R12, slack_r)
    bottom_right = -_kron(identity, slack_g + slack_g.T)
    return bmat([[top_left, top_right], [top_right.T, bottom_right]])


# --------------------------------------------------------------------------------------------
# Closed-loop families
# --------------------------------------------------------------------------------------------
def _models_of(uncertainty) -> tuple[LinearModel, ...]:
    models = uncertainty.vertices() if hasattr(uncertainty, "vertices") else uncertainty
    models = tuple(models)
    if not models:
        raise ModelError("verification: no models to verify")
    return models


def closed_loop_matrices(controller: LinearModel | None, uncertainty) -> dict[str, np.ndarray]:
    """``{vertex name: A_cl}`` for every vertex of ``uncertainty`` (an uncertainty set or a
    sequence of models) in closed loop with ``controller`` (``u = K(s) y``, positive feedback,
    :func:`tcscframe.lti.loops.closed_loop`); the open-loop ``A`` when ``controller`` is None.
    Unnamed models are ``vertex-<k>``; a repeated name gets ``#<k>``."""
    return named_matrices([m if controller is None else closed_loop(m, controller)
                           for m in _models_of(uncertainty)])


def named_matrices(models) -> dict[str, np.ndarray]:
    """``{name: A}`` of a sequence of models, named as :func:`closed_loop_matrices` says."""
    out = {}
    for k, model in enumerate(models):
        name = model.name or f"vertex-{k + 1}"
        if name in out:
            name = f"{name}#{k + 1}"
        out[name] = np.asarray(model.A, float)
    return out


# --------------------------------------------------------------------------------------------
# What every analysis test shares: options, inputs, the best-margin solve, the verdict
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AnalysisOptions:
    """Numerical choices of the analysis LMIs (quadratic, vertex-dependent and modal tests).

    Parameters
    ----------
    lyapunov_bound : float
        Bound on every unknown (Lyapunov matrices ``<= bound I``, slacks of spectral norm
        ``<= bound``) in the best-margin problem, scaled coordinates, with the Lyapunov
        matrices ``>= I``.
    balance : bool
        Balance the family first (:func:`tcscframe.lti.scaling.scale_state_matrices`;
        strongly advised for power-system models).
    margin : float
        Every region block is required ``<= -margin I`` (scaled coordinates); a failure with
        ``t* >= -margin`` from an accurate solve is a proof that no Lyapunov matrix exists
        within the bounds. Certified only when every block, mapped back to the original
        coordinates, passes the eigenvalue check (:func:`tcscframe.lmi.regions.certificate_check`).
    """

    lyapunov_bound: float = 1e4
    balance: bool = True
    margin: float = 1e-6


def check_matrices(matrices: Mapping[str, np.ndarray]):
    """Raise unless ``matrices`` is a non-empty family of finite square matrices of one size.

    Raises
    ------
    ModelError
        Empty family, non-square or mismatched matrices.
    NumericalError
        Non-finite entries.
    """
    if not matrices:
        raise ModelError("verification: no closed-loop models")
    shapes = {np.shape(A) for A in matrices.values()}
    if len(shapes) != 1 or len(next(iter(shapes))) != 2 or \
            next(iter(shapes))[0] != next(iter(shapes))[1]:
        raise ModelError(f"verification: state matrices must be square and of one size, got "
                         f"shapes {sorted(shapes)}")
    for name, A in matrices.items():
        if not np.all(np.isfinite(A)):
            raise NumericalError(f"verification: model {name!r} has non-finite entries")


def solve_best_margin(problem: LmiProblem, backend, options: AnalysisOptions = AnalysisOptions()):
    """``(solution, t*)``: the best-margin form of ``problem`` (:meth:`LmiProblem.with_slack`:
    minimise ``t`` with every region block ``<= t I``, every unknown bounded by
    ``options.lyapunov_bound``, the normalisations ``>= I`` kept); ``t*`` is ``None`` when the
    solver returned no point. When ``t*`` misses the margin with a Lyapunov matrix at its
    bound, the problem is solved once more with a bound 100 times larger, and that solution
    is returned only if it meets the margin.

    Why not a feasibility problem with a trace objective: in the extended LMI the slacks are
    free and the trace of ``P`` alone does not keep them bounded, so interior-point solvers
    ran to their iteration limit; with "minimise trace(X)" CVXOPT diverged on the 46-state
    closed loop of the 23-state design while the best-margin form gave ``t* = -1.2``. The
    best-margin form is bounded, always strictly feasible, and its optimum says how far from
    certified a failure was. A ``problem`` that declares an acceptance test
    (:meth:`LmiProblem.accept_when`, the eigenvalue check of the certificate) may stop at
    the first point that passes it (status ``accepted``): ``t`` is then the margin there, not
    the optimum, and no retry is made.
    """
    bound = options.lyapunov_bound
    solution, best = _best_margin_at(problem, backend, bound)
    # A certificate may need a more ill-conditioned Lyapunov matrix than the bound allows
    # (condition numbers near 1e4 were seen on stage-2 designs). When the bound is active at
    # a failure, retry once with a larger one; the default stays moderate because SDPA failed
    # outright on these problems with a bound of 1e6. The retry is kept only when it meets
    # the margin: a failure is reported as solved within the stated bound.
    if best is not None and best >= -options.margin and \
            solution.report.status is not SolverStatus.ACCEPTED and \
            _bound_active(problem, solution, bound):
        retry, retry_best = _best_margin_at(problem, backend, 100.0 * bound)
        if retry_best is not None and retry_best < -options.margin:
            solution, best = retry, retry_best
    return solution, best


def _best_margin_at(problem, backend, bound):
    relaxed, slack = problem.with_slack(bound=bound)
    solution = solve_lmi(relaxed, backend)
    best = float(slack.value(solution.x)[0, 0]) if solution.x is not None else None
    return solution, best


def _bound_active(problem: LmiProblem, solution, bound) -> bool:
    symmetric = [u.name for u in problem.unknowns if u.kind == "symmetric"]
    return any(np.linalg.eigvalsh(solution.values[name])[-1] > 0.5 * bound
               for name in symmetric if name in solution.values)


def best_margin_note(best: float | None, meaning: str) -> str:
    """The message suffix that reports ``t*`` (empty when there is none)."""
    return "" if best is None else \
        f"; best margin reached {best:.3g} (scaled, > 0 means {meaning})"


def solve_note(report) -> str:
    """`` (solve <status>)`` when the point came from a solve that did not end ``optimal``:
    the certificate does not depend on it, the record says it anyway."""
    if report is None or report.status in (SolverStatus.OPTIMAL, SolverStatus.ACCEPTED):
        return ""
    return f" (from a solve that ended {report.status.value}; checked by eigenvalues)"


def lmi_certificate(condition: str, specification: Specification, solution, best, margins,
                    conditions, lyapunov, *, margin: float, label: str,
                    meaning: str) -> Certificate:
    """The certificate of an analysis LMI, with the one verdict rule and message style.

    Certified when the solver returned a point and every block checked by eigenvalues in the
    original coordinates (``margins``, :func:`tcscframe.lmi.regions.block_margins`) is
    negative definite (:func:`tcscframe.lmi.regions.certificate_check`), whatever the solver's
    status. A failure is a *numerical failure* unless the solve was accurate and ``t*``
    proves that no such Lyapunov matrix exists within the bounds (``t* >= -margin``).
    ``label`` names the LMI, ``meaning`` what ``t* > 0`` proves.
    """
    report = solution.report
    # margins without a point (no caller makes them) are not the solver's: neither checked
    # nor quoted as the worst block
    checked = margins if solution.x is not None else {}
    check = certificate_check(checked)
    if check.holds:
        message = "certified" + solve_note(report)
    else:
        numerical = report.status is not SolverStatus.OPTIMAL or best is None or \
            best < -margin
        message = ("numerical failure: " if numerical else "") + \
            f"{label} not certified: solver {report.backend} status {report.status.value}"
        if report.message:
            message += f" ({report.message})"
        if checked:
            message += f"; worst block {check.worst_block} margin {check.worst_margin:.3g}"
    if report.status is SolverStatus.ACCEPTED and best is not None:
        message += (f"; stopped early at the first point that passes the eigenvalue check "
                    f"(margin there {best:.3g}, scaled)")
    else:
        message += best_margin_note(best, meaning)
    return Certificate(check.holds, condition, specification, margins, conditions,
                       lyapunov, report, message, checked_by=check.describe())


# --------------------------------------------------------------------------------------------
# The analysis tests
# --------------------------------------------------------------------------------------------
def _checked_and_scaled(matrices, options: AnalysisOptions):
    """``(scaling, {name: A_s}, n)`` after :func:`check_matrices`."""
    check_matrices(matrices)
    scaling, scaled = scale_state_matrices(matrices, options.balance)
    return scaling, scaled, next(iter(scaled.values())).shape[0]


def quadratic_certificate(matrices: Mapping[str, np.ndarray], specification: Specification,
                          backend, options: AnalysisOptions = AnalysisOptions()) -> Certificate:
    """The quadratic D-stability test: one Lyapunov matrix ``X`` for the whole hull.

    ``X > 0`` with ``Phi(M_i X) < 0`` for every vertex ``M_i`` proves that every matrix of the
    convex hull has its eigenvalues in the region (Chilali & Gahinet 1996; the paper's eq.
    (18) for the closed loops of a fixed controller, Kuiava, Ramos & Bretas 2007). Solved on
    the commonly balanced, time-scaled family (:func:`tcscframe.lti.scaling.scale_state_matrices`)
    as the best-margin problem (:func:`solve_best_margin`: ``I <= X <= bound I``, every region
    block ``<= t I``, minimise ``t``), then unscaled (``X = T X_s T``) and checked by
    eigenvalues on the original matrices (:func:`tcscframe.lmi.regions.region_certificate_margins`).

    Parameters
    ----------
    matrices : mapping name -> ndarray (n, n)
        The vertices of the hull (closed-loop state matrices, for example).
    specification : Specification
    backend : SolverBackend
    options : AnalysisOptions
        Bound, balancing and the margin rule (:func:`lmi_certificate`).

    Returns
    -------
    Certificate
        ``condition="quadratic-d-stability"``; ``lyapunov["X"]`` in original coordinates;
        ``t*`` in the message (> 0: no common Lyapunov matrix within the bounds).

    Raises
    ------
    ModelError, NumericalError
        As :func:`check_matrices`.
    """
    scaling, scaled, n = _checked_and_scaled(matrices, options)
    problem = LmiProblem("verification")
    X = problem.symmetric("X", n)
    for name, M in scaled.items():
        for block_name, block in region_blocks(M @ X, X, specification.min_damping_ratio,
                                               scaling.rate(specification.min_decay_rate),
                                               scaling.rate(specification.max_pole_magnitude),
                                               prefix=f"{name}:").items():
            problem.require_negative(block_name, block, options.margin)
    problem.require_positive("X>=I", X, 1.0)

    def margins_at(values):
        return region_certificate_margins(matrices, scaling.unscale_right(values["X"]),
                                          specification, form="X")

    problem.accept_when(lambda values: certificate_check(margins_at(values)).holds)
    solution, best = solve_best_margin(problem, backend, options)
    margins, conditions, lyapunov = {}, {}, {}
    if solution.x is not None:
        X_o = scaling.unscale_right(solution.values["X"])
        margins = margins_at(solution.values)
        conditions = {"X": condition_number(X_o),
                      "X (scaled)": condition_number(solution.values["X"])}
        lyapunov = {"X": X_o}
    return lmi_certificate(QUADRATIC, specification, solution, best, margins, conditions,
                           lyapunov, margin=options.margin, label="verification LMI",
                           meaning="no common Lyapunov matrix")


def vertex_dependent_certificate(matrices: Mapping[str, np.ndarray],
                                 specification: Specification, backend,
                                 options: AnalysisOptions = AnalysisOptions()) -> Certificate:
    """Certify that every matrix of the convex hull of ``matrices`` has its eigenvalues in the
    region of ``specification``, with vertex-dependent Lyapunov matrices (extended LMI).

    Same scaling, best-margin solve and verdict as :func:`quadratic_certificate`.

    Parameters
    ----------
    matrices : mapping name -> ndarray (n, n)
        The vertices of the hull (closed-loop state matrices, for example).
    specification : Specification
    backend : SolverBackend
    options : AnalysisOptions

    Returns
    -------
    Certificate
        ``condition="vertex-dependent"``; ``feasible`` only when the solver returned a point
        and every block, mapped back to the original coordinates, is negative definite by
        eigenvalues (relative margins in ``margins``). ``lyapunov`` holds ``P[<vertex>]``
        (sector piece) and the slacks ``F``, ``G`` in original coordinates.

    Raises
    ------
    ModelError, NumericalError
        As :func:`check_matrices`.
    """
    scaling, scaled, n = _checked_and_scaled(matrices, options)
    problem = LmiProblem("vertex-dependent analysis")
    for piece, (R11, R12) in region_characteristics(specification, scaling.frequency).items():
        F = problem.matrix(f"F[{piece}]", n, n)
        G = problem.matrix(f"G[{piece}]", n, n)
        F1 = problem.matrix(f"F1[{piece}]", n, n) if R11.shape[0] > 1 else None
        for name, M in scaled.items():
            P = problem.symmetric(f"P[{piece}][{name}]", n)
            problem.require_negative(f"{name}:{piece}",
                                     extended_region_block(P, F, G, M, R11, R12, F1),
                                     options.margin)
            problem.require_positive(f"P[{piece}][{name}]>=I", P, 1.0)
    problem.accept_when(lambda values: certificate_check(_vertex_dependent_check(
        matrices, specification, scaling, values)[0]).holds)
    solution, best = solve_best_margin(problem, backend, options)
    margins, lyapunov, conditions = {}, {}, {}
    if solution.x is not None:
        margins, lyapunov, conditions = _vertex_dependent_check(
            matrices, specification, scaling, solution.values)
    return lmi_certificate(VERTEX_DEPENDENT, specification, solution, best, margins,
                           conditions, lyapunov, margin=options.margin,
                           label="vertex-dependent LMI",
                           meaning="no vertex-dependent Lyapunov matrices")


def _vertex_dependent_check(matrices, specification, scaling: PolytopeScaling, values):
    """``(margins, lyapunov, conditions)`` of the extended blocks rebuilt in the original
    coordinates: ``P, F`` unscale at power 1, ``G`` at power 2, so that the original block
    is congruent (by ``diag(I (x) T, w I (x) T)``) to the scaled one."""
    negative, positive, lyapunov, conditions = {}, {}, {}, {}
    for piece, (R11, R12) in region_characteristics(specification).items():
        F_o = scaling.unscale_left(values[f"F[{piece}]"], 1)
        G_o = scaling.unscale_left(values[f"G[{piece}]"], 2)
        F1_o = scaling.unscale_left(values[f"F1[{piece}]"], 1) if f"F1[{piece}]" in values \
            else None
        if piece == "sector":
            lyapunov.update({"F": F_o, "G": G_o, "F1": F1_o})  # the sector has d = 2
        for name, M in matrices.items():
            P_o = scaling.unscale_left(values[f"P[{piece}][{name}]"], 1)
            negative[f"{name}:{piece}"] = extended_region_block(
                P_o, F_o, G_o, np.asarray(M, float), R11, R12, F1_o)
            positive[f"{name}:P[{piece}]>0"] = P_o
            if piece == "sector":
                lyapunov[f"P[{name}]"] = P_o
                conditions[f"P[{name}]"] = condition_number(P_o)
    return block_margins(negative, positive), lyapunov, conditions


CONDITIONS: dict[str, Callable] = {VERTEX_DEPENDENT: vertex_dependent_certificate,
                                   QUADRATIC: quadratic_certificate,
                                   "quadratic": quadratic_certificate}


def verify_vertex_dependent(controller: LinearModel | None, uncertainty,
                            specification: Specification, backend,
                            options: AnalysisOptions = AnalysisOptions()) -> Certificate:
    """Vertex-dependent (extended LMI) D-stability test of a fixed controller on a polytope.

    Parameters
    ----------
    controller : LinearModel or None
        ``xc' = Ac xc + Bc y, u = Cc xc (+ Dc y)``, signals matched by name
        (:func:`tcscframe.lti.loops.closed_loop`); ``None`` tests the open-loop models.
    uncertainty : UncertaintySet or sequence of LinearModel
        Its vertices span the polytope.
    specification : Specification
    backend : SolverBackend

    Returns
    -------
    Certificate
        ``condition="vertex-dependent"``; see :func:`vertex_dependent_certificate`.
    """
    return vertex_dependent_certificate(closed_loop_matrices(controller, uncertainty),
                                        specification, backend, options)


def verify_quadratic(controller: LinearModel | None, uncertainty, specification: Specification,
                     backend, options: AnalysisOptions = AnalysisOptions()) -> Certificate:
    """The quadratic test of a fixed controller (see :func:`quadratic_certificate`)."""
    return quadratic_certificate(closed_loop_matrices(controller, uncertainty), specification,
                                 backend, options)


def verify_less_conservative(controller: LinearModel | None, uncertainty,
                             specification: Specification, backend,
                             options: AnalysisOptions = AnalysisOptions()) -> Certificate:
    """Quadratic test first (cheaper); the vertex-dependent one only when it fails. The
    returned certificate's ``condition`` says which test certified (or the last one tried)."""
    matrices = closed_loop_matrices(controller, uncertainty)
    first = quadratic_certificate(matrices, specification, backend, options)
    if first.feasible:
        return first
    return vertex_dependent_certificate(matrices, specification, backend, options)


# --------------------------------------------------------------------------------------------
# Largest certified damping ratio
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Bisection:
    """Result of :func:`bisect_damping`.

    ``zeta`` is the largest value at which ``check`` succeeded (``None`` if it failed at the
    lower end); ``bracket = (certified, not certified)`` brackets the true threshold of the
    check (the upper end is ``hi`` when the check never failed); ``best`` is what ``check``
    returned at ``zeta``; ``evaluations`` lists ``(zeta, success)`` in the order tried.
    """

    zeta: float | None
    bracket: tuple[float, float]
    best: object = None
    evaluations: tuple[tuple[float, bool], ...] = ()
    wall_time_s: float = 0.0


def _succeeded(outcome) -> bool:
    if isinstance(outcome, (bool, np.bool_)):
        return bool(outcome)
    return bool(getattr(outcome, "feasible", False))


def bisect_damping(check: Callable[[float], object], lo: float = 0.0, hi: float = 0.5,
                   tol: float = 2e-3, max_evaluations: int = 30) -> Bisection:
    """Bisection on the minimum damping ratio for a check that is monotone in it.

    ``check(zeta)`` returns a bool or an object with ``feasible`` (a :class:`Certificate`, a
    :class:`DesignResult`). Monotone: success at ``zeta`` implies success below it (true of
    the analysis tests, whose cones are nested; for a design procedure it is an assumption,
    and the bracket is then that of the values tried). ``hi`` is tried first when ``lo``
    succeeds, so a check that passes everywhere costs two evaluations.
    """
    if not (0.0 <= lo < hi < 1.0):
        raise ConfigurationError([("bisection", None, "", f"need 0 <= lo < hi < 1, got "
                                   f"lo={lo}, hi={hi}")])
    if tol <= 0:
        raise ConfigurationError([("bisection", None, "", "tol must be > 0")])
    start = time.perf_counter()
    evaluations = []

    def run(zeta):
        outcome = check(zeta)
        evaluations.append((float(zeta), _succeeded(outcome)))
        return outcome

    outcome = run(lo)
    if not _succeeded(outcome):
        return Bisection(None, (lo, lo), outcome, tuple(evaluations),
                         time.perf_counter() - start)
    best, good = outcome, lo
    top = run(hi)
    if _succeeded(top):
        return Bisection(hi, (hi, hi), top, tuple(evaluations), time.perf_counter() - start)
    bad = hi
    while bad - good > tol and len(evaluations) < max_evaluations:
        middle = 0.5 * (good + bad)
        outcome = run(middle)
        if _succeeded(outcome):
            good, best = middle, outcome
        else:
            bad = middle
    return Bisection(good, (good, bad), best, tuple(evaluations), time.perf_counter() - start)


def max_certified_damping(check: Callable[[float], object], lo: float = 0.0, hi: float = 0.5,
                          tol: float = 2e-3) -> tuple[float | None, tuple[float, float]]:
    """``(zeta, bracket)``: the largest damping ratio at which ``check`` succeeds, found by
    bisection (:func:`bisect_damping`), and the bracket ``(certified, not certified)``."""
    result = bisect_damping(check, lo, hi, tol)
    return result.zeta, result.bracket


def certified_damping(matrices: Mapping[str, np.ndarray], backend,
                      condition: str = VERTEX_DEPENDENT, tol: float = 2e-3,
                      options: AnalysisOptions = AnalysisOptions()) -> Bisection:
    """Largest ``zeta`` for which the hull of ``matrices`` is certified by ``condition``
    (``"vertex-dependent"`` or ``"quadratic"``) in the sector alone.

    The bisection's upper end is the smallest damping ratio of the vertices' eigenvalues
    (no test can certify more than the vertices have); the lower end is 0.
    """
    if condition not in CONDITIONS:
        raise ConfigurationError([("verification", None, "", f"unknown condition "
                                   f"{condition!r}; known: {sorted(CONDITIONS)}")])
    check_matrices(matrices)
    certify = CONDITIONS[condition]
    vertex_zeta = min(float(np.min(damping_ratio(np.linalg.eigvals(A))))
                      for A in matrices.values())
    if vertex_zeta <= 0:
        return Bisection(None, (0.0, 0.0))
    hi = min(vertex_zeta, 0.999)
    return bisect_damping(lambda z: certify(matrices, Specification(z), backend, options),
                          0.0, hi * (1 - 1e-6), tol)


__all__ = [
    "AnalysisOptions", "Bisection", "CONDITIONS", "QUADRATIC", "VERTEX_DEPENDENT",
    "best_margin_note", "bisect_damping", "certified_damping", "check_matrices",
    "closed_loop_matrices", "extended_region_block", "lmi_certificate", "solve_note",
    "max_certified_damping", "named_matrices", "quadratic_certificate",
    "region_characteristics", "solve_best_margin", "verify_less_conservative",
    "verify_quadratic", "verify_vertex_dependent", "vertex_dependent_certificate",
]
