"""``G x`` and ``G^T z`` from the factored LMI terms (``tcscframe_solvers.products``) equal the
sparse products of the stacked ``F_k`` on random vectors, for every kind of LMI the project
builds: the dstab-lmi design's stages 1 and 2, the verification LMI (balanced, with its
best-margin relaxation), the modal LMIs (block and dense Lyapunov matrix) and the
vertex-dependent test. The problems are recorded from the real code paths by a backend that
solves them with ``ipm`` and keeps a copy."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.analysis.certificates import verify_vertex_dependent
from tcscframe.analysis.verification import verify
from tcscframe.lti.loops import closed_loop
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.registry import get_registry
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe.types import Specification
from tcscframe_solvers.ipm_front import lmi_cone_form
from tcscframe_solvers.products import FactoredProducts
from tcscframe_solvers.schur import StructuredSchur

REGISTRY = get_registry()


class Hull(VertexPolytope):
    name = "products-hull"


class Recording:
    """The ``ipm`` backend, keeping every LMI problem it is given."""

    def __init__(self):
        self.backend = REGISTRY.create_backend("ipm")
        self.problems = []

    def __getattr__(self, name):
        return getattr(self.backend, name)

    def solve_lmi(self, problem, *, verbose=False):
        self.problems.append(problem)
        return self.backend.solve_lmi(problem, verbose=verbose)


@pytest.fixture(scope="module")
def problems():
    recorder = Recording()
    polytope = Hull(models=synthetic_polytope(4, 3, 0.02, seed=1))
    specification = Specification(0.05)
    design = REGISTRY.create("synthesiser", "dstab-lmi", {"diagnose": False}).synthesise(
        polytope, specification, recorder)
    assert design.feasible, design.message
    kinds = {"design": len(recorder.problems)}
    for method in ("balanced", "modal-blocks", "modal-dense"):
        verify(design.controller, polytope, specification, recorder, interior_samples=0,
               method=method)
        kinds[method] = len(recorder.problems)
    verify_vertex_dependent(design.controller, polytope, specification, recorder)
    kinds["vertex-dependent"] = len(recorder.problems)
    # every kind contributed at least one problem
    counts = list(kinds.values())
    assert counts[0] >= 2 and all(b > a for a, b in zip(counts, counts[1:])), kinds
    return recorder.problems


def test_factored_products_equal_the_sparse_ones(problems):
    rng = np.random.default_rng(3)
    for problem in problems:
        _c, G, _h, _dims = lmi_cone_form(problem)
        products = FactoredProducts(StructuredSchur(problem.cone_program().factored))
        assert products.shape == G.shape
        # the factored path carries the matrix unknowns (not everything left to F's columns)
        assert any(groups for _o, _k, groups, *_rest in products.blocks), problem.name
        for _ in range(3):
            x = rng.standard_normal(G.shape[1])
            z = rng.standard_normal(G.shape[0])
            expected_x, expected_z = G @ x, G.T @ z
            assert np.linalg.norm(products.matvec(x) - expected_x) <= \
                1e-12 * np.linalg.norm(expected_x), problem.name
            assert np.linalg.norm(products.rmatvec(z) - expected_z) <= \
                1e-12 * np.linalg.norm(expected_z), problem.name


def test_structured_schur_complement_equals_the_sparse_formula(problems):
    """``H = sum_k F_k^T (V_k kron V_k) F_k`` at random positive definite ``V_k``."""
    rng = np.random.default_rng(4)
    for problem in problems:
        structure = StructuredSchur(problem.cone_program().factored)
        V_list = []
        for block in structure.blocks:
            factor = rng.standard_normal((block.k, block.k))
            V_list.append(factor @ factor.T + block.k * np.eye(block.k))
        dense = sum(block.F.T @ (np.kron(V, V) @ block.F.toarray())
                    for block, V in zip(structure.blocks, V_list))
        H = structure.schur(V_list)
        assert np.linalg.norm(H - dense) <= 1e-12 * np.linalg.norm(dense), problem.name
