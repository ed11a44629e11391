"""Design on a reduced polytope, certify on the full one (tcscframe.reduction.reduced_design.
reduce_then_design and certify_on_polytope) with a given design and vertices whose closed loops
are known.

Every vertex is block diagonal: a 2 rad/s pair at 20 % damping and a real pole at -3 or -2 (the
two vertices). The given controller ``xc' = -xc``, ``u = xc`` sees nothing (``Bc = 0``), so
every closed loop, at a vertex or an interior point, is ``blkdiag(A_plant, -1)``: its poles are
the pair, the real pole and -1, its smallest damping ratio 0.2. A specification below 0.2 is
therefore certified (each block is normal: ``X = I`` is a common Lyapunov matrix, Chilali &
Gahinet 1996), one above it missed at every checked model.
"""

import time
from types import SimpleNamespace

import numpy as np
import pytest

from tcscframe.lti.polytope import VertexPolytope
from tcscframe.reduction.reduced_design import (VERDICT_CERTIFIED, certify_on_polytope,
                                                reduce_then_design)
from support.independent import min_damping
from tcscframe.types import DesignResult, LinearModel, Specification

ZETA, OMEGA = 0.2, 2.0


class Hull(VertexPolytope):
    name = "hull"

    def _load_vertices(self):
        return list(self._input_models)


def _vertices(zetas=(ZETA, ZETA)):
    models = []
    for k, (real, zeta) in enumerate(zip((-3.0, -2.0), zetas)):
        sigma, wd = -zeta * OMEGA, OMEGA * np.sqrt(1 - zeta ** 2)
        A = np.zeros((3, 3))
        A[:2, :2], A[2, 2] = [[sigma, wd], [-wd, sigma]], real
        models.append(LinearModel(A, np.array([[1.0], [0.0], [1.0]]),
                                  np.array([[1.0, 0.0, 1.0]]), input_names=("u",),
                                  output_names=("y",), name=f"v{k}"))
    return models


def _controller(order=1):
    return LinearModel(-np.eye(order), np.zeros((order, 1)), np.ones((1, order)),
                       input_names=("y",), output_names=("u",), name="given",
                       metadata={"designed_by": "test"})


class GivenDesign:
    """A design that returns ``controller`` (or fails with ``message``) and records what it
    was given."""

    def __init__(self, controller=None, message="given"):
        self.controller, self.message, self.calls = controller, message, []
        self.certificate = None

    def __call__(self, models, specification):
        self.calls.append((tuple(models), specification))
        if self.controller is None:
            return DesignResult("given", specification, None, self.certificate, (),
                                "infeasible", self.message, {"inner": 1})
        return DesignResult("given", specification, self.controller, None, (), "feasible",
                            self.message, {"inner": 2})


@pytest.fixture(scope="module")
def backend():
    from tcscframe.registry import get_registry

    return get_registry().create_backend("auto")


def test_a_controller_meeting_the_specification_is_certified_on_the_full_polytope(backend):
    design = GivenDesign(_controller())
    spec = Specification(0.15)
    started = time.perf_counter()
    result = reduce_then_design(design, Hull(models=_vertices()), spec, backend, order=2,
                                design_margin=0.02, interior_samples=4, seed=3,
                                name="rd")
    elapsed = time.perf_counter() - started
    assert result.status == "feasible" and result.certificate.feasible, result.message
    assert result.synthesiser == "rd" and result.specification == spec
    # the design saw the two reduced vertices (order 2: the pair) and zeta_0 + the margin
    (models, inner_spec), = design.calls
    assert [m.n_states for m in models] == [2, 2]
    for model in models:
        np.testing.assert_allclose(sorted(np.linalg.eigvals(model.A).imag),
                                   [-OMEGA * np.sqrt(1 - ZETA ** 2), OMEGA * np.sqrt(1 - ZETA ** 2)])
    assert inner_spec.min_damping_ratio == pytest.approx(0.17)
    assert result.message == ("designed at order 2 (modal), controller of order 1 certified "
                              f"on the 3-state polytope ({result.certificate.condition})")
    controller = result.controller
    assert controller.name == "rd" and controller.state_names == ("xc0",)
    assert controller.input_names == ("y",) and controller.output_names == ("u",)
    assert dict(controller.metadata) == {"designed_by": "test", "design_order": 2,
                                         "model_reduction": "modal"}
    np.testing.assert_array_equal(controller.A, [[-1.0]])
    d = result.diagnostics
    assert d["verdict"] == VERDICT_CERTIFIED and d["certified"] is True
    assert d["route"] == "reduce-design-certify"
    assert (d["n_states"], d["n_vertices"], d["design_order"], d["controller_order"]) == \
        (3, 2, 2, 1)
    assert d["model_reduction"] == "modal" and d["reduced_design"] == {"inner": 2}
    assert d["design_min_damping_ratio"] == pytest.approx(0.17)
    assert d["certificate_is_verification"] is True
    assert d["certificate_message"] == result.certificate.message
    # the kept mode: the mean's pair, at 20 % (electromechanical: 0.32 Hz, below 30 %)
    (re, im, why), = d["kept_modes"]
    assert complex(re, abs(im)) == pytest.approx(complex(-ZETA * OMEGA,
                                                         OMEGA * np.sqrt(1 - ZETA ** 2)))
    # every closed loop's least damped pole is the pair: 0.2 at the vertices and inside
    assert set(d["min_damping_ratio_by_kind"]) == {"vertex", "interior"}
    for value in d["min_damping_ratio_by_kind"].values():
        assert value == pytest.approx(ZETA)
    for key in ("design_time_s", "certification_time_s", "wall_time_s", "reduction_time_s"):
        assert 0 <= d[key] <= elapsed
    assert d["wall_time_s"] >= d["design_time_s"] + d["certification_time_s"]


def test_the_design_margin_is_capped_below_one(backend):
    design = GivenDesign(_controller())
    reduce_then_design(design, Hull(models=_vertices()), Specification(0.15), backend,
                       order=2, design_margin=0.9, interior_samples=0)
    assert design.calls[0][1].min_damping_ratio == 0.99
    # by default no margin, and the design is named reduced-design
    result = reduce_then_design(design, Hull(models=_vertices()), Specification(0.15),
                                backend, order=2, interior_samples=0)
    assert design.calls[1][1].min_damping_ratio == 0.15
    assert result.synthesiser == "reduced-design" and result.controller.name == \
        "reduced-design"


def test_the_interior_points_are_the_seeds(backend):
    """Vertices whose pairs are at 20 and 30 %: an interior point's least damping depends on
    its weights, so the points checked are those of the seed asked for (and 50 with seed 0
    by default), each checked here by its own eigenvalues."""
    polytope = Hull(models=_vertices((0.2, 0.3)))
    design = GivenDesign(_controller())
    for kwargs, (count, seed) in (({"interior_samples": 4, "seed": 3}, (4, 3)), ({}, (50, 0))):
        result = reduce_then_design(design, polytope, Specification(0.15), backend, order=2,
                                    **kwargs)
        expected = min(min_damping(m.A) for m in polytope.sample(count, seed))
        assert result.diagnostics["min_damping_ratio_by_kind"]["interior"] == \
            pytest.approx(expected, rel=1e-9)
        assert result.diagnostics["min_damping_ratio_by_kind"]["vertex"] == pytest.approx(0.2)


def test_the_designed_controllers_feedthrough_is_kept(backend):
    controller = LinearModel(-np.eye(1), np.zeros((1, 1)), np.ones((1, 1)), [[1e-3]],
                             input_names=("y",), output_names=("u",))
    result = reduce_then_design(GivenDesign(controller), Hull(models=_vertices()),
                                Specification(0.15), backend, order=2, interior_samples=0)
    assert result.certificate.feasible, result.message
    np.testing.assert_array_equal(result.controller.D, [[1e-3]])


def test_a_controller_missing_the_specification_names_where(backend):
    design = GivenDesign(_controller())
    result = reduce_then_design(design, Hull(models=_vertices()), Specification(0.25),
                                backend, order=2, interior_samples=6, seed=1)
    assert result.controller is None and result.status == "infeasible"
    assert result.diagnostics["uncertified_min_damping_ratio"] == pytest.approx(ZETA)
    assert "verdict" not in result.diagnostics
    assert result.message.startswith(
        "the order-1 controller designed on the reduced polytope (order 2, modal) misses the "
        "specification on the full-order polytope (3 states): outside the region at v0, v1, "
        "interior-0, interior-1, interior-2 and 3 more (minimum damping 20.00%); ")
    assert result.message.endswith("; try a larger design_order or a design_margin")
    assert result.certificate.message in result.message
    assert result.synthesiser == "reduced-design"
    assert result.specification == Specification(0.25)
    few = reduce_then_design(design, Hull(models=_vertices()), Specification(0.25), backend,
                             order=2, interior_samples=0)
    assert "outside the region at v0, v1 (minimum damping 20.00%)" in few.message
    # five names are listed, the rest counted: 5 and 6 models outside, then the default 50
    for samples, tail in ((3, "interior-2 (minimum"), (4, "interior-2 and 1 more (minimum")):
        listed = reduce_then_design(design, Hull(models=_vertices()), Specification(0.25),
                                    backend, order=2, interior_samples=samples)
        assert f"outside the region at v0, v1, interior-0, interior-1, {tail}" in \
            listed.message
    default = reduce_then_design(design, Hull(models=_vertices()), Specification(0.25),
                                 backend, order=2)
    assert "interior-2 and 47 more (minimum" in default.message


def test_a_failed_design_on_the_reduced_polytope_is_reported(backend):
    from tcscframe.types import Certificate

    design = GivenDesign(None, "no controller")
    design.certificate = Certificate(False, "inner", Specification(0.15), {}, {}, {}, None,
                                     "inner")
    started = time.perf_counter()
    result = reduce_then_design(design, Hull(models=_vertices()), Specification(0.15),
                                backend, order=2, method="balanced")
    assert result.controller is None and result.status == "infeasible"
    assert result.message == ("design on the reduced polytope (order 2, balanced) failed: "
                              "no controller")
    assert result.diagnostics["reduced_design"] == {"inner": 1}
    assert result.diagnostics["model_reduction"] == "balanced"
    assert result.diagnostics["kept_modes"] == []  # a modal reduction would list its pair
    assert result.certificate is design.certificate
    assert result.synthesiser == "reduced-design"
    assert result.specification == Specification(0.15)
    assert "certification_time_s" not in result.diagnostics
    assert result.diagnostics["wall_time_s"] >= result.diagnostics["design_time_s"]
    assert result.diagnostics["wall_time_s"] <= time.perf_counter() - started


def test_the_designed_controller_is_reduced_to_the_asked_order(backend):
    class Truncate:
        """Keeps the first ``order`` states (the controller is diagonal: exact)."""

        def __init__(self):
            self.orders = []

        def reduce(self, controller, order):
            self.orders.append(order)
            return SimpleNamespace(controller=LinearModel(
                controller.A[:order, :order], controller.B[:order], controller.C[:, :order],
                controller.D, input_names=controller.input_names,
                output_names=controller.output_names))

    design, reducer = GivenDesign(_controller(3)), Truncate()
    with pytest.raises(ValueError, match="^controller_order needs a controller_reducer$"):
        reduce_then_design(design, Hull(models=_vertices()), Specification(0.15), backend,
                           order=2, controller_order=2)
    result = reduce_then_design(design, Hull(models=_vertices()), Specification(0.15),
                                backend, order=2, controller_order=1,
                                controller_reducer=reducer, interior_samples=0)
    assert reducer.orders == [1]
    assert result.controller.order == 1 and result.controller.state_names == ("xc0",)
    # the metadata are the designed controller's, not the reducer's
    assert result.controller.metadata["designed_by"] == "test"
    assert result.diagnostics["controller_order"] == 1
    # an order at or above the controller's is no reduction
    same = reduce_then_design(design, Hull(models=_vertices()), Specification(0.15),
                              backend, order=2, controller_order=3, interior_samples=0)
    assert reducer.orders == [1] and same.controller.order == 3


def test_certify_on_polytope_runs_each_test_once(backend, monkeypatch):
    """A certified polytope stops at the structured modal test; one model is decided by the
    exact eigenvalue test; a refused one tries the dense tests after it."""
    from tcscframe.analysis import verification

    methods = []
    original = verification.quadratic_d_stability

    def counted(loops, specification, backend=None, **kwargs):
        methods.append(kwargs.get("method", "auto"))
        return original(loops, specification, backend, **kwargs)

    monkeypatch.setattr(verification, "quadratic_d_stability", counted)
    polytope = Hull(models=_vertices())
    certified = certify_on_polytope(_controller(), polytope, Specification(0.15), backend,
                                    interior_samples=2)
    assert certified.meets_specification and methods == ["modal-blocks"]
    assert [p.kind for p in certified.points] == ["vertex"] * 2 + ["interior"] * 2
    methods.clear()
    single = certify_on_polytope(_controller(), Hull(models=_vertices()[:1]),
                                 Specification(0.15), backend, interior_samples=0)
    assert single.meets_specification and methods == ["auto"]
    assert single.certificate.condition.startswith("exact")
    methods.clear()
    # above 0.2 a point is outside the region: no dense test is tried
    missed = certify_on_polytope(_controller(), polytope, Specification(0.25), backend,
                                 interior_samples=0)
    assert not missed.meets_specification and methods == ["modal-blocks"]


def test_a_mode_no_controller_can_move_stops_before_the_design(backend):
    """The pair below the specification with ``B`` and ``C`` zero on its states: no
    controller moves it (its PBH residue is zero), the design is never called."""
    models = [LinearModel(m.A, np.array([[0.0], [0.0], [1.0]]), np.array([[0.0, 0.0, 1.0]]),
                          input_names=("u",), output_names=("y",), name=m.name)
              for m in _vertices()]
    design = GivenDesign(_controller())
    result = reduce_then_design(design, Hull(models=models), Specification(0.25), backend,
                                order=2, name="rd")
    assert design.calls == []
    assert result.controller is None and result.certificate is None and result.stages == ()
    assert result.status == "infeasible" and result.synthesiser == "rd"
    assert result.specification == Specification(0.25)
    from tcscframe.analysis.diagnosis import diagnose

    preflight = diagnose(models, Specification(0.25))
    assert len(preflight.blocking) == 2 and preflight.advice  # the pair at each vertex
    assert result.message == (
        "infeasible before any LMI: no controller from this input and output can move "
        + "; ".join(m.describe() for m in preflight.blocking) + ". "
        + " ".join(preflight.advice))
    hz = OMEGA * np.sqrt(1 - ZETA ** 2) / (2 * np.pi)  # the damped frequency
    assert f"v0: -0.4+1.96j ({hz:.3g} Hz, damping 20.00%" in result.message
    assert result.diagnostics["route"] == "reduce-design-certify"
    assert result.diagnostics["failed_stage"] == "pre-flight"
    assert result.diagnostics["preflight"]["blocking"]


def test_certify_on_polytope_checks_the_seeds_interior_points(backend):
    """On vertices whose pairs are at 20 and 30 %, the interior points checked are the
    seed's: 50 with seed 0 by default, each one's least damping its own eigenvalues'."""
    polytope = Hull(models=_vertices((0.2, 0.3)))
    for kwargs, (count, seed) in (({}, (50, 0)), ({"interior_samples": 3, "seed": 5}, (3, 5))):
        checked = certify_on_polytope(_controller(), polytope, Specification(0.15), backend,
                                      **kwargs)
        interior = [p for p in checked.points if p.kind == "interior"]
        assert len(interior) == count
        for point, model in zip(interior, polytope.sample(count, seed)):
            assert point.min_damping_ratio == pytest.approx(min_damping(model.A), rel=1e-9)
