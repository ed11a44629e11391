"""Experiment validation: every error names the file, the line and the field."""

from __future__ import annotations

import pytest

from tcscframe.cli import main
from tcscframe.errors import ConfigurationError
from tcscframe.schema import load_experiment
from tcscframe.testing.synthetic import synthetic_polytope
from tcscframe.modelio import write_model


@pytest.fixture
def vertex_files(tmp_path):
    names = []
    for model in synthetic_polytope(n_states=4, n_vertices=3, seed=1):
        path = tmp_path / f"{model.name}.npz"
        write_model(model, path)
        names.append(path.name)
    return names


def _only_issue(exc_info):
    issues = exc_info.value.issues
    assert len(issues) == 1, issues
    return issues[0]


def test_valid_experiment_loads(write_yaml, vertex_files):
    path = write_yaml(f"""
        name: files
        uncertainty:
          name: statespace
          parameters:
            files: {vertex_files}
        """)
    loaded = load_experiment(path)
    assert loaded.experiment.uncertainty.name == "statespace"


def test_yaml_syntax_error_names_the_line(write_yaml):
    path = write_yaml("""
        name: broken
        uncertainty:
          name: statespace
          parameters: {files: [a.npz
        outputs: {}
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    file, line, _, message = _only_issue(exc_info)
    assert file == str(path) and line == 5 and "invalid YAML" in message


def test_unknown_key_names_line_and_path(write_yaml, vertex_files):
    path = write_yaml(f"""
        name: typo
        uncertainty:
          name: statespace
          parameters:
            files: {vertex_files}
        validation:
          interior_samples: 10
          interior_sample: 20
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    _, line, field, message = _only_issue(exc_info)
    assert (line, field) == (8, "validation.interior_sample")
    assert "unknown key" in message


def test_wrong_type_names_line_and_path(write_yaml, vertex_files):
    path = write_yaml(f"""
        name: types
        uncertainty:
          name: statespace
          parameters:
            files: {vertex_files}
        validation:
          interior_samples: many
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    _, line, field, message = _only_issue(exc_info)
    assert (line, field) == (7, "validation.interior_samples")
    assert "integer" in message


def test_out_of_range_specification(write_yaml, vertex_files, registry):
    if "synthesiser" not in registry.entries or not registry.names("synthesiser"):
        pytest.skip("no synthesiser registered")
    names = registry.names("synthesiser")
    # one that needs no parameters of its own (coordinated needs its devices)
    name = "dstab-lmi" if "dstab-lmi" in names else names[0]
    path = write_yaml(f"""
        name: spec
        uncertainty:
          name: statespace
          parameters: {{files: {vertex_files}}}
        synthesis:
          name: {name}
          specification:
            min_damping_ratio: 1.5
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    _, line, field, message = _only_issue(exc_info)
    assert (line, field) == (8, "synthesis.specification.min_damping_ratio")
    assert "less than 1" in message


def test_prewarp_above_nyquist_names_the_outputs_section(write_yaml, vertex_files):
    path = write_yaml(f"""
        name: prewarp
        uncertainty:
          name: statespace
          parameters: {{files: {vertex_files}}}
        outputs:
          discrete_sample_rate_hz: 10
          discrete_prewarp_hz: 6
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    _, line, field, message = _only_issue(exc_info)
    assert (line, field) == (5, "outputs")
    assert "Nyquist frequency 5 Hz" in message


def test_unknown_plugin_lists_available(write_yaml):
    path = write_yaml("""
        name: unknown
        uncertainty:
          name: polytop
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    _, line, field, message = _only_issue(exc_info)
    assert (line, field) == (3, "uncertainty.name")
    assert "unknown uncertainty set 'polytop'" in message
    assert "polytope" in message and "statespace" in message


def test_plugin_parameters_validated_by_plugin_model(write_yaml):
    path = write_yaml("""
        name: params
        uncertainty:
          name: statespace
          parameters:
            files: [a.npz]
            colour: blue
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    _, line, field, message = _only_issue(exc_info)
    assert (line, field) == (6, "uncertainty.parameters.colour")


def test_missing_required_key(write_yaml):
    path = write_yaml("""
        name: nothing
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    _, line, field, message = _only_issue(exc_info)
    assert field == "uncertainty" and message == "required key missing"


def test_duplicate_key_is_an_error(write_yaml):
    path = write_yaml("""
        name: one
        uncertainty: {name: polytope}
        name: two
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    _, line, field, message = _only_issue(exc_info)
    assert (line, field) == (3, "name") and "duplicate key (first at line 1)" in message


def test_yaml_is_loaded_safely(write_yaml):
    path = write_yaml("""
        name: !!python/object/apply:os.system ["echo pwned"]
        uncertainty: {name: polytope}
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    assert "invalid YAML" in _only_issue(exc_info)[3]


def test_cli_validate_prints_file_line_path_and_exits_2(write_yaml, capsys):
    path = write_yaml("""
        name: cli
        uncertainty:
          name: statespace
          parameter: {}
        """)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    # the typo is phase one's; the then missing parameters phase two's (both are reported)
    assert err == [f"{path}:2: uncertainty.parameters.files: required key missing",
                   f"{path}:4: uncertainty.parameter: unknown key (not allowed here)"]


def test_cli_validate_ok(write_yaml, vertex_files, capsys):
    path = write_yaml(f"""
        name: ok
        uncertainty: {{name: statespace, parameters: {{files: {vertex_files}}}}}
        """)
    assert main(["validate", str(path)]) == 0
    assert capsys.readouterr().out.strip() == f"{path}: ok"


def test_missing_file_is_a_clear_error(tmp_path, capsys):
    assert main(["validate", str(tmp_path / "nope.yaml")]) == 2
    assert "cannot read file" in capsys.readouterr().err


def test_validation_without_a_controller_is_a_configuration_error(write_yaml, vertex_files):
    """A validation section with nothing to verify used to reach the verify stage and fail
    there as an internal error."""
    path = write_yaml(f"""
        name: nothing-to-verify
        uncertainty:
          name: statespace
          parameters:
            files: {vertex_files}
        validation:
          specification: {{min_damping_ratio: 0.05}}
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    file, line, _, message = _only_issue(exc_info)
    assert file == str(path) and "'validation' verifies a controller" in message
