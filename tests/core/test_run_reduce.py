"""The reduce stage (tcscframe.run.reduce) on a context holding only the reduction and
validation sections, with a controller whose Hankel singular values and closed loops are known.

The controller ``K(s) = 9/(s + 1) + 0.01 w^2/(s^2 + 2 zeta w s + w^2)`` (``w = 10 rad/s``,
``zeta = 0.1``) is diagonal in its two parts; its Hankel singular values are computed here with
scipy's Lyapunov solver (tests/support). The plants neither reach nor see the controller
(``B = 0``, ``C = 0``): every closed loop is ``blkdiag(A_plant, A_controller)``, so a controller
meets a sector of 0.25 around plants at 0.3 exactly when its own poles do: the order-1
reduction (one real pole) does, the full controller (its pair at 0.1) does not.
"""

import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from support.independent import hankel_singular_values, loop_min_damping, min_damping
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.types import LinearModel, Specification

W, ZETA = 10.0, 0.1


class Hull(VertexPolytope):
    name = "hull"


def _controller():
    A = np.zeros((3, 3))
    A[0, 0] = -1.0
    A[1:, 1:] = [[0.0, 1.0], [-W ** 2, -2 * ZETA * W]]
    B = np.array([[3.0], [0.0], [0.1 * W]])
    C = np.array([[3.0, 0.1 * W, 0.0]])
    return LinearModel(A, B, C, input_names=("y",), output_names=("u",), name="K")


def _plant(zeta, name):
    sigma, wd = -zeta * 2.0, 2.0 * np.sqrt(1 - zeta ** 2)
    return LinearModel(np.array([[sigma, wd], [-wd, sigma]]), np.zeros((2, 1)),
                       np.zeros((1, 2)), input_names=("u",), output_names=("y",), name=name)


def _uncertainty():
    models = (_plant(0.3, "v0"), _plant(0.35, "v1"))
    return SimpleNamespace(uncertainty=Hull(models=list(models)), vertices=models)


def _context(reduction, **validation):
    from tcscframe.registry import get_registry
    from tcscframe.schema import ReductionSpec, ValidationSpec

    messages = []
    experiment = SimpleNamespace(reduction=ReductionSpec(**reduction),
                                 validation=ValidationSpec(**validation), plant=None,
                                 operating_points=[])
    return SimpleNamespace(experiment=experiment, registry=get_registry(),
                           progress=messages.append, messages=messages)


@pytest.fixture(scope="module")
def backend():
    from tcscframe.registry import get_registry

    return get_registry().create_backend("auto")


def test_a_fixed_order_is_reduced_and_compared_at_that_order(backend):
    from tcscframe.run.reduce import reduce

    context = _context({"name": "balanced-truncation", "order": 2,
                        "compare": ["residualisation"]})
    outcome = reduce(context, _controller(), _uncertainty(), Specification(0.25), backend)
    assert outcome.reducer == "balanced-truncation" and outcome.order_selection is None
    chosen = outcome.chosen
    assert (chosen.method, chosen.original_order, chosen.order) == ("balanced-truncation", 3, 2)
    # Glover's bound: twice the discarded Hankel singular value, computed here
    hsv = hankel_singular_values(_controller())
    assert chosen.error_bound == pytest.approx(2 * hsv[2], rel=1e-6)
    assert chosen.hinf_error <= chosen.error_bound * (1 + 1e-6)
    assert list(outcome.comparison) == ["residualisation"]
    other = outcome.comparison["residualisation"]
    assert other.method == "residualisation" and other.order == 2
    assert context.messages == [f"reduction 'balanced-truncation': order 3 -> 2, H-inf "
                                f"error {chosen.hinf_error:.3g}"]


def test_the_error_bound_selects_the_smallest_order_within_the_tolerance(backend):
    from tcscframe.run.reduce import reduce

    hsv = hankel_singular_values(_controller())
    # orders 1 and 2 discard (hsv[1] + hsv[2]) and hsv[2]: a tolerance between the two
    # bounds admits order 2 only
    tolerance = float(np.sqrt(2 * hsv[2] * 2 * (hsv[1] + hsv[2])))
    assert 2 * hsv[2] < tolerance < 2 * (hsv[1] + hsv[2])
    context = _context({"name": "balanced-truncation",
                        "selection": {"orders": [1, 2], "criterion": "error-bound",
                                      "tolerance": tolerance}})
    outcome = reduce(context, _controller(), _uncertainty(), Specification(0.25), backend)
    assert outcome.chosen.order == 2
    trace = outcome.order_selection
    assert trace["criterion"] == f"error bound <= {tolerance:g}"
    assert trace["selected_order"] == 2
    assert [c["passed"] for c in trace["candidates"]] == [False, True]
    assert outcome.comparison == {}


def test_the_verification_criterion_selects_the_smallest_order_that_meets_the_region(backend):
    from tcscframe.run.reduce import reduce

    assert min_damping(_controller().A) == pytest.approx(ZETA)
    context = _context({"name": "balanced-truncation",
                        "selection": {"orders": [1, 3], "criterion": "verification"}},
                       interior_samples=5)
    outcome = reduce(context, _controller(), _uncertainty(), Specification(0.25), backend)
    # order 1 keeps one real pole: every closed loop's least damping is the plants' 0.3
    assert outcome.chosen.order == 1
    assert np.linalg.eigvals(outcome.chosen.controller.A).real < 0
    trace = outcome.order_selection
    assert trace["selected_order"] == 1 and trace["criterion"].startswith("verification")
    assert [c["order"] for c in trace["candidates"]] == [1]
    assert loop_min_damping(_uncertainty().vertices, outcome.chosen.controller) == \
        pytest.approx(0.3)
    # only the full order is asked for: its pair at 0.1 is outside the sector, none passes
    full_only = _context({"name": "balanced-truncation",
                          "selection": {"orders": [3], "criterion": "verification"}})
    with pytest.warns(UserWarning, match="NO ORDER in"):
        refused = reduce(full_only, _controller(), _uncertainty(), Specification(0.25),
                         backend)
    assert refused.order_selection["selected_order"] is None
    assert [c["passed"] for c in refused.order_selection["candidates"]] == [False]
    # the fallback is the largest order tried: the full controller, at its own 0.1
    assert refused.chosen.order == 3
    assert loop_min_damping(_uncertainty().vertices, refused.chosen.controller) == \
        pytest.approx(ZETA)


def test_the_engineer_specification_is_judged_on_the_vertices(backend):
    """Target: the modes of 0.1-1 Hz at 25 % (the plants' 0.32 Hz pairs, at 30 and 35 %, left
    alone by the controller); the other modes of the 0.1-2.5 Hz band may not fall below the
    lowest target: the full controller's own 1.6 Hz pair at 10 % does, the order-1 reduction
    has none."""
    from tcscframe.run.reduce import reduce

    modes = {"targets": [{"band_hz": [0.1, 1.0], "min_damping_ratio": 0.25}]}
    context = _context({"name": "balanced-truncation",
                        "selection": {"orders": [1, 3], "criterion": "engineer-specification"}},
                       modes=modes)
    outcome = reduce(context, _controller(), _uncertainty(), Specification(0.05), backend)
    assert outcome.chosen.order == 1
    trace = outcome.order_selection
    assert trace["selected_order"] == 1
    assert trace["candidates"][0]["passed"] is True and trace["candidates"][0]["lost"] == []
    full_only = _context({"name": "balanced-truncation",
                          "selection": {"orders": [3], "criterion": "engineer-specification"}},
                         modes=modes)
    with pytest.warns(UserWarning, match="at order 3 it loses "):
        refused = reduce(full_only, _controller(), _uncertainty(), Specification(0.05),
                         backend)
    assert refused.order_selection["selected_order"] is None
    # the controller's pair, at both vertices (the only judged models: no validation plant)
    lost = refused.order_selection["candidates"][0]["lost"]
    assert [(r["point"], r["role"]) for r in lost] == [("v0", "controller"),
                                                      ("v1", "controller")]
    for record in lost:
        assert record["frequency_hz"] == pytest.approx(W * np.sqrt(1 - ZETA ** 2) / (2 * np.pi))
        assert record["damping_ratio"] == pytest.approx(ZETA)
        assert record["required_damping_ratio"] == 0.25


def _coupled():
    """The same plants, reaching and seeing the controller through 0.1: a loop-weighted
    reducer has non-zero weights."""
    models = tuple(LinearModel(m.A, np.array([[0.1], [0.0]]), np.array([[0.1, 0.0]]),
                               input_names=("u",), output_names=("y",), name=m.name)
                   for m in _uncertainty().vertices)
    return SimpleNamespace(uncertainty=Hull(models=list(models)), vertices=models)


def test_the_reducers_parameters_and_the_plants_are_passed_on(backend):
    """``closed-loop-weighted`` weights by the loops with the vertices (it refuses to reduce
    without them). Around plants that see nothing the input weight ``G (I - K G)^-1`` is
    zero: the default two-sided weighting has no controllable state left, the section's
    ``weighting: output`` (``W_o = I``) works."""
    from tcscframe.errors import ConfigurationError, ReductionError
    from tcscframe.run.reduce import reduce

    spec = Specification(0.25)
    for reduction in ({"order": 2}, {"selection": {"orders": [2], "criterion": "error-bound",
                                                   "tolerance": 1.0}}):
        output = _context({"name": "closed-loop-weighted",
                           "parameters": {"weighting": "output"}, **reduction})
        chosen = reduce(output, _controller(), _uncertainty(), spec, backend).chosen
        assert chosen.order == 2
        assert chosen.notes == ("closed-loop weighted (output, stability-preserving Gramians) "
                                "balanced truncation over 2 plant models")
        two_sided = _context({"name": "closed-loop-weighted", **reduction})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the selection's "NO ORDER" warning
            with pytest.raises(ReductionError, match="exceeds the numerical order 0") as error:
                reduce(two_sided, _controller(), _uncertainty(), spec, backend)
        if "selection" in reduction:
            # every order refused: a one-line error naming them, not a crash on no result
            assert str(error.value).startswith(
                "reducer 'closed-loop-weighted' reduced the controller at none of the orders "
                "[2]: order 2: order 2 exceeds the numerical order 0")
    both = _context({"name": "closed-loop-weighted",
                     "selection": {"orders": [2, 1], "criterion": "error-bound",
                                   "tolerance": 1.0}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ReductionError) as error:
            reduce(both, _controller(), _uncertainty(), spec, backend)
    assert str(error.value).startswith("reducer 'closed-loop-weighted' reduced the controller "
                                       "at none of the orders [1, 2]: order 1: ")
    assert "; order 2: order 2 exceeds" in str(error.value)
    wrong = _context({"name": "balanced-truncation", "parameters": {"nonsense": 1},
                      "order": 2})
    with pytest.raises(ConfigurationError, match="nonsense: Extra inputs are not permitted"):
        reduce(wrong, _controller(), _uncertainty(), spec, backend)
    # the comparison reducers get the vertices too
    compared = _context({"name": "balanced-truncation", "order": 2,
                         "compare": ["closed-loop-weighted"]})
    other = reduce(compared, _controller(), _coupled(), spec, backend).comparison[
        "closed-loop-weighted"]
    assert other.order == 2 and other.notes.endswith("over 2 plant models")


def test_the_verification_criterion_solves_with_the_designs_backend(backend):
    from tcscframe.registry import get_registry
    from tcscframe.run.reduce import reduce

    class Counting:
        def __init__(self, inner, solves):
            self.inner, self.solves = inner, solves

        def __getattr__(self, name):
            return getattr(self.inner, name)

        def solve_lmi(self, problem, *, verbose=False):
            self.solves.append(problem.name)
            return self.inner.solve_lmi(problem, verbose=verbose)

    design, elsewhere = [], []
    context = _context({"name": "balanced-truncation",
                        "selection": {"orders": [1], "criterion": "verification"}})
    registry = get_registry()
    context.registry = SimpleNamespace(
        create=registry.create,
        create_backend=lambda *args: Counting(registry.create_backend(*args), elsewhere))
    outcome = reduce(context, _controller(), _uncertainty(), Specification(0.25),
                     Counting(backend, design))
    assert outcome.chosen.order == 1
    assert design and elsewhere == []
