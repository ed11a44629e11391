"""Fuzzing of the inputs beside experiment files (docs/guarantees.md, "Bad input"): study files,
operating-point grids and maps, PST case-file rows and controller files. Whatever they hold,
``validate`` (``study --dry-run`` for a study) returns 0 or 2 within a few seconds, prints only
one-line messages naming the file, and writes nothing. Bounded and derandomised like
``test_fuzz.py``."""

from __future__ import annotations

import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import yaml
from hypothesis import event, given, settings
from hypothesis import strategies as st

from conftest import REPO
from test_fuzz import FUZZ, MAX_SECONDS, WRONG_VALUES, _cli, _mutate, _snapshot

STUDY = REPO / "cases" / "studies" / "kundur-tcsc-2007-comparison.yaml"
MAP_CASE = REPO / "cases" / "kundur-tcsc-2007-map.yaml"
PST_FILE = REPO / "plugins" / "tcscframe_pst" / "cases" / "d2asbeg.m"
#: what a number in a case file or an axis may be replaced by
TOKENS = ["1e400", "-1e400", "nan", "inf", "1e308", "-1e308", "0", "-0", "1e-320", "",
          "abc", "[", "]", ";", "...", "1+2", "'x'", "99999999999999999999", "%", "1e", "--1"]


def _messages_are_lines(err: str, *names: str) -> None:
    for line in err.splitlines():
        if line.startswith("["):
            continue
        assert "Traceback" not in line, err
        assert line.startswith(names) or line.startswith("tcscframe: error:"), line


def _validate(path: Path, *extra: str, names=None) -> int:
    folder = path.parent
    before = _snapshot(folder)
    code, err, elapsed = _cli(["validate", str(path)] if not extra else [*extra, str(path)])
    event(f"exit {code}")
    assert code in (0, 2), err
    assert elapsed < MAX_SECONDS
    _messages_are_lines(err, *(names or (str(path),)))
    assert _snapshot(folder) == before
    return code


@settings(FUZZ, max_examples=20)
@given(data=st.data())
def test_study_files_never_raise(data):
    """Mutated study files (keys deleted, values of the wrong type, bytes, aliases...) with
    ``study --dry-run``: one line per problem, naming the study file."""
    tree = yaml.safe_load(STUDY.read_text(encoding="utf-8"))
    raw = _mutate(tree, data.draw)
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        (folder / "studies").mkdir()
        shutil.copy(REPO / "cases" / "kundur-tcsc-2007.yaml", folder)
        path = folder / "studies" / STUDY.name
        path.write_bytes(raw)
        before = _snapshot(folder)
        code, err, elapsed = _cli(["study", str(path), "--dry-run", "--out",
                                   str(folder / "out")])
        event(f"exit {code}")
        assert code in (0, 2), err
        assert elapsed < 4 * MAX_SECONDS  # a valid study validates every combination
        # a combination's problem names the base case's file (and the combination)
        _messages_are_lines(err, str(path), str(folder / "kundur-tcsc-2007.yaml"))
        assert _snapshot(folder) == before


AXIS_VALUES = st.one_of(WRONG_VALUES, st.integers(-10, 10 ** 7),
                        st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
                        st.sampled_from([{"from": 0.9, "to": 1.1, "num": 10 ** 7},
                                         {"from": 0.9, "to": 1.1}, {"values": []},
                                         {"values": [1.0], "from": 1.0}, {"set": "loads.L7.p"},
                                         {"set": ["no.such.path"], "values": [1.0]}]))


@settings(FUZZ, max_examples=25)
@given(data=st.data(), where=st.sampled_from(["map-axis", "map-field", "grid-axis"]))
def test_grids_and_maps_never_raise(data, where):
    """Map axes and operating-point grids replaced by anything (10^7 points included: never
    expanded at validate)."""
    tree = yaml.safe_load(MAP_CASE.read_text(encoding="utf-8"))
    spec = tree["maps"][0]
    if where == "map-axis":
        axis = data.draw(st.sampled_from(sorted(spec["grid"])))
        key = data.draw(st.sampled_from([None, "from", "to", "num", "values", "set", "unset"]))
        if key is None:
            spec["grid"][axis] = data.draw(AXIS_VALUES)
        else:
            spec["grid"][axis][key] = data.draw(AXIS_VALUES)
    elif where == "map-field":
        key = data.draw(st.sampled_from(["name", "grid", "parameters", "plant_parameters",
                                         "controllers"]))
        spec[key] = data.draw(AXIS_VALUES)
    else:
        tree["operating_points"].append({"grid": {"L7": data.draw(AXIS_VALUES)}})
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / MAP_CASE.name
        path.write_text(yaml.safe_dump(tree, sort_keys=False), encoding="utf-8")
        _validate(path)


_NUMBER = re.compile(r"(?<![\w.])[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


@settings(FUZZ, max_examples=25)
@given(data=st.data(), kind=st.sampled_from(["number", "delete-row", "duplicate-row", "bytes"]))
def test_pst_case_rows_never_raise(data, kind):
    """A PST case file with a number replaced (1e400, nan, an expression, a bracket...), a row
    deleted or duplicated, or random bytes inserted: the experiment using it validates or is
    refused in one line naming a file."""
    lines = PST_FILE.read_text(encoding="latin-1").splitlines()
    rows = [k for k, line in enumerate(lines) if _NUMBER.search(line.split("%")[0])
            and "=" not in line]
    k = data.draw(st.sampled_from(rows))
    if kind == "number":
        matches = list(_NUMBER.finditer(lines[k].split("%")[0]))
        match = data.draw(st.sampled_from(matches))
        lines[k] = lines[k][:match.start()] + data.draw(st.sampled_from(TOKENS)) + \
            lines[k][match.end():]
    elif kind == "delete-row":
        del lines[k]
    elif kind == "duplicate-row":
        lines.insert(k, lines[k])
    text = "\n".join(lines) + "\n"
    raw = text.encode("latin-1")
    if kind == "bytes":
        offset = data.draw(st.integers(0, len(raw)))
        raw = raw[:offset] + data.draw(st.binary(min_size=1, max_size=6)) + raw[offset:]
    event(kind)
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        (folder / "grid.m").write_bytes(raw)
        path = folder / "pst.yaml"
        path.write_text("name: fuzz\nplant: {name: pst-case, parameters: {file: grid.m, "
                        "overrides: {ignore_tables: [tg_con]}}}\n"
                        "lineariser: {name: analytic}\noperating_points: [{name: base}]\n"
                        "uncertainty: {name: polytope}\n", encoding="utf-8")
        _validate(path)


ARRAYS = st.sampled_from([
    np.array([[np.nan]]), np.array([[np.inf]]), np.array([[1e308]]), np.zeros((0, 0)),
    np.zeros((2, 3)), np.array([["a"]]), np.array([[1 + 1j]]), np.zeros((1, 1, 1)),
    np.array(1.0), np.array([1.0, 2.0]), np.full((3, 3), -1.0), np.eye(1)])


@settings(FUZZ, max_examples=25)
@given(data=st.data(), kind=st.sampled_from(["array", "drop", "names", "bytes", "suffix"]))
def test_controller_files_never_raise(data, kind):
    """A given controller's file with a matrix replaced (NaN, complex, strings, wrong shape),
    a matrix missing, wrong name lists, random bytes or a wrong suffix."""
    from tcscframe.modelio import write_model
    from tcscframe.testing.synthetic import synthetic_polytope
    from tcscframe.types import LinearModel

    models = synthetic_polytope(n_states=3, n_vertices=2, seed=1)
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        for model in models:
            write_model(model, folder / f"{model.name}.npz")
        given = LinearModel(-np.eye(1), np.ones((1, 1)), 0.01 * np.ones((1, 1)),
                            np.zeros((1, 1)), input_names=models[0].output_names,
                            output_names=models[0].input_names)
        write_model(given, folder / "K.npz")
        arrays = dict(np.load(folder / "K.npz", allow_pickle=False))
        name = "K.npz"
        if kind == "array":
            arrays[data.draw(st.sampled_from(["A", "B", "C", "D"]))] = data.draw(ARRAYS)
        elif kind == "drop":
            del arrays[data.draw(st.sampled_from(sorted(arrays)))]
        elif kind == "names":
            key = data.draw(st.sampled_from([k for k in arrays if "name" in k] or ["A"]))
            arrays[key] = data.draw(st.sampled_from([np.array(["a", "b", "c"]), np.array([]),
                                                     np.array([1.0]), np.array("x")]))
        if kind == "bytes":
            (folder / name).write_bytes(data.draw(st.binary(max_size=200)))
        else:
            if kind == "suffix":
                name = data.draw(st.sampled_from(["K.mat", "K.txt", "K"]))
                (folder / "K.npz").rename(folder / name)
            else:
                np.savez(folder / name, **arrays)
        path = folder / "given.yaml"
        path.write_text(yaml.safe_dump({
            "name": "fuzz", "uncertainty": {"name": "statespace", "parameters": {
                "files": [f"{m.name}.npz" for m in models]}},
            "controller": {"file": name},
            "validation": {"lmi": False, "interior_samples": 0,
                           "specification": {"min_damping_ratio": 0.0}}}), encoding="utf-8")
        _validate(path)
