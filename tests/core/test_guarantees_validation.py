"""``validate`` finds what a run would fail on late, and says where (docs/guarantees.md):
operating-point names, model files, controller signals, infinite numbers, simulation events and
signals, parameter ranges, uninstalled backends, plugin-parameter errors at their own lines."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tcscframe.cli import main
from tcscframe.errors import ConfigurationError
from tcscframe.modelio import read_models, write_model
from tcscframe.schema import load_experiment
from tcscframe.testing.synthetic import synthetic_polytope

KUNDUR = """
name: kundur
plant:
  name: kundur-two-area
  parameters: {variant: design}
lineariser: {name: analytic}
operating_points:
  - name: base
  - name: case-2
    parameters: {loads: {L7: {p: 1.1, q: 1.1}, L9: {p: 1.1, q: 1.1}}}
uncertainty: {name: polytope}
"""
# what a 'validation' section verifies (appended last: the asserted line numbers stay)
GIVEN_CONTROLLER = "controller: {factors: [{num: [1.0], den: [1.0]}], gain: 0.1}\n"


def _issues(path):
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    return exc_info.value.issues


def _only(path):
    issues = _issues(path)
    assert len(issues) == 1, issues
    return issues[0]


# -- 3. operating-point names ---------------------------------------------------------------
def test_validation_point_named_like_a_design_point_is_refused(write_yaml):
    """What was seen 3: a validation point named ``case-2`` overwrote the design point's
    record; the old error said ``FILE:1: Value error, operating point names must be unique``."""
    path = write_yaml(KUNDUR + """
validation:
  operating_points:
    - {name: both+2%, parameters: {loads: {L7: {p: 1.02}}}}
    - {name: case-2, parameters: {loads: {L7: {p: 0.9}}}}
  specification: {min_damping_ratio: 0.05}
""" + GIVEN_CONTROLLER)
    file, line, field, message = _only(path)
    assert (file, line, field) == (str(path), 15, "validation.operating_points.1.name")
    assert "'case-2' is already used at line 8 (operating_points.1.name)" in message


def test_duplicate_design_point_names_the_second(write_yaml):
    path = write_yaml(KUNDUR.replace("uncertainty:", "  - {name: base}\nuncertainty:"))
    _, line, field, message = _only(path)
    assert (line, field) == (10, "operating_points.2.name") and "line 7" in message


# -- 4. model files ---------------------------------------------------------------------------
def _statespace(write_yaml, files):
    return write_yaml(f"""
        name: files
        uncertainty:
          name: statespace
          parameters:
            files: {files}
        """)


def _bad_files(folder):
    a = -np.eye(4)[None].repeat(2, 0)
    b = np.ones((3, 4, 1))
    c = np.ones((2, 1, 4))
    np.savez(folder / "lengths.npz", A=a, B=b, C=c)
    np.savez(folder / "complex.npz", A=-np.eye(2) + 1j, B=np.ones((2, 1)), C=np.ones((1, 2)))
    np.savez(folder / "strings.npz", A=np.array([["a", "b"], ["c", "d"]]), B=np.ones((2, 1)),
             C=np.ones((1, 2)))
    (folder / "empty.npz").write_bytes(b"")
    np.savez(folder / "rows.npz", A=-np.eye(4), B=np.ones((5, 1)), C=np.ones((1, 4)))
    np.savez(folder / "nan.npz", A=-np.eye(2) * np.nan, B=np.ones((2, 1)), C=np.ones((1, 2)))
    np.savez(folder / "names.npz", A=-np.eye(2), B=np.ones((2, 1)), C=np.ones((1, 2)),
             state_names=np.array(["x"]))
    return {"lengths.npz": "stacks of different lengths: A holds 2 models, B holds 3",
            "complex.npz": "A is complex",
            "strings.npz": "A must be a numeric array",
            "empty.npz": "cannot read model file",
            "rows.npz": "B has shape (5, 1) per model; with 4 states",
            "nan.npz": "A has non-finite entries",
            "names.npz": "state_names holds 1 names for 2 states"}


def test_bad_model_files_are_configuration_errors_naming_file_and_line(write_yaml, tmp_path):
    """What was seen 4: stacks of different lengths silently truncated, complex A kept its real
    part, string and 0-byte files ended in tracebacks, a wrong B row count said ``cannot
    reshape``."""
    expected = _bad_files(tmp_path)
    for name, message in expected.items():
        with pytest.raises(ConfigurationError, match=re.escape(message)) as exc_info:
            read_models(tmp_path / name)
        assert exc_info.value.issues[0][0] == str(tmp_path / name)
    path = _statespace(write_yaml, list(expected))
    issues = _issues(path)
    assert len(issues) == len(expected)
    for index, (file, line, field, message) in enumerate(issues):
        name = list(expected)[index]
        assert (file, line, field) == (str(path), 5, f"uncertainty.parameters.files.{index}")
        assert message.startswith(str(tmp_path / name)) and expected[name] in message


def test_model_files_with_different_signals_are_refused(write_yaml, tmp_path):
    first, second = synthetic_polytope(n_states=3, n_vertices=2, seed=1)
    write_model(first, tmp_path / "one.npz")
    write_model(second.replace(input_names=("other",)), tmp_path / "two.npz")
    _, _, field, message = _only(_statespace(write_yaml, ["one.npz", "two.npz"]))
    assert field == "uncertainty.parameters.files.1" and "share their signals" in message


def _controller(tmp_path, inputs=("Ptie",)):
    from tcscframe.types import LinearModel

    model = LinearModel([[-1.0]], [[1.0] * len(inputs)], [[1.0]],
                        input_names=inputs, output_names=("Xsup",), name="k")
    write_model(model, tmp_path / "k.npz")


def test_controller_file_whose_signals_miss_the_plant_names_file_and_line(write_yaml,
                                                                           tmp_path):
    """What was seen 4: ``ValueError: controller inputs ['Ptie'] not found among ['y0']``."""
    _controller(tmp_path)
    path = write_yaml(KUNDUR + "controller: {file: k.npz}\n")
    file, line, field, message = _only(path)
    assert (file, line, field) == (str(path), 11, "controller.file")
    assert "controller inputs ['Ptie'] are not plant outputs" in message
    assert str(tmp_path / "k.npz") in message


def test_controller_signals_checked_against_statespace_models_at_run(write_yaml, tmp_path,
                                                                     capsys):
    for model in synthetic_polytope(n_states=3, n_vertices=2, seed=1):
        write_model(model, tmp_path / f"{model.name}.npz")
    _controller(tmp_path, inputs=("Ptie", "extra"))
    path = write_yaml("""
        name: given
        uncertainty: {name: statespace, parameters: {files: [vertex-1.npz, vertex-2.npz]}}
        controller: {file: k.npz}
        validation: {lmi: false, interior_samples: 0, specification: {min_damping_ratio: 0.05}}
        """)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    [line] = [t for t in capsys.readouterr().err.splitlines() if not t.startswith("[")]
    assert line.startswith(f"{path}:3: controller.file: {tmp_path / 'k.npz'}: controller "
                           f"inputs ['Ptie', 'extra'] are not plant outputs")
    assert not (tmp_path / "out").exists()


# -- 5. infinite numbers ------------------------------------------------------------------------
@pytest.mark.parametrize("value", [".inf", "-.inf", ".nan", "1e400"])
def test_infinite_plant_parameters_are_refused_at_their_line(write_yaml, value):
    """What was seen 5: ``.inf`` plant parameters validated and the run died with ``A of linear
    model 'base' has non-finite entries``."""
    path = write_yaml(KUNDUR.replace("{variant: design}",
                                     f"{{variant: design, tcsc_time_constant: {value}}}"))
    _, line, field, message = _only(path)
    assert (line, field) == (4, "plant.parameters.tcsc_time_constant")
    assert "finite" in message or "greater than 0" in message


def test_infinite_numbers_anywhere_are_refused(write_yaml):
    path = write_yaml(KUNDUR.replace("p: 1.1, q: 1.1}, L9", "p: .inf, q: 1.1}, L9") + """
validation:
  interior_samples: 0
  specification: {min_damping_ratio: 0.05, max_pole_magnitude: .inf}
""")
    fields = {issue[2] for issue in _issues(path)}
    assert fields == {"operating_points.1.parameters.loads.L7.p",
                      "validation.specification.max_pole_magnitude"}


def test_every_model_of_yaml_input_refuses_non_finite_floats(registry):
    """The class, not the instance: every plugin's parameter model (and its nested models) and
    every section of the experiment and study schemas share the finite-float setting, through
    the one strict base."""
    import pydantic

    from tcscframe import schema

    def models(model, seen):
        if model in seen:
            return
        seen.add(model)
        for info in model.model_fields.values():
            for arg in [info.annotation, *getattr(info.annotation, "__args__", ())]:
                for inner in [arg, *getattr(arg, "__args__", ())]:
                    if isinstance(inner, type) and issubclass(inner, pydantic.BaseModel):
                        models(inner, seen)

    from tcscframe.interfaces import StrictParameters
    from tcscframe.config.grids import GridSpec
    from tcscframe.config.maps import MapSpec
    from tcscframe.study.spec import StudySpec

    seen: set = set()
    for top in (schema.Experiment, StudySpec, GridSpec, MapSpec):
        models(top, seen)
    for kind in registry.entries.values():
        for entry in kind.values():
            models(entry.cls.Parameters, seen)
            if hasattr(entry.cls, "OperatingPointParameters"):
                models(entry.cls.OperatingPointParameters, seen)
    assert len(seen) > 20
    assert [m for m in seen if m.model_config.get("allow_inf_nan") is not False] == []
    # one base for all of them: a model that does not derive from it is a second copy
    assert [m for m in seen if not issubclass(m, StrictParameters)] == []


def test_numbers_that_would_crash_or_hang_a_run_are_refused(write_yaml):
    """Found while hardening: a negative seed ended the run in numpy's ValueError traceback, and
    ``interior_samples: 100000000`` ran until killed."""
    path = write_yaml(KUNDUR + "validation: {seed: -1, interior_samples: 100000000, specification: {min_damping_ratio: 0.05}}\n")
    assert {issue[2] for issue in _issues(path)} == {"validation.seed",
                                                     "validation.interior_samples"}


@pytest.mark.parametrize("factors, field, message", [
    ("[{num: [1], den: [0, 0]}]", "controller.factors.0", "the denominator is zero"),
    ("[{num: [1], den: []}]", "controller.factors.0.den", "at least 1 item"),
    ("[{num: [1, 2, 3], den: [1, 1]}]", "controller", "improper"),
])
def test_transfer_function_factors_that_cannot_be_realised_are_refused(write_yaml, factors,
                                                                       field, message):
    """Found while hardening: a zero denominator ended the run in python-control's ValueError
    traceback."""
    path = write_yaml(KUNDUR + f"controller: {{factors: {factors}}}\n")
    _, line, found, text = _only(path)
    assert (line, found) == (11, field) and message in text


def test_proper_product_of_improper_factors_is_accepted(write_yaml):
    load_experiment(write_yaml(KUNDUR + "controller: {factors: [{num: [1, 2], den: [1]}, "
                                        "{num: [1], den: [1, 2, 1]}]}\n"))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # numpy says "overflow" first
def test_finite_but_absurd_numbers_fail_in_one_line(write_yaml, tmp_path, capsys):
    """Found by fuzzing ``run``: coefficients of 1e308 validate (they are finite) and overflowed
    to NaN inside a stage, ending in scipy's ``ValueError: array must not contain infs or NaNs``.
    A numerical failure in a stage is a NumericalError (exit 4) that names the stage."""
    for model in synthetic_polytope(n_states=3, n_vertices=2, seed=1):
        write_model(model, tmp_path / f"{model.name}.npz")
    path = write_yaml("""
        name: absurd
        uncertainty: {name: statespace, parameters: {files: [vertex-1.npz, vertex-2.npz]}}
        controller: {factors: [{num: [1.0e+308, 0.5], den: [1, 2]}], gain: 0.5}
        validation: {lmi: false, interior_samples: 3, specification: {min_damping_ratio: 0.05}}
        outputs: {figures: false, report: false}
        """)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 4  # ExitCode.NUMERICAL
    [line] = [t for t in capsys.readouterr().err.splitlines()
              if t.startswith("tcscframe: error:")]
    assert "failed numerically" in line and "TCSCFRAME_DEBUG" in line
    assert not (tmp_path / "out").exists()


# -- 6. late errors that validate finds -----------------------------------------------------------
SIMULATION = KUNDUR + """
simulation:
  name: scipy-dae
  duration: 5.0
  plant_parameters: {variant: full}
  events:
    - {time: 1.0, changes: {loads: {L7: {p: 1.1}}}}
    - {time: 2.0, changes: %s}
  signals: [TCSC.X, %s]
"""


@pytest.mark.parametrize("changes, signal, field, message", [
    ("{loads: {L8: {p: 1.1}}}", "G1.omega", "simulation.events.1.changes.loads",
     "unknown load(s) ['L8']"),
    ("{lods: {}}", "G1.omega", "simulation.events.1.changes.lods", "unknown key"),
    ("{}", "G5.omega", "simulation.signals.1", "unknown signal 'G5.omega'"),
])
def test_simulation_events_and_signals_are_resolved_against_the_plant(write_yaml, changes,
                                                                      signal, field, message):
    """What was seen 6: unknown loads and ``lods:`` failed after the whole run with a pydantic
    dump; unknown signals gave empty plots."""
    path = write_yaml(SIMULATION % (changes, signal))
    _, line, found, text = _only(path)
    assert found == field and message in text
    assert line == (19 if "signals" in field else 18)


def test_signals_follow_the_simulated_plant_variant(write_yaml):
    """G3 is the infinite bus of the design variant: its speed exists only in the full model
    the simulation uses."""
    load_experiment(write_yaml(SIMULATION % ("{}", "G3.omega")))
    path = write_yaml(SIMULATION.replace("  plant_parameters: {variant: full}\n", "")
                      % ("{}", "G3.omega"))
    assert _only(path)[2] == "simulation.signals.1"


def test_tcsc_compensation_that_cancels_the_circuit_is_refused(write_yaml):
    """What was seen 6: 0.475..0.99 passed validate and failed in run without a line."""
    for compensation in (0.475, 0.8, 0.99):
        path = write_yaml(KUNDUR.replace("{variant: design}",
                                         f"{{tcsc_compensation: {compensation}}}"))
        _, line, field, message = _only(path)
        assert (line, field) == (4, "plant.parameters")
        assert "series resonance" in message and "below 0.47" in message
    load_experiment(write_yaml(KUNDUR.replace("{variant: design}", "{tcsc_compensation: 0.47}")))


def _uninstalled_backend(registry):
    installed = {e.name for e in registry.entries["solver backend"].values() if e.available}
    missing = sorted(set(registry.names("solver backend")) - installed)
    if not missing:
        pytest.skip("every registered backend is installed")
    return missing[0]


@pytest.mark.parametrize("section", ["validation", "synthesis"])
def test_uninstalled_backend_is_found_by_validate(write_yaml, registry, section):
    """What was seen 6: an uninstalled backend in ``validation.solver`` failed only after
    synthesis."""
    name = _uninstalled_backend(registry)
    extra = (f"validation:\n  solver: {{name: {name}}}\n  specification: {{min_damping_ratio: 0.05}}\n" if section == "validation" else
             f"synthesis:\n  name: dstab-lmi\n  solver: {{name: {name}}}\n")
    path = write_yaml(KUNDUR + extra + (GIVEN_CONTROLLER if section == "validation" else ""))
    _, line, field, message = _only(path)
    assert field == f"{section}.solver.name" and line == (12 if section == "validation" else 13)
    assert f"solver backend {name!r} needs" in message and "not installed" in message


@pytest.mark.parametrize("which", ["uninstalled", "unknown"])
def test_backend_lists_say_installed_and_not_installed(write_yaml, registry, which):
    """What was seen: ``solver: gurobi`` listed as "available" backends three of which were
    not installed; ``solver: cvxopt`` without CVXOPT did not list the installed ones."""
    name = _uninstalled_backend(registry) if which == "uninstalled" else "gurobi"
    path = write_yaml(KUNDUR + f"synthesis:\n  name: dstab-lmi\n  solver: {{name: {name}}}\n")
    _, _, _, message = _only(path)
    entries = registry.entries["solver backend"].values()
    installed = sorted(e.name for e in entries if e.available)
    missing = sorted(e.name for e in entries if not e.available)
    assert f"installed: {', '.join(installed)}" in message
    assert not missing or f"not installed: {', '.join(missing)}" in message


def test_auto_backend_needs_an_installed_backend(write_yaml, registry, monkeypatch):
    monkeypatch.setattr(type(registry), "backend_preference", lambda self: [])
    path = write_yaml(KUNDUR + "validation: {interior_samples: 0, specification: {min_damping_ratio: 0.05}}\n" + GIVEN_CONTROLLER)
    _, _, field, message = _only(path)
    assert field == "validation" and "no solver backend is installed for 'auto'" in message
    load_experiment(write_yaml(KUNDUR + "validation: {lmi: false, specification: {min_damping_ratio: 0.05}}\n" + GIVEN_CONTROLLER))


def test_uninstalled_reducer_is_found_by_validate(write_yaml, registry):
    missing = [e.name for e in registry.entries["reducer"].values() if not e.available]
    if not missing:
        pytest.skip("every reducer is installed")
    path = write_yaml(KUNDUR + f"synthesis: {{name: dstab-lmi}}\nreduction:\n  name: "
                      f"balanced-truncation\n  order: 4\n  compare: [{missing[0]}]\n")
    _, _, field, message = _only(path)
    assert field == "reduction.compare.0" and "not installed" in message


# -- 7. plugin-parameter errors at their own lines ----------------------------------------------
def test_plant_parameter_error_is_reported_once_at_its_own_line(write_yaml):
    """What was seen 7: an error in ``plant.parameters`` was repeated at the lines of
    ``validation.plant_parameters`` and ``simulation.plant_parameters``."""
    text = KUNDUR.replace("{variant: design}", "{variant: design, washout_time_constant: -1}")
    path = write_yaml(text + """
validation:
  specification: {min_damping_ratio: 0.05}
  plant_parameters: {variant: full}
simulation:
  name: scipy-dae
  duration: 1.0
  plant_parameters: {variant: full, tcsc_time_constant: 0}
""" + GIVEN_CONTROLLER)
    issues = _issues(path)
    assert [(line, field) for _, line, field, _ in issues] == [
        (4, "plant.parameters.washout_time_constant"),
        (18, "simulation.plant_parameters.tcsc_time_constant")]


def test_plugin_errors_are_reported_with_structural_errors(write_yaml):
    """What was seen 7: when a structural error was present, plugin-parameter errors were not
    reported at all."""
    path = write_yaml(KUNDUR.replace("{variant: design}", "{variant: desing}")
                      + "validation: {interior_sample: 3, lmi: false, specification: {min_damping_ratio: 0.05}}\n")
    fields = [(line, field) for _, line, field, _ in _issues(path)]
    assert fields == [(4, "plant.parameters.variant"), (11, "validation.interior_sample")]


def test_cli_validate_reports_every_issue_as_one_line_each(write_yaml, capsys):
    path = write_yaml(KUNDUR.replace("{variant: design}", "{variant: desing}")
                      + "validation: {interior_sample: 3, lmi: false, specification: {min_damping_ratio: 0.05}}\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert [line.split(": ")[0] for line in err] == [f"{path}:4", f"{path}:11"]
    assert json.dumps(err)  # plain text, no traceback
