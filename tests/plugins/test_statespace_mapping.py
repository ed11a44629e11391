"""The ``statespace`` uncertainty set reads files with any variable names through a mapping
(PST's svm_mgen layout: a_mat, b_vr, c_spd, c_p), several files as several operating points;
bad mappings are one line at their YAML line, naming the file."""

import numpy as np
import pytest
import scipy.io

from tcscframe.cli import main
from tcscframe.modelio import parse_variable, read_models, select
from support.results import read_result

OMEGA_0 = 2 * np.pi * 60
N_MAC = 3


def svm_mgen_matrices(stiffness):
    """A 3-machine classical model in PST's state order (all angles, then all speeds, then an
    exciter-like state per machine), absolute angles, constant mechanical power: its
    equal-angle and speed-drift modes are structural. Inputs ``b_vr`` act on the exciter-like
    states, ``c_spd`` and ``c_p`` read speeds and electrical powers."""
    n = 3 * N_MAC
    K = stiffness * np.array([[2.0, -1.2, -0.8], [-1.2, 2.1, -0.9], [-0.8, -0.9, 1.7]])
    H = np.array([4.0, 3.5, 3.0])
    A = np.zeros((n, n))
    ang, spd, exc = np.arange(3), np.arange(3, 6), np.arange(6, 9)
    A[ang, spd] = OMEGA_0
    A[np.ix_(spd, ang)] = -K / (2 * H[:, None])
    A[spd, exc] = -0.2 / (2 * H)              # the exciter-like state changes the power
    A[exc, exc] = [-2.0, -2.5, -3.0]     # distinct: no repeated eigenvalue
    A[np.ix_(spd, spd)] = -0.3 * (np.eye(3) - 1 / 3) / (2 * H[:, None])   # relative damping
    b_vr = np.zeros((n, N_MAC))
    b_vr[exc, np.arange(3)] = 2.0
    c_spd = np.zeros((N_MAC, n))
    c_spd[np.arange(3), spd] = 1.0
    c_p = np.zeros((N_MAC, n))
    c_p[:, ang] = K
    c_p[np.arange(3), exc] = 0.2
    return {"a_mat": A, "b_vr": b_vr, "c_spd": c_spd, "c_p": c_p}


@pytest.fixture
def pst_files(tmp_path):
    paths = []
    for name, stiffness in (("all_lines", 1.0), ("line_out", 0.8)):
        path = tmp_path / f"pst_{name}.mat"
        scipy.io.savemat(path, svm_mgen_matrices(stiffness))
        paths.append(path)
    return paths


def experiment(files, variables, extra=""):
    lines = "\n".join(f"      {key}: {value!r}" for key, value in variables.items())
    return f"""
name: mapped
uncertainty:
  name: statespace
  parameters:
    files: {[p.name for p in files]}
    variables:
{lines}
{extra}"""


def test_mapping_reads_each_file_as_one_operating_point(registry, pst_files):
    mapping = {"A": "a_mat", "B": "b_vr[:, 1]", "C": "c_spd[1, :]"}
    polytope = registry.create("uncertainty set", "statespace",
                               {"files": [str(p) for p in pst_files], "variables": mapping,
                                "remove_reference_mode": False})
    vertices = polytope.vertices()
    assert [v.name for v in vertices] == ["pst_all_lines", "pst_line_out"]
    raw = scipy.io.loadmat(pst_files[1])
    np.testing.assert_array_equal(vertices[1].A, raw["a_mat"])
    np.testing.assert_array_equal(vertices[1].B, raw["b_vr"][:, [1]])
    np.testing.assert_array_equal(vertices[1].C, raw["c_spd"][[1], :])
    np.testing.assert_array_equal(vertices[1].D, np.zeros((1, 1)))


def test_angle_and_speed_indices_let_the_rigid_body_pair_be_recognised_and_removed(
        registry, pst_files):
    from tcscframe.analysis import rigid_body_modes

    files = [str(p) for p in pst_files]
    mapping = {"A": "a_mat", "B": "b_vr[:, 1]", "C": "c_p[1, :]"}
    named = registry.create("uncertainty set", "statespace", {
        "files": files, "variables": mapping, "angle_states": "0:3", "speed_states": [3, 4, 5],
        "remove_reference_mode": False}).vertices()[0]
    assert named.state_names[:4] == ("x0.angle", "x1.angle", "x2.angle", "x3.speed")
    assert rigid_body_modes(named).kinds == ("equal-angle", "speed-drift")
    # by default ('auto') they are removed: a power output sees neither
    removed = registry.create("uncertainty set", "statespace", {
        "files": files, "variables": mapping, "angle_states": "0:3",
        "speed_states": "3:6"}).vertices()
    assert all(v.n_states == 7 for v in removed)
    assert removed[0].metadata["rigid_body_removed"] == ["equal-angle", "speed-drift"]
    assert np.min(np.abs(np.linalg.eigvals(removed[0].A))) > 1e-3


@pytest.mark.parametrize("expression", ["b", "b[:, 2]", "b[1, :]", "b[[0, 3], 1:3]",
                                        "b[-1, ::2]", "b[ 2 , [1,0] ]", "b[1:4]"])
def test_index_expressions_select_as_numpy_does_keeping_every_axis(expression):
    b = np.arange(20.0).reshape(5, 4)
    name, index = parse_variable(expression)
    assert name == "b"
    expected = np.asarray(eval(expression, {"b": b}))      # trusted literal, for reference
    expected = expected.reshape(select(b, index, expression).shape)
    np.testing.assert_array_equal(select(b, index, expression), expected)
    assert select(b, index, expression).ndim == 2


@pytest.mark.parametrize("expression, words", [
    ("b_vx", "no variable 'b_vx' in the file"),
    ("b_vr[:, x]", "bad index expression: index 'x' is not an integer"),
    ("b_vr[:, 9]", "index 9 is out of range for axis 1 of shape (9, 3)"),
    ("b_vr[:, 1, 0]", "indexes 3 axes of an array of shape (9, 3)"),
    ("__import__('os').getcwd()", "bad index expression"),
    ("b_vr[:, 1", "bad index expression"),
])
def test_a_bad_mapping_is_one_line_at_its_yaml_line_naming_the_file(
        expression, words, pst_files, write_yaml, capsys):
    text = experiment(pst_files, {"A": "a_mat", "B": expression, "C": "c_spd[1, :]"})
    path = write_yaml(text, "mapped.yaml")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    line = next(k for k, row in enumerate(path.read_text().splitlines(), 1)
                if row.strip().startswith("B:"))
    assert err, "no error reported"
    first = err[0]
    assert first.startswith(f"{path}:{line}: uncertainty.parameters.variables.B: ")
    assert str(pst_files[0].name) in first and words in first


def test_reading_without_a_mapping_says_how_to_map(pst_files):
    from tcscframe.errors import ConfigurationError

    with pytest.raises(ConfigurationError, match="map them with 'variables'"):
        read_models(pst_files[0])


@pytest.mark.parametrize("field, value, words", [
    ("angle_states", "[0, 1, 99]", "state index 99 is out of range (the models have 9 states)"),
    ("speed_states", '"x:3"', "slice bound 'x' is not an integer"),
])
def test_bad_state_indices_are_reported_at_their_own_line(field, value, words, pst_files,
                                                           write_yaml, capsys):
    other = "speed_states" if field == "angle_states" else "angle_states"
    extra = f"    {field}: {value}\n    {other}: \"0:3\"\n"
    path = write_yaml(experiment(pst_files, {"A": "a_mat", "B": "b_vr[:, 1]",
                                             "C": "c_p[1, :]"}, extra), "states.yaml")
    assert main(["validate", str(path)]) == 2
    line = next(k for k, row in enumerate(path.read_text().splitlines(), 1)
                if row.strip().startswith(f"{field}:"))
    first = capsys.readouterr().err.strip().splitlines()[0]
    assert first.startswith(f"{path}:{line}: uncertainty.parameters.{field}: ")
    assert words in first


def test_a_run_on_mapped_files_reports_the_removed_rigid_body_modes_once(pst_files, tmp_path,
                                                                        write_yaml):
    import json

    from tcscframe.modelio import write_model
    from tcscframe.types import LinearModel

    zero = LinearModel(np.array([[-1.0]]), np.zeros((1, 1)), np.zeros((1, 1)),
                       input_names=("G2.Vref",), output_names=("G2.Pe",)).replace(
        input_names=("G2.Pe",), output_names=("G2.Vref",))
    write_model(zero, tmp_path / "K.npz")
    mapping = {"A": "a_mat", "B": "b_vr[:, 1]", "C": "c_p[1, :]",
               "input_names": ["G2.Vref"], "output_names": ["G2.Pe"]}
    extra = '    angle_states: "0:3"\n    speed_states: "3:6"\n' \
            "controller: {file: K.npz}\n" \
            "validation: {specification: {min_damping_ratio: 0.0}, interior_samples: 3}\n" \
            "outputs: {figures: false}\n"
    path = write_yaml(experiment(pst_files, mapping, extra), "run.yaml")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    result = read_result(tmp_path / "out")
    assert result["uncertainty"]["rigid_body_removed"] == ["equal-angle", "speed-drift"]
    assert result["uncertainty"]["n_states"] == 7
    entry = result["verification"]["controllers"]["full"]
    assert entry["all_points_in_region"] is True
