"""Conformance checks for plugins, importable and runnable by plugin authors.

One check is a function ``check(plugin_name, registry, workdir)`` that raises
``AssertionError`` when the plugin does not conform and :class:`CheckSkipped` when the check
does not apply (e.g. an analytic lineariser on a plant without Jacobians). The checks of a kind
run every parameter set of the plugin's ``conformance_examples``; a check named in the
plugin's ``known_failures`` is reported as an expected failure with the plugin's reason (the
scikit-learn ``check_estimator`` / ``parametrize_with_checks`` pattern).

The checks of plants (with every lineariser and simulator), uncertainty sets and synthesisers
are here; those of reducers, simulators and solver backends in
:mod:`~tcscframe.testing.reducer_checks`, :mod:`~tcscframe.testing.simulator_checks` and
:mod:`~tcscframe.testing.backend_checks`; :data:`CHECKS` lists them all by kind.

Run them

- on every installed plugin: ``pytest --pyargs tcscframe.testing``;
- on your own from a test of your package::

      from tcscframe.testing import parametrize_with_checks, run_check

      @parametrize_with_checks(names=["my-plant"])
      def test_conformance(kind, name, check, tmp_path):
          run_check(kind, name, check, tmp_path)

- or without pytest: ``check_plugin("plant", "my-plant")`` returns each check's outcome.
"""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import ModelError
from ..interfaces import SolverBackend
from ..lti.loops import closed_loop
from ..lti.polytope import VertexPolytope
from ..registry import get_registry
from ..types import LinearModel, OperatingPoint, SolverStatus, Specification, damping_ratio
from .backend_checks import BACKEND_CHECKS
from .common import CheckSkipped, instances
from .reducer_checks import REDUCER_CHECKS
from .simulator_checks import SIMULATOR_CHECKS
from .synthetic import synthetic_polytope


# ----------------------------------------------------------------------------- helpers ----
def _plants_with_equilibria(registry, name, workdir):
    out = []
    for plant in instances(registry, "plant", name, workdir):
        out.append((plant, plant.equilibrium(OperatingPoint("default"))))
    return out


def _linearised(registry, lineariser, plant, equilibrium):
    try:
        return registry.create("lineariser", lineariser).linearise(plant, equilibrium)
    except NotImplementedError as exc:  # e.g. analytic Jacobians the plant does not have
        return exc


# ------------------------------------------------------------------------------ plants ----
def check_plant_names_and_sizes(name, registry, workdir):
    """Signal names are unique; the equilibrium's vectors have the sizes the names say."""
    for plant, eq in _plants_with_equilibria(registry, name, workdir):
        for names in (plant.state_names, plant.algebraic_names, plant.input_names,
                      plant.output_names):
            assert len(set(names)) == len(names), f"signal names must be unique: {names}"
        assert eq.x.shape == (len(plant.state_names),)
        assert eq.z.shape == (len(plant.algebraic_names),)
        assert eq.u.shape == (len(plant.input_names),)
        assert eq.y.shape == (len(plant.output_names),)


def check_plant_equilibrium_is_a_rest_point(name, registry, workdir):
    """``f = 0`` and ``g = 0`` at the equilibrium (of the plant bound to it with ``at``), and
    ``h`` gives its outputs."""
    for plant, eq in _plants_with_equilibria(registry, name, workdir):
        bound = plant.at(eq)
        scale = 1.0 + np.max(np.abs(np.concatenate([eq.x, eq.z])))
        assert np.max(np.abs(bound.f(eq.x, eq.z, eq.u))) < 1e-9 * scale, "f != 0"
        assert np.max(np.abs(bound.g(eq.x, eq.z, eq.u)), initial=0.0) < 1e-9 * scale, "g != 0"
        np.testing.assert_allclose(bound.h(eq.x, eq.z, eq.u), eq.y, rtol=1e-12, atol=1e-12)


def check_plant_linear_models(name, registry, workdir):
    """Every lineariser that applies gives the plant's signal names and the operating point's
    name; when two or more apply, they agree (to 1e-5 relative)."""
    applied = 0
    for plant, eq in _plants_with_equilibria(registry, name, workdir):
        models = {}
        for lineariser in registry.names("lineariser"):
            model = _linearised(registry, lineariser, plant, eq)
            if isinstance(model, NotImplementedError):
                continue
            assert model.state_names == tuple(plant.state_names), lineariser
            assert model.input_names == tuple(plant.input_names), lineariser
            assert model.output_names == tuple(plant.output_names), lineariser
            assert model.name == eq.operating_point.name, lineariser
            models[lineariser] = model
        applied += len(models)
        reference_name, reference = next(iter(models.items()), (None, None))
        for other_name, other in models.items():
            for attribute in "ABCD":
                a, b = getattr(reference, attribute), getattr(other, attribute)
                scale = max(1.0, float(np.max(np.abs(a), initial=0.0)))
                assert np.max(np.abs(a - b), initial=0.0) < 1e-5 * scale, (
                    f"{reference_name} vs {other_name}: {attribute} differs")
    if not applied:
        raise CheckSkipped("no registered lineariser applies to this plant")


def check_plant_candidate_signals(name, registry, workdir):
    """``candidate_signals()`` names distinct inputs and outputs; a plant that implements
    ``with_signals`` gives, with them, the same states and state matrix, and the same
    ``B`` columns and ``C`` rows for the signals it shares with the plant's own (siting ranks
    one linearisation with every candidate)."""
    for plant, eq in _plants_with_equilibria(registry, name, workdir):
        inputs, outputs = plant.candidate_signals()
        for names in (inputs, outputs):
            assert names and len(set(names)) == len(names), names
        try:
            sited = plant.with_signals(inputs, outputs)
        except NotImplementedError:
            continue
        assert tuple(sited.input_names) == tuple(inputs)
        assert tuple(sited.output_names) == tuple(outputs)
        assert tuple(sited.state_names) == tuple(plant.state_names)
        for lineariser in registry.names("lineariser"):
            own = _linearised(registry, lineariser, plant, eq)
            if isinstance(own, NotImplementedError):
                continue
            many = _linearised(registry, lineariser, sited, sited.equilibrium(
                eq.operating_point))
            scale = max(1.0, float(np.max(np.abs(own.A), initial=0.0)))
            assert np.max(np.abs(own.A - many.A), initial=0.0) < 1e-8 * scale, lineariser
            for k, signal in enumerate(own.input_names):
                if signal in many.input_names:
                    j = many.input_names.index(signal)
                    assert np.allclose(own.B[:, k], many.B[:, j], rtol=1e-8, atol=1e-10)
            for k, signal in enumerate(own.output_names):
                if signal in many.output_names:
                    j = many.output_names.index(signal)
                    assert np.allclose(own.C[k], many.C[j], rtol=1e-8, atol=1e-10)
            break


def check_plant_simulation_starts_at_rest(name, registry, workdir):
    """Every simulator, started at the equilibrium without a controller or events, stays
    there for 1 s."""
    simulators = registry.names("simulator")
    if not simulators:
        raise CheckSkipped("no simulator registered")
    for plant, eq in _plants_with_equilibria(registry, name, workdir):
        for simulator in simulators:
            result = registry.create("simulator", simulator).simulate(plant, eq, None, [], 1.0)
            drift = np.max(np.abs(result.x - eq.x[None, :]))
            assert drift < 1e-6 * (1 + np.max(np.abs(eq.x))), f"{simulator}: drift {drift:g}"
            assert result.t[0] == 0.0 and abs(result.t[-1] - 1.0) < 1e-9


# ----------------------------------------------------------------------- uncertainty sets ----
#: The linear models the pipeline would hand an uncertainty set (5 states, 4 operating points).
PIPELINE_MODELS = tuple(synthetic_polytope(n_states=5, n_vertices=4, seed=3))


def _sets(registry, name, workdir):
    return instances(registry, "uncertainty set", name, workdir, models=PIPELINE_MODELS,
                     base_dir=workdir)


def check_uncertainty_vertices_share_signals(name, registry, workdir):
    """At least one vertex; every vertex and the nominal model have the same signals."""
    for uncertainty in _sets(registry, name, workdir):
        vertices = uncertainty.vertices()
        assert vertices, "an uncertainty set has at least one model"
        for vertex in vertices:
            assert vertex.same_signals(vertices[0])
        assert uncertainty.nominal.same_signals(vertices[0])


def check_uncertainty_samples_are_reproducible_members(name, registry, workdir):
    """``sample(count, seed)`` is reproducible for a seed, differs between seeds, and its
    models belong to the set."""
    for uncertainty in _sets(registry, name, workdir):
        first, again = uncertainty.sample(5, seed=11), uncertainty.sample(5, seed=11)
        assert len(first) == 5
        for a, b in zip(first, again):
            np.testing.assert_array_equal(a.A, b.A)
            assert uncertainty.contains(a, tol=1e-7)
        assert not np.allclose(first[0].A, uncertainty.sample(5, seed=12)[0].A)


def check_uncertainty_membership(name, registry, workdir):
    """Vertices are members; a model far outside is not."""
    for uncertainty in _sets(registry, name, workdir):
        vertices = uncertainty.vertices()
        for vertex in vertices:
            assert uncertainty.contains(vertex)
        assert not uncertainty.contains(vertices[0].replace(A=vertices[0].A * 3.0 + 1.0))


# -------------------------------------------------------------------------- synthesisers ----
class _Hull(VertexPolytope):
    name = "conformance-hull"


def second_order(omega: float, zeta: float, gain: float, name: str) -> LinearModel:
    """``y = gain / (s^2 + 2 zeta omega s + omega^2) u`` (omega in rad/s)."""
    A = np.array([[0.0, 1.0], [-omega ** 2, -2 * zeta * omega]])
    return LinearModel(A, [[0.0], [gain]], [[1.0, 0.0]], name=name, input_names=("u",),
                       output_names=("y",))


#: A polytope the two-stage D-stability design can handle: second-order plants 2 % apart
#: with 2 % damping, to be brought to 10 %.
SYNTHESIS_SPECIFICATION = Specification(0.1)


def easy_polytope() -> VertexPolytope:
    return _Hull(models=[second_order(w, 0.02, b, f"w{w}-b{b}") for w in (2.0, 2.04)
                         for b in (1.0, 1.02)])


def _uncontrollable() -> VertexPolytope:
    A = np.zeros((3, 3))
    A[:2, :2] = second_order(1.0, 0.02, 1.0, "").A
    A[2, 2] = -1.0
    plant = LinearModel(A, [[0.0], [0.0], [1.0]], [[1.0, 0.0, 1.0]], name="v1")
    return _Hull(models=[plant, plant.replace(A=A * 1.01, name="v2")])


class InaccurateBackend(SolverBackend):
    """A backend that solves with ``inner`` but reports every optimal (or accepted) solve as
    ``optimal_inaccurate``: the points are unchanged, only the solver's word is. The one
    certificate rule (:func:`tcscframe.lmi.regions.certificate_check`) ignores that word, so
    every verdict must come out as with ``inner``."""

    name = "inaccurate"

    def __init__(self, inner):
        super().__init__()
        self.inner = inner

    @staticmethod
    def _relabel(report):
        if report.status in (SolverStatus.OPTIMAL, SolverStatus.ACCEPTED):
            return dataclasses.replace(report, status=SolverStatus.OPTIMAL_INACCURATE)
        return report

    def solve(self, problem, *, verbose=False):
        return self._relabel(self.inner.solve(problem, verbose=verbose))

    def solve_lmi(self, problem, *, verbose=False):
        x, report = self.inner.solve_lmi(problem, verbose=verbose)
        return x, self._relabel(report)


def check_synthesiser_designs(name, registry, workdir):
    """A controller ``y -> u`` whose closed loop meets the specification on every vertex and
    on 50 interior samples (numpy eigenvalues, independent of the design), certified by the
    core verification LMI."""
    from ..analysis.verification import verify

    backend = registry.create_backend("auto")
    polytope = easy_polytope()
    plant = polytope.vertices()[0]
    for synthesiser in instances(registry, "synthesiser", name, workdir):
        result = synthesiser.synthesise(polytope, SYNTHESIS_SPECIFICATION, backend)
        assert result.feasible and result.controller is not None, result.message
        controller = result.controller
        assert controller.input_names == plant.output_names
        assert controller.output_names == plant.input_names
        assert result.certificate is not None and result.certificate.feasible
        points = list(polytope.vertices()) + list(polytope.sample(50, seed=3))
        worst = min(float(damping_ratio(closed_loop(m, controller).poles()).min())
                    for m in points)
        assert worst >= SYNTHESIS_SPECIFICATION.min_damping_ratio, worst
        check = verify(controller, polytope, SYNTHESIS_SPECIFICATION, backend,
                       interior_samples=20)
        assert check.certificate.feasible, check.certificate.message


def check_synthesiser_impossible(name, registry, workdir):
    """No controller, and a status and message saying why, for a specification no controller
    can meet (an uncontrollable mode at 2 % damping against 90 %)."""
    backend = registry.create_backend("auto")
    for synthesiser in instances(registry, "synthesiser", name, workdir):
        result = synthesiser.synthesise(_uncontrollable(), Specification(0.9), backend)
        assert result.controller is None and not result.feasible
        assert result.status in ("infeasible", "inaccurate", "error")
        assert result.message


def check_synthesiser_inaccurate(name, registry, workdir):
    """The solver's status does not decide: with every optimal solve relabelled
    ``optimal_inaccurate`` (the same points), the verdict, the controller and its certificate
    are those of the accurate backend, since a certificate is checked by eigenvalues."""
    accurate = registry.create_backend("auto")
    relabelled = InaccurateBackend(accurate)
    for synthesiser in instances(registry, "synthesiser", name, workdir):
        reference = synthesiser.synthesise(easy_polytope(), SYNTHESIS_SPECIFICATION, accurate)
        result = synthesiser.synthesise(easy_polytope(), SYNTHESIS_SPECIFICATION, relabelled)
        assert result.feasible == reference.feasible, result.message
        assert (result.controller is None) == (reference.controller is None), result.message
        if reference.controller is not None:
            for part in ("A", "B", "C", "D"):
                np.testing.assert_allclose(getattr(result.controller, part),
                                           getattr(reference.controller, part),
                                           rtol=1e-9, atol=1e-12, err_msg=part)
        assert (result.certificate is None) == (reference.certificate is None)
        if reference.certificate is not None:
            assert result.certificate.feasible == reference.certificate.feasible, \
                result.certificate.message


def check_synthesiser_feedthrough(name, registry, workdir):
    """A plant with direct feedthrough is a :class:`~tcscframe.errors.ModelError` that says
    so, not a wrong design."""
    backend = registry.create_backend("auto")
    plant = easy_polytope().vertices()[0].replace(D=[[1.0]])
    for synthesiser in instances(registry, "synthesiser", name, workdir):
        try:
            synthesiser.synthesise(_Hull(models=[plant]), SYNTHESIS_SPECIFICATION, backend)
        except ModelError as exc:
            assert "feedthrough" in str(exc), str(exc)
        else:
            raise AssertionError("a plant with feedthrough was accepted")


# --------------------------------------------------------------------------- the table ----
#: Every check by plugin kind, under the names ``known_failures`` refers to.
CHECKS: dict[str, dict[str, Callable]] = {
    "plant": {"names_and_sizes": check_plant_names_and_sizes,
              "equilibrium": check_plant_equilibrium_is_a_rest_point,
              "linear_models": check_plant_linear_models,
              "candidate_signals": check_plant_candidate_signals,
              "simulation_at_rest": check_plant_simulation_starts_at_rest},
    "uncertainty set": {"vertices_share_signals": check_uncertainty_vertices_share_signals,
                        "samples_are_reproducible_members":
                            check_uncertainty_samples_are_reproducible_members,
                        "membership": check_uncertainty_membership},
    "synthesiser": {"designs": check_synthesiser_designs,
                    "impossible": check_synthesiser_impossible,
                    "inaccurate": check_synthesiser_inaccurate,
                    "feedthrough": check_synthesiser_feedthrough},
    "reducer": REDUCER_CHECKS,
    "simulator": SIMULATOR_CHECKS,
    "solver backend": BACKEND_CHECKS,
}


def all_checks(kinds=None, names=None, registry=None) -> list[tuple[str, str, str]]:
    """``(kind, plugin name, check name)`` for every registered plugin of ``kinds`` (default:
    every kind with checks), restricted to ``names`` when given. Plugins whose ``requires``
    are not installed are listed too: :func:`run_check` skips them, saying what is missing."""
    registry = registry or get_registry()
    out = []
    for kind in kinds or CHECKS:
        for name in registry.names(kind):
            if names is not None and name not in names:
                continue
            out += [(kind, name, check) for check in CHECKS[kind]]
    return out


def _unavailable(registry, kind: str, name: str) -> str:
    """Why plugin ``name`` cannot run here ("" when it can)."""
    entry = registry.entry(kind, name)
    if entry.available:
        return ""
    note = f" ({entry.cls.licence_note})" if entry.cls.licence_note else ""
    return f"{kind} {name!r} needs {', '.join(entry.missing_requirements)}{note}"


def run_check(kind: str, name: str, check: str, workdir=None, registry=None) -> None:
    """Run one check under pytest: a plugin whose requirements are missing is skipped with
    them as the reason, a known failure becomes ``xfail`` with the plugin's reason,
    :class:`CheckSkipped` a skip."""
    import pytest

    registry = registry or get_registry()
    missing = _unavailable(registry, kind, name)
    if missing:
        pytest.skip(missing)
    reason = registry.get(kind, name).known_failures.get(check)
    if reason:
        pytest.xfail(reason)
    try:
        CHECKS[kind][check](name, registry, Path(workdir or tempfile.mkdtemp()))
    except CheckSkipped as exc:
        pytest.skip(str(exc))


def parametrize_with_checks(kinds=None, names=None, registry=None):
    """A ``pytest.mark.parametrize("kind, name, check", ...)`` over :func:`all_checks`."""
    import pytest

    cases = all_checks(kinds, names, registry)
    return pytest.mark.parametrize("kind, name, check", cases,
                                   ids=[f"{k.replace(' ', '-')}-{n}-{c}" for k, n, c in cases])


def check_plugin(kind: str, name: str, registry=None, workdir=None) -> dict[str, str]:
    """Every check of plugin ``name`` without pytest: ``{check: "passed" | "expected failure:
    reason" | "skipped: reason" | "FAILED: message"}``."""
    registry = registry or get_registry()
    missing = _unavailable(registry, kind, name)
    if missing:
        return {check: f"skipped: {missing}" for check in CHECKS[kind]}
    known = registry.get(kind, name).known_failures
    outcomes = {}
    for check, function in CHECKS[kind].items():
        try:
            function(name, registry, Path(workdir or tempfile.mkdtemp()))
            outcomes[check] = "passed"
        except CheckSkipped as exc:
            outcomes[check] = f"skipped: {exc}"
        except AssertionError as exc:
            outcomes[check] = (f"expected failure: {known[check]}" if check in known
                               else f"FAILED: {exc}")
    return outcomes
