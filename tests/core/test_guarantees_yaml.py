"""The YAML loader is bounded in time and memory and every bad file is one clear line
(docs/guarantees.md)."""

from __future__ import annotations

import time

import pytest

from tcscframe.cli import main
from tcscframe.errors import ConfigurationError
from tcscframe.schema import load_experiment
from tcscframe.yamlio import MAX_FILE_BYTES, MAX_NODES, load_yaml


def _laughs(levels: int) -> str:
    """The classic "billion laughs": ``levels`` levels of nine aliases each (~500 bytes for
    ten levels, 9**10 nodes once expanded)."""
    lines = ["name: lol", "uncertainty: {name: polytope}",
             'a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [" + ",".join([f"*a{k - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def _refusal(tmp_path, content, capsys, name="bad.yaml"):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    started = time.perf_counter()
    assert main(["validate", str(path)]) == 2
    elapsed = time.perf_counter() - started
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    assert err[0].startswith(str(path))
    return err[0], elapsed


@pytest.mark.parametrize("levels", [7, 10])
def test_billion_laughs_is_refused_at_once(tmp_path, capsys, levels):
    """What was seen 2: ten levels of nine aliases ran for more than ten minutes."""
    text = _laughs(levels)
    assert len(text) < 600
    line, elapsed = _refusal(tmp_path, text, capsys)
    assert f"more than {MAX_NODES} nodes" in line and "aliases" in line
    assert elapsed < 2.0  # measured well below 0.1 s; today's main never returns


def test_large_file_is_refused_before_parsing(tmp_path, capsys):
    """What was seen 2: a 50 MB file of two million keys grew past 2 GB."""
    body = "".join(f"k{k}: {k}\n" for k in range(MAX_FILE_BYTES // 8))
    line, elapsed = _refusal(tmp_path, "name: big\nuncertainty: {name: polytope}\n" + body,
                             capsys)
    assert f"larger than {MAX_FILE_BYTES} bytes" in line
    assert elapsed < 2.0


def test_many_nodes_below_the_size_limit_are_refused(tmp_path, capsys):
    body = "x: [" + ",".join(["0"] * (MAX_NODES + 10)) + "]\n"
    line, _ = _refusal(tmp_path, "name: n\nuncertainty: {name: polytope}\n" + body, capsys)
    assert f"more than {MAX_NODES} nodes" in line


def test_aliases_within_the_budget_still_work(write_yaml):
    path = write_yaml("""
        name: shared
        uncertainty: {name: polytope}
        plant: {name: kundur-two-area}
        lineariser: {name: analytic}
        operating_points:
          - {name: a, parameters: &heavy {loads: {L7: {p: 1.1, q: 1.1}}}}
          - {name: b, parameters: *heavy}
        """)
    experiment = load_experiment(path).experiment
    assert experiment.operating_points[1].parameters == {"loads": {"L7": {"p": 1.1, "q": 1.1}}}


def test_duplicate_key_walk_does_not_follow_aliases(tmp_path):
    """The duplicate-key and line walks visit each node once: 9**4 = 6 561 expanded nodes (below
    the budget) are walked as the 40 nodes of the file."""
    path = tmp_path / "ok.yaml"
    path.write_text(_laughs(4))
    started = time.perf_counter()
    data, lines = load_yaml(path)
    assert time.perf_counter() - started < 2.0
    assert len(data["a3"]) == 9 and ("a3", 8) in lines and ("a3", 8, 0) not in lines


@pytest.mark.parametrize("content, expected", [
    ("name: café\nuncertainty: {name: polytope}\n".encode("latin-1"),
     ":1: the file is not UTF-8: byte 0xe9"),
    ("name: x\nuncertainty: {name: polytope}\n".encode("utf-16"), "UTF-16 encoded"),
    ("name: x\nuncertainty: {name: polytope}\n".encode("utf-16-le"), ":1: the file contains "
     "a NUL byte"),
    (b"name: x\nuncertainty: {name: poly\x00tope}\n", ":2: the file contains a NUL byte"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "NUL byte"),
    (b"name: x\nuncertainty: {name: polytope}\n\xc2\x80\n", ":3: the file contains the control "
     "character U+0080"),
])
def test_bad_encodings_are_one_line(tmp_path, capsys, content, expected):
    """What was seen 5: Latin-1, UTF-16 and NUL bytes ended in UnicodeDecodeError or
    ReaderError tracebacks (the control character was found by tests/test_fuzz.py)."""
    line, _ = _refusal(tmp_path, content, capsys)
    assert expected in line


@pytest.mark.parametrize("content, expected", [
    ("name: t\nuncertainty:\n\tname: polytope\n", ":3:"),
    ("name: t\nuncertainty:\n  name: polytope\n  parameters:\n  \tfiles: [a.npz]\n", ":5:"),
])
def test_tab_indentation_is_named_as_a_tab(tmp_path, capsys, content, expected):
    """What was seen: tab indentation gave the line but never said "tab"."""
    line, _ = _refusal(tmp_path, content.encode(), capsys)
    assert expected in line and "tab character" in line


def test_utf8_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.yaml"
    path.write_bytes("name: bom\nuncertainty: {name: polytope}\n".encode("utf-8-sig"))
    assert load_yaml(path)[0]["name"] == "bom"


@pytest.mark.parametrize("content, expected", [
    ("name: &x [*x]\nuncertainty: {name: polytope}\n", ":1: recursive YAML alias"),
    ("name: x\nuncertainty: {name: polytope}\nd: " + "[" * 3000 + "]" * 3000 + "\n",
     "nesting"),  # ours (deeper than 50 levels) or libyaml's (maximum nesting depth)
    ("name: x\nuncertainty: {name: polytope}\nd: " + "1" * 5000 + "\n", "invalid YAML value"),
    ("name: x\nuncertainty: {name: polytope}\n? [a, b]\n: 1\n", ":3: a key must be plain"),
])
def test_pathological_yaml_is_one_line(tmp_path, capsys, content, expected):
    line, _ = _refusal(tmp_path, content, capsys)
    assert expected in line


def test_duplicate_key_names_the_dotted_path(write_yaml):
    """What was seen 7: a duplicate key's path was the bare key."""
    path = write_yaml("""
        name: dup
        uncertainty:
          name: statespace
          parameters:
            files: [a.npz]
            files: [b.npz]
        """)
    with pytest.raises(ConfigurationError) as exc_info:
        load_experiment(path)
    [(_, line, field, message)] = exc_info.value.issues
    assert (line, field) == (6, "uncertainty.parameters.files")
    assert message == "duplicate key (first at line 5)"
