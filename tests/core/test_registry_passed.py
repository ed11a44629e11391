"""The registry is passed, never global: a run built with its own registry (discovery blocked)
finds every plugin there, in the robustness maps and in a synthesiser that builds a reducer."""

from __future__ import annotations

import textwrap
import types

import pytest

import tcscframe_dstab.plugin
import tcscframe_linearisers.plugin
import tcscframe_statespace.plugin
from tcscframe import hookimpl
from tcscframe.errors import ConfigurationError
from tcscframe.lti.polytope import VertexPolytope
from tcscframe.pipeline import Pipeline
from tcscframe.registry import Registry
from tcscframe.schema import load_experiment
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe_kundur.plant import KundurTwoArea
from tcscframe_reduction.reducers import BalancedTruncation


class PrivatePlant(KundurTwoArea):
    """The Kundur plant under a name only the test's registry knows."""

    name = "private-kundur"


class PrivateReducer(BalancedTruncation):
    name = "private-reducer"


class PrivatePolytope(VertexPolytope):
    name = "private-polytope"

    def _load_vertices(self):
        return synthetic_polytope(n_states=4, n_vertices=2, seed=2)


def _module(name, **hooks):
    module = types.ModuleType(name)
    for hook_name, function in hooks.items():
        setattr(module, hook_name, hookimpl(function))
    return module


@pytest.fixture(scope="module")
def private_registry():
    private = _module("private_plugins",
                      tcsc_register_plants=lambda: [PrivatePlant],
                      tcsc_register_reducers=lambda: [PrivateReducer],
                      tcsc_register_uncertainty_sets=lambda: [PrivatePolytope])
    return Registry.discover([private, tcscframe_linearisers.plugin, tcscframe_statespace.plugin,
                              tcscframe_dstab.plugin],
                             autoload=False)


MAP_CASE = """\
name: private-map
plant: {name: private-kundur, parameters: {variant: design, washout: false}}
lineariser: {name: analytic}
operating_points:
  - name: base
uncertainty: {name: polytope}
controller:
  gain: 0.003845
  factors:
    - {num: [4.0, 0.0], den: [4.0, 1.0]}
validation: {lmi: false, interior_samples: 0, specification: {min_damping_ratio: 0.05}}
maps:
  - name: loads
    grid:
      L7: {set: [loads.L7.p, loads.L7.q], values: [0.95, 1.05], unset: 1.0}
      L9: {set: [loads.L9.p, loads.L9.q], values: [1.0], unset: 1.0}
"""


def test_a_map_uses_the_pipelines_registry(private_registry, tmp_path):
    path = tmp_path / "map.yaml"
    path.write_text(MAP_CASE, encoding="utf-8")
    with pytest.raises(ConfigurationError, match="unknown plant 'private-kundur'"):
        load_experiment(path)  # the process-wide registry does not know the plant
    pipeline = Pipeline(load_experiment(path, private_registry), private_registry)
    state = pipeline.run()
    record = pipeline.record(state).maps["loads"]
    assert record.n_points == 2 and not record.failed_points
    for loop in ("open loop", "full"):  # every point evaluated (no NaN: no null)
        assert all(z is not None for row in record.min_damping_ratio[loop] for z in row)


def test_a_synthesiser_builds_its_reducer_from_its_own_registry(private_registry, monkeypatch):
    import tcscframe.reduction.reduced_design as reduced_design

    seen = {}

    def capture(design, uncertainty, specification, backend, **options):
        seen.update(options)
        return "designed"

    monkeypatch.setattr(reduced_design, "reduce_then_design", capture)
    synthesiser = private_registry.create(
        "synthesiser", "dstab-lmi", {"design_order": 2, "controller_order": 1,
                                     "controller_reducer": "private-reducer"})
    from tcscframe.types import Specification

    uncertainty = private_registry.create("uncertainty set", "private-polytope")
    assert synthesiser.synthesise(uncertainty, Specification(0.05), backend=None) == "designed"
    assert isinstance(seen["controller_reducer"], PrivateReducer)
