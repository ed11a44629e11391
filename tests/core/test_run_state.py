"""The typed one-way run: roles instead of labels, the record built once, a writer that changes
nothing, cross-section requirements checked when the experiment is loaded, and the parts of
the report that the plant (not the core) supplies."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from tcscframe.errors import ConfigurationError
from tcscframe.modelio import write_model
from tcscframe.pipeline import Pipeline
from tcscframe.reduction.core import REDUCED_MEETS, REDUCTION_BREAKS, FULL_FAILS_TOO
from tcscframe.reduction.core import reduction_verdict
from tcscframe.run.state import FULL, ControllerKind, ControllerRole, RunStatus
from tcscframe.schema import load_experiment
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe.types import LinearModel
from support.results import read_result


def _files(tmp_path, n_states=6, n_vertices=3, seed=2):
    return [write_model(m, tmp_path / f"{m.name}.npz").name
            for m in synthetic_polytope(n_states=n_states, n_vertices=n_vertices, seed=seed)]


@pytest.fixture
def design_yaml(tmp_path, write_yaml):
    return write_yaml(f"""
        name: roles
        uncertainty: {{name: statespace, parameters: {{files: {_files(tmp_path)}}}}}
        synthesis: {{name: dstab-lmi, specification: {{min_damping_ratio: 0.05}}}}
        reduction: {{name: balanced-truncation, order: 3, compare: [residualisation]}}
        validation: {{interior_samples: 10, seed: 1}}
        outputs: {{figures: false}}
        """)


def test_controllers_are_told_apart_by_role(design_yaml, registry):
    state = Pipeline(load_experiment(design_yaml, registry), registry).run()
    assert state.status is RunStatus.OK
    roles = list(state.controllers())
    assert roles == [FULL, ControllerRole(ControllerKind.REDUCED, "balanced-truncation"),
                     ControllerRole(ControllerKind.REDUCED, "residualisation", compared=True)]
    assert [r.label for r in roles] == ["full", "reduced", "reduced:residualisation"]
    assert state.controllers()[FULL].order == 6
    assert all(c.order == 3 for r, c in state.controllers().items() if r != FULL)
    # every controller verified, keyed by the same roles
    assert list(state.verification.controllers) == roles


def test_record_is_built_once_and_the_writer_changes_nothing(design_yaml, registry, tmp_path):
    from tcscframe.run.outputs import write_outputs

    pipeline = Pipeline(load_experiment(design_yaml, registry), registry)
    state = pipeline.run()
    record = pipeline.record(state)
    before = copy.deepcopy(record.model_dump(mode="json"))
    out = tmp_path / "out"
    out.mkdir()
    write_outputs(state, record, out)
    assert record.model_dump(mode="json") == before  # frozen models: nothing can change it
    written = read_result(out)
    assert written == before
    assert sorted(p.name for p in out.iterdir()) == written["files"]
    assert written["verification"]["controllers"].keys() == {"full", "reduced",
                                                             "reduced:residualisation"}


def test_selection_by_verification_needs_a_validation_section(tmp_path, write_yaml, registry):
    path = write_yaml(f"""
        name: no-validation
        uncertainty: {{name: statespace, parameters: {{files: {_files(tmp_path)}}}}}
        synthesis: {{name: dstab-lmi}}
        reduction:
          name: balanced-truncation
          selection: {{orders: [2, 3], criterion: verification}}
        """)
    with pytest.raises(ConfigurationError, match="validation") as caught:
        load_experiment(path, registry)
    assert str(path) in str(caught.value)


def test_a_given_controller_is_verified_against_a_stated_specification(tmp_path, write_yaml,
                                                                      registry):
    write_model(LinearModel([[-5.0]], [[0.2]], [[0.3]], input_names=("y0",),
                            output_names=("u0",), name="K"), tmp_path / "K.npz")
    path = write_yaml(f"""
        name: no-specification
        uncertainty: {{name: statespace, parameters: {{files: {_files(tmp_path)}}}}}
        controller: {{file: K.npz}}
        validation: {{interior_samples: 5}}
        """)
    with pytest.raises(ConfigurationError, match="specification"):
        load_experiment(path, registry)


def test_generic_mode_table_without_speed_states():
    """A plant that names no speed states still gets a mode table: a damped oscillator with
    natural frequency 2 pi * 0.8 rad/s and damping ratio 0.1 has exactly that mode."""
    from tcscframe.analysis.modal import mode_records

    omega, zeta = 2 * np.pi * 0.8, 0.1
    model = LinearModel([[0.0, 1.0], [-omega ** 2, -2 * zeta * omega]], [[0.0], [1.0]],
                        [[1.0, 0.0]], name="oscillator")
    [mode] = mode_records(model)
    assert mode["kind"] == "oscillatory"
    assert mode["frequency_hz"] == pytest.approx(0.8 * np.sqrt(1 - zeta ** 2))
    assert mode["damping_ratio"] == pytest.approx(zeta)


@pytest.mark.parametrize("reduced, full, verdict", [
    (True, True, REDUCED_MEETS), (True, False, REDUCED_MEETS),
    (False, True, REDUCTION_BREAKS), (False, None, REDUCTION_BREAKS),
    (False, False, FULL_FAILS_TOO)])
def test_reduction_verdict_blames_the_reduction_only_when_the_full_controller_meets(
        reduced, full, verdict):
    message = reduction_verdict(reduced, "detail", full_meets_specification=full)
    assert verdict in message
    if verdict != REDUCTION_BREAKS:
        assert REDUCTION_BREAKS not in message


def test_plant_supplies_its_report_quantities(registry):
    """The core reads no plant-specific key: the Kundur plant states its tie-line flow through
    ``summary_quantities`` (and a plant without any states nothing)."""
    from tcscframe.interfaces import Plant
    from tcscframe.types import OperatingPoint

    assert Plant.summary_quantities.__qualname__ == "Plant.summary_quantities"
    if "kundur-two-area" not in registry.names("plant"):
        pytest.skip("kundur-two-area not registered")
    plant = registry.create("plant", "kundur-two-area")
    equilibrium = plant.equilibrium(OperatingPoint("base"))
    quantities = plant.summary_quantities(equilibrium)
    assert quantities["tie-line flow (MW)"] == pytest.approx(
        equilibrium.diagnostics["tie_line_mw"])
    # area 1 exports to area 2 in Kundur's base case (about 400 MW; Kundur 1994, Example 12.6)
    assert 300 < quantities["tie-line flow (MW)"] < 500
