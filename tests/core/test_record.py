"""The typed record of a run (tcscframe.record): ``result.json`` is its JSON form, read back
identical; a misspelt, missing or mistyped field, a file of another schema version or no JSON
at all is refused by the published schema and by ``results.load`` in one line naming the file
and the field."""

from __future__ import annotations

import json

import pytest

from tcscframe.errors import ResultError
from tcscframe.modelio import write_model
from tcscframe.pipeline import Progress, run_experiment
from tcscframe.record import RESULT_SCHEMA_VERSION, RunRecord, result_schema
from tcscframe.results import load
from tcscframe.testing.synthetic import synthetic_polytope

jsonschema = pytest.importorskip("jsonschema")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A small design (synthetic 4-state polytope): design, reduction, comparison,
    verification, deployment; the record returned in-process and its folder."""
    folder = tmp_path_factory.mktemp("record")
    files = [write_model(m, folder / f"{m.name}.npz").name
             for m in synthetic_polytope(n_states=4, n_vertices=2, seed=2)]
    path = folder / "experiment.yaml"
    path.write_text(f"""
name: record
uncertainty: {{name: statespace, parameters: {{files: {files}}}}}
synthesis: {{name: dstab-lmi}}
reduction: {{name: balanced-truncation, order: 2, compare: [residualisation]}}
validation: {{interior_samples: 5}}
outputs: {{figures: false}}
""", encoding="utf-8")
    record = run_experiment(path, folder / "out", progress=Progress(None))
    return record, folder / "out"


def _validator():
    schema = result_schema()
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def test_the_record_round_trips_through_result_json(run):
    record, out = run
    assert isinstance(record, RunRecord)
    assert load(out) == record  # the file read back is the record the run returned
    assert RunRecord.model_validate_json(record.model_dump_json()) == record
    raw = json.loads((out / "result.json").read_text())
    assert record.model_dump(mode="json") == raw
    # the sections this run had are there, the ones it had not are left out of the file
    assert {"design", "reduction", "reduction_comparison", "verification", "deployment"} \
        <= raw.keys()
    assert not {"operating_points", "simulation", "maps", "siting"} & raw.keys()
    assert record.simulation is None and record.verification.controllers.keys() == {
        "full", "reduced", "reduced:residualisation"}


def test_the_record_is_frozen(run):
    record, _ = run
    with pytest.raises(Exception, match="frozen"):
        record.status = "infeasible"


def _refused(out, tmp_path, change):
    """``result.json`` changed by ``change``: what the schema and ``load`` say of it."""
    raw = json.loads((out / "result.json").read_text())
    change(raw)
    path = tmp_path / "result.json"
    path.write_text(json.dumps(raw), encoding="utf-8")
    schema_errors = list(_validator().iter_errors(raw))
    with pytest.raises(ResultError) as caught:
        load(path)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{path}: ")
    return schema_errors, message


def test_a_misspelt_field_is_refused_naming_it(run, tmp_path):
    def misspell(raw):
        entry = raw["verification"]["controllers"]["full"]
        entry["certifed"] = entry.pop("certified")

    schema_errors, message = _refused(run[1], tmp_path, misspell)
    assert schema_errors and any("certifed" in e.message for e in schema_errors)
    assert "field verification.controllers.full." in message
    assert "certifed" in message or "certified" in message


def test_a_misspelt_section_is_refused(run, tmp_path):
    schema_errors, message = _refused(
        run[1], tmp_path, lambda raw: raw.update(verificaton=raw.pop("verification")))
    assert schema_errors and "field verificaton: Extra inputs are not permitted" in message


def test_a_missing_field_is_refused_naming_it(run, tmp_path):
    schema_errors, message = _refused(run[1], tmp_path,
                                      lambda raw: raw["reduction"].pop("hinf_error"))
    best = jsonschema.exceptions.best_match(schema_errors)  # within "a Reduction or null"
    assert best.message == "'hinf_error' is a required property"
    assert "field reduction.hinf_error: Field required" in message


def test_a_mistyped_field_is_refused(run, tmp_path):
    def mistype(raw):
        raw["design"]["stages"][0]["wall_time_s"] = "fast"

    schema_errors, message = _refused(run[1], tmp_path, mistype)
    assert schema_errors and "field design.stages.0.wall_time_s:" in message


def test_a_result_of_another_schema_version_is_refused(run, tmp_path):
    schema_errors, message = _refused(run[1], tmp_path,
                                      lambda raw: raw.update(schema_version="0"))
    assert schema_errors
    assert f"reads result schema version {RESULT_SCHEMA_VERSION!r}" in message
    assert "field schema_version: '0'" in message


def test_a_file_that_is_not_json_is_refused(tmp_path):
    path = tmp_path / "result.json"
    path.write_text('{"schema_version": "1",\n  oops}', encoding="utf-8")
    with pytest.raises(ResultError, match=rf"^{path}:2: not JSON"):
        load(path)
    with pytest.raises(ResultError, match="cannot be read"):
        load(tmp_path / "nowhere")


def test_compare_results_reads_records_and_finds_a_changed_number(run, tmp_path, capsys):
    """tools/compare_results.py compares two files through their records: a copy is the
    same, a changed damping ratio is a difference at its field's path, a file it cannot read
    is one line and exit 2."""
    import importlib.util
    from pathlib import Path

    tool = Path(__file__).resolve().parents[2] / "tools" / "compare_results.py"
    spec = importlib.util.spec_from_file_location("compare_results", tool)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    _, out = run
    raw = json.loads((out / "result.json").read_text())
    same, changed, broken = (tmp_path / name for name in ("same", "changed", "broken"))
    for folder in (same, changed, broken):
        folder.mkdir()
    (same / "result.json").write_text(json.dumps(raw))
    raw["verification"]["controllers"]["reduced"]["min_damping_ratio"] += 1e-3
    (changed / "result.json").write_text(json.dumps(raw))
    raw["verification"]["controllers"]["reduced"]["min_damping_ratio_"] = 0.0
    (broken / "result.json").write_text(json.dumps(raw))
    assert module.main([str(out / "result.json"), str(same / "result.json")]) == 0
    assert "out: same; 0 new fields" in capsys.readouterr().out
    assert module.main([str(out / "result.json"), str(changed / "result.json")]) == 1
    assert "changed .verification.controllers.reduced.min_damping_ratio:" in \
        capsys.readouterr().out.replace("  ", " ")
    assert module.main([str(out / "result.json"), str(broken / "result.json")]) == 2
    printed = capsys.readouterr().out.strip()
    assert "\n" not in printed and "min_damping_ratio_: Extra inputs are not permitted" in printed


def test_an_undefined_number_is_null_and_nan_elsewhere_is_refused():
    """JSON has no NaN: a quantity that may be undefined (a Number) is recorded as null, and a
    NaN in a field that must be a number is refused where the record is built, naming the
    field (else the file would hold null there and could not be read back)."""
    from pydantic import ValidationError

    from tcscframe.record import Loop, Mode

    loop = Loop(modes=[], min_damping_ratio=float("nan"))
    assert loop.min_damping_ratio is None
    assert json.loads(loop.model_dump_json()) == {"modes": [], "min_damping_ratio": None}
    with pytest.raises(ValidationError, match="real\n  Input should be a finite number"):
        Mode(real=float("nan"), imag=1.0, frequency_hz=0.16, damping_ratio=0.1, kind="x")
