"""Invariants of ``ipm``'s cone algebra (``tcscframe_solvers.cones``) and of its Newton step,
checked against brute force: the Nesterov-Todd scaling against its closed form, the step
lengths against bisection on eigenvalues, for the PSD cone and the orthant alone and together.

NT scaling (Todd, Toh & Tütüncü, SIAM J. Optim. 8, 1998): the scaling point of a PSD block is
the unique positive definite ``W`` with ``W Z W = S``, ``W = S^1/2 (S^1/2 Z S^1/2)^-1/2 S^1/2``;
of the orthant ``w_i = sqrt(s_i / z_i)``; the scaled point ``lambda`` has the eigenvalues
``sqrt(eig(S Z))``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from tcscframe.testing import cone_programs as programs
from tcscframe_solvers.cones import ConeDims, NtScaling
from tcscframe_solvers.ipm import _Data, _Kkt, _product, _residuals, _step, linear_map
from tcscframe_solvers.ipm_front import DenseSchur

INVARIANTS = settings(max_examples=60, deadline=None, derandomize=True, database=None)

cones = st.tuples(st.integers(0, 5), st.lists(st.integers(1, 5), max_size=3).map(tuple)) \
    .filter(lambda cone: cone[0] + sum(cone[1]) > 0)
seeds = st.integers(0, 2 ** 32 - 1)


def interior(rng, dims: ConeDims, spread: float = 1.0):
    """A random interior point, eigenvalues spread over ``10^[-spread, spread]``."""
    blocks = []
    for k in dims.s:
        Q = np.linalg.qr(rng.standard_normal((k, k)))[0]
        blocks.append((Q * 10.0 ** rng.uniform(-spread, spread, k)) @ Q.T)
    return dims.pack(10.0 ** rng.uniform(-spread, spread, dims.l), blocks)


def symmetric_vector(rng, dims: ConeDims):
    blocks = [rng.standard_normal((k, k)) for k in dims.s]
    return dims.pack(rng.standard_normal(dims.l), [B + B.T for B in blocks])


def psd_power(M, power):
    values, vectors = np.linalg.eigh(M)
    return (vectors * values ** power) @ vectors.T


def nt_point(S, Z):
    """The closed form ``S^1/2 (S^1/2 Z S^1/2)^-1/2 S^1/2``."""
    root = psd_power(S, 0.5)
    return root @ psd_power(root @ Z @ root, -0.5) @ root


def assert_scaling_is_nt(scaling: NtScaling, dims: ConeDims, s, z, rtol=1e-7):
    """``scaling`` is the NT scaling of ``(s, z)``: its scaling point and ``lambda`` from the
    closed forms, and ``W z = W^-T s = lambda``."""
    lam = scaling.lam
    size = np.linalg.norm(lam)
    np.testing.assert_allclose(scaling.apply(z, "W"), lam, atol=rtol * size)
    np.testing.assert_allclose(scaling.apply(s, "W-T"), lam, atol=rtol * size)
    np.testing.assert_allclose(scaling.w ** 2, s[:dims.l] / z[:dims.l], rtol=rtol)
    for r, values, S, Z in zip(scaling.r, scaling.lam_s, dims.blocks(s), dims.blocks(z)):
        point = nt_point(S, Z)
        np.testing.assert_allclose(r @ r.T, point, atol=rtol * np.linalg.norm(point))
        expected = np.sqrt(np.sort(np.linalg.eigvals(S @ Z).real))
        np.testing.assert_allclose(np.sort(values), expected, rtol=rtol)
        assert np.all(values > 0)


@INVARIANTS
@given(cone=cones, seed=seeds)
def test_nt_scaling_matches_its_closed_form(cone, seed):
    dims = ConeDims(*cone)
    rng = np.random.default_rng(seed)
    s, z = interior(rng, dims), interior(rng, dims)
    scaling = NtScaling(dims, s, z)
    assert_scaling_is_nt(scaling, dims, s, z)
    assert scaling.gap() == pytest.approx(s @ z, rel=1e-10)
    # W^T is the adjoint of W, W^-1 and W^-T their inverses, (W^T W)^-1 s = z
    u, v = symmetric_vector(rng, dims), symmetric_vector(rng, dims)
    assert u @ scaling.apply(v, "W") == pytest.approx(scaling.apply(u, "WT") @ v, rel=1e-9,
                                                      abs=1e-12)
    np.testing.assert_allclose(scaling.apply(scaling.apply(u, "W"), "W-1"), u, atol=1e-8 *
                               np.linalg.norm(u))
    np.testing.assert_allclose(scaling.apply(scaling.apply(u, "WT"), "W-T"), u, atol=1e-8 *
                               np.linalg.norm(u))
    np.testing.assert_allclose(scaling.inverse_hessian(s), z, atol=1e-8 * np.linalg.norm(z))
    # lambda \ u solves lambda o v = u (symmetrised product)
    np.testing.assert_allclose(_product(dims, scaling.lam, scaling.lam_solve(u)), u,
                               atol=1e-9 * np.linalg.norm(u))


@INVARIANTS
@given(cone=cones, seed=seeds, fraction=st.floats(0.05, 0.95))
def test_updated_scaling_is_the_nt_scaling_of_the_new_point(cone, seed, fraction):
    """The update from the scaled step (Vandenberghe 2010, sec. 4.3) lands on the NT scaling
    of ``(s + a ds, z + a dz)``, computed afresh by the closed form."""
    dims = ConeDims(*cone)
    rng = np.random.default_rng(seed)
    s, z = interior(rng, dims), interior(rng, dims)
    ds, dz = symmetric_vector(rng, dims), symmetric_vector(rng, dims)
    scaling = NtScaling(dims, s, z)
    ds_scaled, dz_scaled = scaling.apply(ds, "W-T"), scaling.apply(dz, "W")
    step = fraction * min(1.0, scaling.max_step(ds_scaled), scaling.max_step(dz_scaled))
    scaling.update(ds_scaled, dz_scaled, step)
    assert_scaling_is_nt(scaling, dims, s + step * ds, z + step * dz, rtol=1e-6)


def bisected_step(dims: ConeDims, point, direction, upper=1e6):
    """The largest ``a`` with ``point + a direction`` in the cone, by bisection on its
    smallest eigenvalue (numpy's ``eigvalsh``, orthant entries as they are)."""

    def inside(a):
        return programs.cone_min_eigenvalue(dims.l, dims.s, point + a * direction) >= 0

    if inside(upper):
        return np.inf
    low, high = 0.0, upper
    for _ in range(200):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if inside(middle) else (low, middle)
        if high - low <= 1e-12 * high:
            break
    return 0.5 * (low + high)


@INVARIANTS
@given(cone=cones, seed=seeds, shift=st.floats(-2.0, 0.5))
def test_step_lengths_are_the_largest_steps_kept_in_the_cone(cone, seed, shift):
    """``max_step`` of a scaled direction is the largest step keeping ``lambda + a du`` in
    the cone, and (scaling being an automorphism of the cone) the largest keeping ``s + a ds``
    and ``z + a dz`` there; ``shift`` moves the direction towards the cone (``inf`` once it
    is in it)."""
    dims = ConeDims(*cone)
    rng = np.random.default_rng(seed)
    s, z = interior(rng, dims), interior(rng, dims)
    scaling = NtScaling(dims, s, z)
    ds = symmetric_vector(rng, dims) + shift * dims.identity()
    dz = symmetric_vector(rng, dims) + shift * dims.identity()
    steps = []
    for point, direction, scaled in ((s, ds, scaling.apply(ds, "W-T")),
                                     (z, dz, scaling.apply(dz, "W"))):
        step = scaling.max_step(scaled)
        steps.append(step)
        for reference in (bisected_step(dims, scaling.lam, scaled),
                          bisected_step(dims, point, direction)):
            if np.isinf(reference):
                assert step > 1e5 or np.isinf(step)
            else:
                assert step == pytest.approx(reference, rel=1e-6)
    # both directions at once (one batched eigenvalue call per run): the smaller step
    joint = scaling.max_step(scaling.apply(ds, "W-T"), scaling.apply(dz, "W"))
    assert joint == min(steps)


@INVARIANTS
@given(cone=cones, seed=seeds)
def test_runs_of_equal_blocks_are_stacked_views(cone, seed):
    """``ConeDims.runs`` cover the blocks in order, each maximal run one size; ``stacks``
    are views holding every block transposed, and ``pack_stacks`` writes them back."""
    dims = ConeDims(*cone)
    sizes = [k for _start, _stop, count, k in dims.runs for _ in range(count)]
    assert sizes == list(dims.s)
    assert all(a[3] != b[3] for a, b in zip(dims.runs, dims.runs[1:]))
    vector = np.random.default_rng(seed).standard_normal(dims.size)
    stacked = [block for stack in dims.stacks(vector) for block in stack]
    for block, expected in zip(stacked, dims.blocks(vector)):
        np.testing.assert_array_equal(block.T, expected)
        assert np.shares_memory(block, vector)
    np.testing.assert_array_equal(
        dims.pack_stacks(vector[:dims.l], dims.stacks(vector)), vector)


def test_orthant_step_length_by_hand():
    """The orthant's ratio test on a case worked by hand: ``lambda = (2, 4, 8)``, ``du = (-1,
    -1, 3)``: the entries reach 0 at ``a = 2`` and ``4``, the step is ``2``; a direction
    with no negative entry is unlimited."""
    dims = ConeDims(3, ())
    scaling = NtScaling(dims, np.array([4.0, 16.0, 64.0]), np.array([1.0, 1.0, 1.0]))
    np.testing.assert_allclose(scaling.lam, [2.0, 4.0, 8.0])
    assert scaling.max_step(np.array([-1.0, -1.0, 3.0])) == pytest.approx(2.0)
    assert scaling.max_step(np.array([0.0, 1.0, 3.0])) == np.inf
    mixed = ConeDims(1, (2,))  # the orthant entry binds before the block
    scaling = NtScaling(mixed, mixed.identity(), mixed.identity())
    assert scaling.max_step(mixed.pack([-4.0], [-np.eye(2)])) == pytest.approx(0.25)
    assert scaling.max_step(mixed.pack([-1.0], [-4.0 * np.eye(2)])) == pytest.approx(0.25)


@INVARIANTS
@given(kind=st.sampled_from(sorted(programs.GENERATORS)), seed=seeds,
       cone=cones.filter(lambda cone: programs.symmetric_dimension(*cone) >= 2),
       equalities=st.sampled_from([0, 2]))
def test_newton_step_solves_the_linearised_embedding(kind, seed, cone, equalities):
    """One predictor-corrector step of the self-dual embedding from a random interior point,
    with or without equality constraints (kept in the KKT system): the direction satisfies
    the linearised equations ``A^T dy + G^T dz + c dtau = -rx``, ``A dx - b dtau = -ry``, ``G
    dx + ds - h dtau = -rz``, ``dkappa + c^T dx + b^T dy + h^T dz = -rt``, and the step is
    0.99 of the largest keeping ``s, z, tau, kappa`` in their cones (bisection), or 1."""
    instance = programs.GENERATORS[kind](seed, *cone)
    dims = ConeDims(instance.orthant, instance.blocks)
    rng = np.random.default_rng(seed)
    G = linear_map(sp.csr_matrix(instance.G))
    c, h = instance.c, instance.h
    p = min(equalities, len(c) - 1)
    A = sp.csr_matrix(rng.standard_normal((p, len(c))))
    b = rng.standard_normal(p)
    data = _Data(c, G, h, dims, A, b)
    x, y = rng.standard_normal(len(c)), rng.standard_normal(p)
    s, z = interior(rng, dims, 0.5), interior(rng, dims, 0.5)
    tau, kappa = rng.uniform(0.5, 2.0, 2)
    scaling = NtScaling(dims, s, z)
    residuals, _metrics = _residuals(data, x, y, s, z, tau, kappa, scaling)
    rx, ry, rz, rt = residuals
    kkt = _Kkt(G, scaling, DenseSchur(instance.G, dims)(scaling), 2, 1e-9, data.equalities)
    alpha, dx, dy, ds, dz, ds_scaled, dz_scaled, dtau, dkappa = _step(
        kkt, scaling, data, residuals, tau, kappa, 0.99)
    size = max(1.0, np.linalg.norm(rx), np.linalg.norm(rz), abs(rt), np.linalg.norm(ry))
    np.testing.assert_allclose(instance.G.T @ dz + A.T @ dy + c * dtau, -rx, atol=1e-8 * size)
    np.testing.assert_allclose(A @ dx - b * dtau, -ry, atol=1e-8 * size)
    np.testing.assert_allclose(instance.G @ dx + ds - h * dtau, -rz, atol=1e-8 * size)
    assert dkappa + c @ dx + b @ dy + h @ dz == pytest.approx(-rt, abs=1e-8 * size)
    np.testing.assert_allclose(ds_scaled, scaling.apply(ds, "W-T"), atol=1e-9 * max(
        1.0, np.linalg.norm(ds_scaled)))
    np.testing.assert_allclose(dz_scaled, scaling.apply(dz, "W"), atol=1e-9 * max(
        1.0, np.linalg.norm(dz_scaled)))
    largest = min(bisected_step(dims, s, ds), bisected_step(dims, z, dz),
                  tau / -dtau if dtau < 0 else np.inf,
                  kappa / -dkappa if dkappa < 0 else np.inf)
    assert alpha == pytest.approx(min(1.0, 0.99 * largest), rel=1e-6)


def symmetric_columns(rng, dims: ConeDims, n: int, sparse: bool):
    """``G`` (``dims.size x n``) whose PSD rows are ``vec`` of symmetric matrices: dense
    random ones, or (``sparse``) one symmetric entry pair per column, as cvxpy writes a
    matrix variable."""
    columns = []
    for _ in range(n):
        blocks = []
        for k in dims.s:
            if sparse:
                B = np.zeros((k, k))
                i, j = rng.integers(0, k, 2)
                B[i, j] = B[j, i] = rng.standard_normal()
            else:
                B = rng.standard_normal((k, k))
                B = B + B.T
            blocks.append(B)
        columns.append(dims.pack(rng.standard_normal(dims.l), blocks))
    return np.column_stack(columns)


@INVARIANTS
@given(cone=cones, seed=seeds, sparse=st.booleans(),
       form=st.sampled_from([None, "columns", "rows", "factored rows", "low rank"]))
def test_dense_schur_complement_is_g_transpose_inverse_hessian_g(cone, seed, sparse, form):
    """``DenseSchur`` gives ``G^T (W^T W)^-1 G``, recomputed column by column with
    ``NtScaling.inverse_hessian``, in each of its four forms and in the one it chooses."""
    dims = ConeDims(*cone)
    rng = np.random.default_rng(seed)
    G = symmetric_columns(rng, dims, 4, sparse)
    scaling = NtScaling(dims, interior(rng, dims), interior(rng, dims))
    H = DenseSchur(sp.csr_matrix(G), dims, form)(scaling)
    expected = G.T @ np.column_stack([scaling.inverse_hessian(g) for g in G.T])
    np.testing.assert_allclose(H, expected, atol=1e-9 * max(1.0, np.abs(expected).max()))
