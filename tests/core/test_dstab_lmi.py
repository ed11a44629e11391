"""Building blocks: affine LMI expressions, regions, scaling, certificate margins and the
structured Schur complement (each against an independent numpy computation)."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.lmi.problem import LmiProblem, bmat, scalar_times
from tcscframe.lmi.regions import block_margins, region_certificate_margins, sector_block
from tcscframe.lti.scaling import balance_polytope
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe.types import Specification, damping_ratio


def random_problem(seed=0, n=4, m=2):
    rng = np.random.default_rng(seed)
    problem = LmiProblem("random")
    X = problem.symmetric("X", n)
    G = problem.matrix("G", n, n)
    L = problem.matrix("L", m, n)
    t = problem.scalar("t")
    A, B = rng.standard_normal((n, n)), rng.standard_normal((n, m))
    N = bmat([[A @ X + B @ L, X @ A.T + G], [G.T @ A, X + G]])
    problem.require_negative("sector", sector_block(N, 0.2) + scalar_times(t, np.eye(4 * n)))
    # a second vertex: the structured Schur complement gathers the factors of every block
    A2, B2 = A + 0.1 * rng.standard_normal((n, n)), B + 0.1 * rng.standard_normal((n, m))
    N2 = bmat([[A2 @ X + B2 @ L, G @ A2], [X @ A2.T, G.T - X]])
    problem.require_negative("sector-2", sector_block(N2, 0.3))
    problem.require_positive("X", X, 1.0)
    problem.require_positive("bound", bmat([[scalar_times(t, np.eye(m)), L],
                                            [L.T, scalar_times(t, np.eye(n))]]))
    return problem, (A, B), rng


def test_affine_expressions_match_numpy():
    problem, (A, B), rng = random_problem()
    x = rng.standard_normal(problem.n_unknowns)
    v = problem.values(x)
    X, G, L, t = v["X"], v["G"], v["L"], v["t"][0, 0]
    assert np.allclose(X, X.T)
    N = np.block([[A @ X + B @ L, X @ A.T + G], [G.T @ A, X + G]])
    expected = sector_block(N, 0.2) + t * np.eye(16)
    np.testing.assert_allclose(problem.blocks[0].expression.value(x), expected, atol=1e-12)


def test_factored_terms_reproduce_the_map():
    problem, _, rng = random_problem(1)
    x = rng.standard_normal(problem.n_unknowns)
    values = problem.values(x)
    for block in problem.blocks:
        e = block.expression
        total = e.const.reshape(e.shape, order="F").copy()
        for L, u, R, transposed in e.terms:
            X = values[problem.unknowns[u].name]
            total += L @ (X.T if transposed else X) @ R
        opaque_free = x.copy()
        for u in e.opaque:
            unknown = problem.unknowns[u]
            opaque_free[unknown.offset:unknown.offset + unknown.size] = 0.0
        np.testing.assert_allclose(total, e.value(opaque_free), atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_structured_schur_complement_equals_dense_formula(seed):
    from tcscframe_solvers.schur import StructuredSchur

    problem, _, rng = random_problem(seed)
    for candidate in (problem, problem.with_slack()[0]):
        schur = StructuredSchur(candidate.cone_program().factored)
        V_list = []
        for block in schur.blocks:
            M = rng.standard_normal((block.k, block.k))
            V_list.append(M @ M.T + np.eye(block.k))
        dense = sum(b.F.T @ (np.kron(V, V) @ b.F.toarray())
                    for b, V in zip(schur.blocks, V_list))
        np.testing.assert_allclose(schur.schur(V_list), dense,
                                   atol=1e-11 * np.abs(dense).max())


def test_cholesky_shifts_a_singular_schur_complement_within_its_budget():
    from tcscframe_solvers.statuses import SHIFTED_FACTORISATIONS, ShiftBudget

    rng = np.random.default_rng(0)
    factor = rng.standard_normal((6, 3))
    singular = factor @ factor.T  # rank 3: plain Cholesky fails
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.cholesky(singular)
    budget = ShiftBudget()
    for _ in range(SHIFTED_FACTORISATIONS):
        lower, _ = budget.cholesky(singular)
        shifted = np.tril(lower) @ np.tril(lower).T
        assert np.abs(shifted - singular).max() <= 1e-8 * np.abs(singular).max()
    assert budget.remaining == 0
    with pytest.raises(ArithmeticError, match="singular KKT matrix"):
        budget.cholesky(singular)
    spd = singular + np.eye(6)  # positive definite: never shifted, budget untouched
    lower, _ = budget.cholesky(spd)
    np.testing.assert_allclose(np.tril(lower) @ np.tril(lower).T, spd, atol=1e-12)


@pytest.mark.parametrize("zeta", [0.05, 0.3, 0.7])
def test_sector_block_exact_for_one_matrix(zeta):
    # For a normal matrix, X = I certifies the sector iff its eigenvalues are inside it.
    omega = 3.0
    M = np.array([[-zeta * omega, omega * np.sqrt(1 - zeta ** 2)],
                  [-omega * np.sqrt(1 - zeta ** 2), -zeta * omega]])
    np.testing.assert_allclose(damping_ratio(np.linalg.eigvals(M)), zeta)
    assert np.linalg.eigvalsh(sector_block(M, zeta - 0.01))[-1] < 0
    assert np.linalg.eigvalsh(sector_block(M, zeta + 0.01))[-1] > 0


def test_scaling_is_undone_exactly():
    models = synthetic_polytope(8, 3, 0.02, seed=2)
    scaling = balance_polytope([m.A for m in models], [m.B for m in models],
                               [m.C for m in models])
    rng = np.random.default_rng(0)
    Ac_s, Bc_s, Cc_s = (rng.standard_normal(s) for s in ((8, 8), (8, 1), (1, 8)))
    Ac, Bc, Cc = scaling.controller(Ac_s, Bc_s, Cc_s)
    for model in models:
        A_s, B_s, C_s = scaling.model(model.A, model.B, model.C)
        scaled = np.block([[A_s, B_s @ Cc_s], [Bc_s @ C_s, Ac_s]])
        original = np.block([[model.A, model.B @ Cc], [Bc @ model.C, Ac]])
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(original)),
                                   np.sort_complex(scaling.frequency *
                                                   np.linalg.eigvals(scaled)), rtol=1e-8)


def test_margins_are_invariant_under_diagonal_congruence():
    rng = np.random.default_rng(5)
    M = rng.standard_normal((6, 6))
    N = -(M @ M.T) - 0.1 * np.eye(6)
    D = np.diag(np.exp(rng.uniform(-8, 8, 6)))
    a = block_margins({"n": N})["n"]
    b = block_margins({"n": D @ N @ D})["n"]
    assert a < 0 and b == pytest.approx(a, rel=1e-6)


def test_region_certificate_margins_sign():
    M = np.array([[-1.0, 5.0], [-5.0, -1.0]])  # zeta = 0.196
    good = region_certificate_margins({"m": M}, np.eye(2), Specification(0.15))
    bad = region_certificate_margins({"m": M}, np.eye(2), Specification(0.25))
    assert max(good.values()) < 0 < bad["m:sector"]
