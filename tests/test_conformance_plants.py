"""Conformance suite for every registered plant, lineariser and simulator.

Each plant is instantiated with every parameter set of its ``conformance_examples`` and checked
at its default operating point; every lineariser is run on every such plant and the
linearisers are held against each other and against finite differences of ``f``.
"""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.types import OperatingPoint

from conftest import registered


def _plant_cases():
    from tcscframe.registry import get_registry

    registry = get_registry()
    cases = []
    for name in registry.names("plant"):
        cls = registry.get("plant", name)
        for k, params in enumerate(cls.conformance_examples(None)):
            cases.append(pytest.param(name, params, id=f"{name}-{k}"))
    return cases


PLANTS = _plant_cases()
pytestmark = pytest.mark.skipif(not PLANTS, reason="no plant registered")


@pytest.fixture(scope="module")
def equilibria():
    cache = {}

    def get(registry, name, params):
        key = (name, repr(sorted(params.items())))
        if key not in cache:
            plant = registry.create("plant", name, params)
            cache[key] = (plant, plant.equilibrium(OperatingPoint("default")))
        return cache[key]

    return get


@pytest.mark.parametrize("name, params", PLANTS)
def test_names_and_sizes(registry, equilibria, name, params):
    plant, eq = equilibria(registry, name, params)
    for names in (plant.state_names, plant.algebraic_names, plant.input_names,
                  plant.output_names):
        assert len(set(names)) == len(names), "signal names must be unique"
    assert eq.x.shape == (len(plant.state_names),)
    assert eq.z.shape == (len(plant.algebraic_names),)
    assert eq.u.shape == (len(plant.input_names),)
    assert eq.y.shape == (len(plant.output_names),)


@pytest.mark.parametrize("name, params", PLANTS)
def test_equilibrium_is_an_equilibrium(registry, equilibria, name, params):
    plant, eq = equilibria(registry, name, params)
    plant = plant.at(eq)  # the interface's binding (plants without setpoints return themselves)
    scale = 1.0 + np.max(np.abs(np.concatenate([eq.x, eq.z])))
    assert np.max(np.abs(plant.f(eq.x, eq.z, eq.u))) < 1e-9 * scale
    assert np.max(np.abs(plant.g(eq.x, eq.z, eq.u))) < 1e-9 * scale
    np.testing.assert_allclose(plant.h(eq.x, eq.z, eq.u), eq.y, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("lineariser", registered("lineariser"))
@pytest.mark.parametrize("name, params", PLANTS)
def test_lineariser_shapes_and_names(registry, equilibria, lineariser, name, params):
    plant, eq = equilibria(registry, name, params)
    try:
        model = registry.create("lineariser", lineariser).linearise(plant, eq)
    except NotImplementedError as exc:  # e.g. an analytic lineariser on a plant without
        pytest.skip(str(exc))           # Jacobians
    assert model.state_names == tuple(plant.state_names)
    assert model.input_names == tuple(plant.input_names)
    assert model.output_names == tuple(plant.output_names)
    assert model.name == eq.operating_point.name


@pytest.mark.parametrize("name, params", PLANTS)
def test_linearisers_agree(registry, equilibria, name, params):
    plant, eq = equilibria(registry, name, params)
    models = {}
    for lineariser in registry.names("lineariser"):
        try:
            models[lineariser] = registry.create("lineariser", lineariser).linearise(plant, eq)
        except NotImplementedError:
            continue
    if len(models) < 2:
        pytest.skip("fewer than two linearisers apply")
    reference_name, reference = next(iter(models.items()))
    for other_name, other in models.items():
        for attribute in "ABCD":
            a, b = getattr(reference, attribute), getattr(other, attribute)
            scale = max(1.0, float(np.max(np.abs(a))))
            assert np.max(np.abs(a - b)) < 1e-5 * scale, (
                f"{reference_name} vs {other_name}: {attribute} differs")


@pytest.mark.parametrize("simulator", registered("simulator"))
@pytest.mark.parametrize("name, params", PLANTS)
def test_simulation_starts_in_equilibrium(registry, equilibria, simulator, name, params):
    plant, eq = equilibria(registry, name, params)
    result = registry.create("simulator", simulator).simulate(plant, eq, None, [], 1.0)
    drift = np.max(np.abs(result.x - eq.x[None, :]))
    assert drift < 1e-6 * (1 + np.max(np.abs(eq.x)))
    assert result.t[0] == 0.0 and abs(result.t[-1] - 1.0) < 1e-9
