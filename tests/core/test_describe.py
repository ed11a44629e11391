"""``tcscframe schema result|experiment`` and ``tcscframe plugins NAME``: the schemas validate
what the framework reads and writes, and reject what it would reject."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
import yaml

from tcscframe.cli import main
from tcscframe.describe import RESULT_SCHEMA_VERSION, experiment_schema, result_schema
from tcscframe.modelio import write_model
from tcscframe.testing.synthetic import synthetic_polytope
from support.results import read_result

jsonschema = pytest.importorskip("jsonschema")
CASES = sorted((Path(__file__).resolve().parents[2] / "cases").glob("*.yaml"))


def _validator(schema):
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


@pytest.mark.parametrize("case", CASES, ids=[c.stem for c in CASES])
def test_every_shipped_experiment_fits_the_experiment_schema(case):
    _validator(experiment_schema()).validate(yaml.safe_load(case.read_text()))


def test_the_experiment_schema_rejects_an_unknown_key():
    errors = list(_validator(experiment_schema()).iter_errors(
        {"name": "x", "uncertainty": {"name": "polytope"}, "synthesys": {}}))
    assert errors and "synthesys" in errors[0].message


def test_a_result_fits_the_result_schema(tmp_path, write_yaml):
    files = [write_model(m, tmp_path / f"{m.name}.npz").name
             for m in synthetic_polytope(n_states=4, n_vertices=2, seed=2)]
    path = write_yaml(f"""
        name: schema
        uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
        synthesis: {{name: dstab-lmi}}
        reduction: {{name: balanced-truncation, order: 2}}
        validation: {{interior_samples: 5}}
        outputs: {{figures: false}}
        """)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    result = read_result(tmp_path / "out")
    assert result["schema_version"] == RESULT_SCHEMA_VERSION
    validator = _validator(result_schema())
    validator.validate(result)
    result["status"] = "sort of"
    assert not validator.is_valid(result)


def test_schema_command_prints_json(capsys):
    assert main(["schema", "result"]) == 0
    assert json.loads(capsys.readouterr().out)["properties"]["schema_version"]["const"] == \
        RESULT_SCHEMA_VERSION


def test_plugins_name_lists_parameters_with_types_defaults_and_descriptions(registry):
    from tcscframe.cli import build_parser, cmd_plugins

    out = io.StringIO()
    assert cmd_plugins(build_parser().parse_args(["plugins", "balanced-truncation"]), out) == 0
    text = out.getvalue()
    cls = registry.get("reducer", "balanced-truncation")
    assert text.startswith("reducer 'balanced-truncation'")
    for name, field in cls.Parameters.model_fields.items():
        line = next(line for line in text.splitlines() if line.strip().startswith(f"{name}:"))
        assert repr(field.get_default(call_default_factory=True)) in line
        if field.description:
            assert field.description in line
    assert main(["plugins", "no-such-plugin"]) == 2


def test_the_experiment_schema_states_every_plugins_parameters():
    """Editors complete and check plugin parameters: a misspelt one is rejected by the schema,
    a plant's operating-point parameters too, and every registered name is offered."""
    from tcscframe.registry import get_registry

    schema = experiment_schema()
    validator = _validator(schema)
    good = {"name": "x", "plant": {"name": "kundur-two-area", "parameters": {"variant": "full"}},
            "lineariser": {"name": "analytic"},
            "operating_points": [{"name": "base", "parameters": {}}],
            "uncertainty": {"name": "polytope"},
            "reduction": {"name": "balanced-truncation", "order": 4},
            "synthesis": {"name": "dstab-lmi", "solver": {"name": "ipm"}}}
    validator.validate(good)
    misspelt = json.loads(json.dumps(good))
    misspelt["plant"]["parameters"] = {"varient": "full"}
    errors = list(validator.iter_errors(misspelt))
    assert errors and any("varient" in e.message for e in errors), [e.message for e in errors]
    wrong_point = json.loads(json.dumps(good))
    wrong_point["operating_points"][0]["parameters"] = {"lodas": {}}
    assert not validator.is_valid(wrong_point)
    unknown = json.loads(json.dumps(good))
    unknown["synthesis"]["name"] = "dstab-lmii"
    assert not validator.is_valid(unknown)
    offered = json.dumps(schema)
    registry = get_registry()
    for kind in ("plant", "synthesiser", "reducer", "simulator", "solver backend"):
        for name in registry.names(kind):
            assert f'"const": "{name}"' in offered, (kind, name)
