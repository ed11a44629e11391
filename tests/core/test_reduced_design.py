"""The one projection of a polytope (tcscframe.reduction.reduced_design) on block-diagonal
vertices whose modes, residues and Gramians are known: modal truncation keeps the ranked modes
exactly, balanced truncation meets its Hankel-singular-value bound (Glover 1984)."""

import numpy as np
import pytest
import scipy.linalg as sla

from tcscframe.errors import ModelError
from tcscframe.reduction.reduced_design import (reduce_polytope, reduced_vertices_keep_modes,
                                                required_design_order)
from tcscframe.types import LinearModel


def _pair(zeta, hz):
    """The real 2 x 2 block of ``-zeta w_n +- j w_n sqrt(1 - zeta^2)`` and its upper eigenvalue."""
    wn = 2 * np.pi * hz
    sigma, wd = -zeta * wn, wn * np.sqrt(1 - zeta ** 2)
    return np.array([[sigma, wd], [-wd, sigma]]), complex(sigma, wd)


def _vertices(fast_real=(-3.0, -2.0)):
    """Two vertices, block-diagonal: a 1 Hz pair at 0.8 % (poorly damped), a 0.5 Hz pair at
    20 % (electromechanical), a 5 Hz pair at 20 % (out of band), a real pole at -3 or -2 and one
    at -0.5. Inputs and outputs touch the first state of every block (with weight 10 on the
    5 Hz pair), so a block's dominance (peak residue over |Re lambda|) is b c / |Re lambda|:
    the 5 Hz pair (100 / 6.28) ranks before -0.5 (2) and -2.5 (0.4, the mean)."""
    (p1, l1), (p2, l2), (p3, _) = _pair(0.008, 1.0), _pair(0.2, 0.5), _pair(0.2, 5.0)
    models = []
    for k, real in enumerate(fast_real):
        A = sla.block_diag(p1, p2, p3, [[real]], [[-0.5]])
        B = np.array([[1.0, 0, 1, 0, 10, 0, 1, 1]]).T
        models.append(LinearModel(A, B, B.T.copy(), np.array([[0.25]]),
                                  input_names=("u",), output_names=("y",), name=f"v{k}"))
    return models, l1, l2


def _frequency_response(model, s):
    return (model.C @ np.linalg.solve(s * np.eye(model.n_states) - model.A, model.B)
            + model.D)[0, 0]


def test_modal_reduction_keeps_the_ranked_modes_exactly():
    models, l1, l2 = _vertices()
    required = required_design_order(models)
    assert (required.order, required.poorly_damped, required.electromechanical) == (4, 1, 1)
    assert required.explain() == ("needs design_order >= 4: 1 mode(s) below 10% damping and 1 "
                                  "electromechanical mode(s) (0.1-2.5 Hz, below 30 %) must be "
                                  "kept")
    with pytest.raises(ModelError, match="design_order 3 is too small for the modal reduction: "
                                         "needs design_order >= 4"):
        reduce_polytope(models, 3)
    reduction = reduce_polytope(models, 5)
    assert reduction.order == 5 and reduction.method == "modal"
    assert [reason for _lam, reason in reduction.kept] == ["poorly damped", "electromechanical",
                                                          "dominant"]
    kept = [lam for lam, _reason in reduction.kept]
    assert abs(kept[0].real - l1.real) < 1e-12 and abs(abs(kept[0].imag) - l1.imag) < 1e-9
    assert abs(kept[1].real - l2.real) < 1e-12 and abs(abs(kept[1].imag) - l2.imag) < 1e-9
    assert kept[2] == pytest.approx(-0.5)
    expected = np.sort_complex(np.array([l1, l1.conjugate(), l2, l2.conjugate(), -0.5]))
    for full, reduced in zip(models, reduction.models):
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(reduced.A)), expected,
                                   atol=1e-9)
        # modal truncation: the reduced transfer function is the kept blocks' sum, plus D
        block = lambda A, b, s: (b @ np.linalg.solve(s * np.eye(len(b)) - A, b))  # noqa: E731
        s = 0.3 + 2j
        by_hand = (block(full.A[:2, :2], np.array([1.0, 0]), s)
                   + block(full.A[2:4, 2:4], np.array([1.0, 0]), s) + 1 / (s + 0.5) + 0.25)
        assert _frequency_response(reduced, s) == pytest.approx(by_hand, rel=1e-10)
        assert reduced.state_names == tuple(f"modal{k}" for k in range(5))
        assert (reduced.input_names, reduced.output_names, reduced.name) == \
            (("u",), ("y",), full.name)
        assert reduced.metadata["reduced_from"] == 8
    # at order 5 the 5 Hz pair, most dominant, does not fit and is passed over for -0.5; at
    # order 6 it is kept
    six = reduce_polytope(models, 6)
    assert [reason for _, reason in six.kept] == ["poorly damped", "electromechanical",
                                                  "dominant"]
    assert abs(six.kept[2][0].imag) == pytest.approx(2 * np.pi * 5.0 * np.sqrt(1 - 0.04))
    # every mode below 30 % is poorly damped at force_damping 0.3; a narrow band around the
    # 0.5 Hz pair's damped frequency holds it alone
    wide = required_design_order(models, force_damping=0.3)
    assert (wide.order, wide.poorly_damped, wide.electromechanical) == (6, 3, 0)
    f2 = l2.imag / (2 * np.pi)
    narrow = required_design_order(models, band_hz=(0.9 * f2, 1.1 * f2))
    assert (narrow.order, narrow.poorly_damped, narrow.electromechanical) == (4, 1, 1)


def test_the_kept_modes_are_found_in_every_reduced_vertex():
    models, l1, l2 = _vertices()
    reduction = reduce_polytope(models, 5)
    matched = reduced_vertices_keep_modes(models, reduction.models, specification_damping=0.3)
    assert set(matched) == {"v0", "v1"}
    for rows in matched.values():
        assert sorted(full.imag for full, _, _ in rows) == pytest.approx(sorted([l2.imag,
                                                                                 l1.imag]))
        assert len(rows) == 2
        for full, nearest, distance in rows:
            assert full.imag > 0 and nearest == pytest.approx(full, abs=1e-9)
            assert distance == pytest.approx(abs(nearest - full) / abs(full)) and distance < 1e-9
    f2 = l2.imag / (2 * np.pi)
    banded = reduced_vertices_keep_modes(models, reduction.models, band_hz=(0.9 * f2, 1.1 * f2))
    assert all([full for full, _, _ in rows] == pytest.approx([l2]) for rows in banded.values())
    # an inexact reduction: the distance is relative to the full eigenvalue
    balanced = reduce_polytope(models, 4, "balanced")
    for rows in reduced_vertices_keep_modes(models, balanced.models).values():
        for full, nearest, distance in rows:
            assert distance == pytest.approx(abs(nearest - full) / abs(full), rel=1e-12)
            assert abs(nearest - full) > 0
    # below the 0.8 % pair's damping nothing is listed; above 20 % the 0.5 Hz pair joins
    only = reduced_vertices_keep_modes(models, reduction.models, specification_damping=0.1)
    assert all(len(rows) == 1 and rows[0][0].imag == pytest.approx(l1.imag)
               for rows in only.values())


def test_balanced_reduction_meets_the_hankel_bound():
    models, _, _ = _vertices()
    model = models[0]
    P = sla.solve_continuous_lyapunov(model.A, -model.B @ model.B.T)
    Q = sla.solve_continuous_lyapunov(model.A.T, -model.C.T @ model.C)
    hankel = np.sort(np.sqrt(np.abs(np.linalg.eigvals(P @ Q))))[::-1]
    reduction = reduce_polytope([model], 4, "balanced")
    assert reduction.method == "balanced" and reduction.order == 4
    np.testing.assert_allclose(reduction.hankel_singular_values, hankel, rtol=1e-6)
    np.testing.assert_allclose(reduction.W.T @ reduction.V, np.eye(4), atol=1e-8)
    reduced = reduction.models[0]
    assert reduced.state_names == tuple(f"balanced{k}" for k in range(4))
    bound = 2 * hankel[4:].sum()
    for w in np.logspace(-2, 2, 60):
        error = abs(_frequency_response(model, 1j * w) - _frequency_response(reduced, 1j * w))
        assert error <= bound * (1 + 1e-6), w
    # the bound is not empty: the first neglected singular value is reached at some frequency
    assert max(abs(_frequency_response(model, 1j * w) - _frequency_response(reduced, 1j * w))
               for w in np.logspace(-2, 2, 400)) >= hankel[4] * 0.5


def test_balanced_reduction_is_invariant_under_a_diagonal_scaling_and_shifts_unstable_poles():
    """Hankel singular values are invariant under a state similarity (here a diagonal one over
    six decades); an unstable vertex is reduced through ``A - s I`` with ``s`` 1 % beyond its
    rightmost pole plus 1e-6, whose Gramians are computed here directly."""
    models, _, _ = _vertices()
    model = models[0]
    D = np.logspace(-3, 3, 8)
    scaled = LinearModel(model.A * D[:, None] / D[None, :], model.B * D[:, None],
                         model.C / D[None, :], model.D)
    np.testing.assert_allclose(reduce_polytope([scaled], 4, "balanced").hankel_singular_values,
                               reduce_polytope([model], 4, "balanced").hankel_singular_values,
                               rtol=1e-6)
    A = model.A.copy()
    A[6, 6] = 0.2  # unstable
    unstable = LinearModel(A, model.B, model.C, model.D)
    shifted = A - (1.01 * 0.2 + 1e-6) * np.eye(8)
    P = sla.solve_continuous_lyapunov(shifted, -model.B @ model.B.T)
    Q = sla.solve_continuous_lyapunov(shifted.T, -model.C.T @ model.C)
    hankel = np.sort(np.sqrt(np.abs(np.linalg.eigvals(P @ Q))))[::-1]
    np.testing.assert_allclose(reduce_polytope([unstable], 3, "balanced").hankel_singular_values,
                               hankel, rtol=1e-9)
    assert reduce_polytope([unstable], 1, "balanced").order == 1


def test_balanced_reduction_refuses_an_order_above_the_gramians_rank():
    models, _, _ = _vertices()
    model = models[0]
    B = model.B.copy()
    B[6:] = 0.0  # the two real poles are uncontrollable: the Gramians' product has rank 6
    blind = LinearModel(model.A, B, model.C, model.D)
    with pytest.raises(ModelError, match=r"design_order 7 exceeds the numerical order of the "
                                         r"summed Gramians \(6\)"):
        reduce_polytope([blind], 7, "balanced")
    assert reduce_polytope([blind], 6, "balanced").order == 6


def test_orders_and_methods_outside_the_range_are_refused():
    models, _, _ = _vertices()
    with pytest.raises(ModelError, match=r"design_order must lie in 1\.\.7 \(the plant has 8 "
                                         r"states\), got 8"):
        reduce_polytope(models, 8)
    with pytest.raises(ModelError, match="got 0"):
        reduce_polytope(models, 0)
    with pytest.raises(ValueError, match="method must be one of"):
        reduce_polytope(models, 4, "hankel")


def _pairs_only(hz=(3.0, 4.0, 5.0, 6.0), weights=(4.0, 3.0, 2.0, 1.0)):
    """Four complex pairs at 40 % damping (none forced: all ranked by dominance), the input and
    output touching the first state of each with ``weights``: the dominance ``w^2 / |Re|``
    ranks them 3, 4, 5, 6 Hz."""
    blocks = [_pair(0.4, f) for f in hz]
    A = sla.block_diag(*(block for block, _ in blocks))
    B = np.zeros((8, 1))
    B[0::2, 0] = weights
    model = LinearModel(A, B, B.T.copy(), np.zeros((1, 1)), input_names=("u",),
                        output_names=("y",), name="pairs")
    return model, [lam for _, lam in blocks]


def test_modal_reduction_short_of_a_pair_reports_its_true_order():
    from tcscframe.reduction.reduced_design import ReducedOrderWarning

    model, eigenvalues = _pairs_only()
    with pytest.warns(ReducedOrderWarning, match="design_order 7 asked, reduced order 6"):
        seven = reduce_polytope([model], 7)
    assert seven.order == 6 and seven.requested_order == 7 and seven.models[0].n_states == 6
    assert "no larger reduction exists below the full 8 states" in seven.note
    expected = np.sort_complex(np.array([z for lam in eigenvalues[:3]
                                         for z in (lam, lam.conjugate())]))
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(seven.models[0].A)), expected,
                               atol=1e-9)
    with pytest.warns(ReducedOrderWarning, match="design_order 4 keeps the next pair"):
        assert reduce_polytope([model], 3).order == 2
    # an order the pairs fill exactly: no note, no warning
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", ReducedOrderWarning)
        six = reduce_polytope([model], 6)
    assert (six.order, six.requested_order, six.note) == (6, 6, "")


def test_reduce_then_design_records_the_true_design_order_and_why():
    from tcscframe.lti.polytope import VertexPolytope
    from tcscframe.reduction.reduced_design import ReducedOrderWarning, reduce_then_design
    from tcscframe.types import DesignResult, Specification

    class Hull(VertexPolytope):
        name = "hull"

        def _load_vertices(self):
            return list(self._input_models)

    model, _ = _pairs_only()
    seen = []

    def design(models, specification):
        seen.append(models[0].n_states)
        return DesignResult("refused", specification, None, None, (), "infeasible", "refused")

    with pytest.warns(ReducedOrderWarning):
        result = reduce_then_design(design, Hull(models=[model]), Specification(0.05), None,
                                    order=7)
    assert seen == [6]
    assert result.diagnostics["design_order"] == 6
    assert result.diagnostics["requested_design_order"] == 7
    assert "reduced order 6" in result.diagnostics["design_order_note"]
    assert result.message.startswith("design on the reduced polytope (order 6, modal; "
                                     "design_order 7 asked, reduced order 6")
