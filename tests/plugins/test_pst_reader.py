"""The strict reader of PST case files and the column mapping of every table it uses."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe_pst.case import load_case
from tcscframe_pst.columns import TABLES
from tcscframe_pst.reader import CaseFileError, parse_case_text, read_case_file


def test_grammar_numbers_blocks_continuations_comments():
    text = """% a comment
    disp('New England data')   % printing is skipped
    basmva = 100;
    bus = [ 1 1.05 -2.5e-1 +3 .5;  % row 1
            2, 1.0, 1E2, -.25, 7.    % a row ended by a newline
            3 1 ...   continuation; the rest of this line is ignored
              2 3 4 ];
    empty = [];
    col = [0 1]';
    """
    tables = parse_case_text(text, "x.m")
    np.testing.assert_array_equal(tables["bus"].values,
                                  [[1, 1.05, -0.25, 3, 0.5], [2, 1.0, 100, -0.25, 7],
                                   [3, 1, 2, 3, 4]])
    assert tables["bus"].row_lines == (4, 5, 6)
    assert tables["basmva"].values.item() == 100
    assert tables["empty"].values.size == 0
    np.testing.assert_array_equal(tables["col"].values, [[0], [1]])


@pytest.mark.parametrize("text, line, fragment", [
    ("a = [1 2\n3 4];\nb = zeros(3);", 3, "only a number"),
    ("a = [1 2;\n 3 4 5];", 2, "row 2 has 3 entries"),
    ("x = 1;\n\na = [1 - 2];", 3, "unexpected"),
    ("a = [1 2*3];", 1, "an expression"),
    ("a(3) = 1;", 1, "not a matrix assignment"),
    ("a = [1 2\n\n", 1, "never closed"),
    ("a = [1 2] + 1;", 1, "after ']'"),
    ("for k = 1:3", 1, "not a matrix assignment"),
])
def test_errors_carry_file_and_line(text, line, fragment):
    with pytest.raises(CaseFileError) as info:
        parse_case_text(text, "case.m")
    assert str(info.value).startswith(f"case.m:{line}: ")
    assert fragment in str(info.value)
    assert info.value.line == line


def test_every_shipped_case_reads():
    from tcscframe_pst.case import CASES_DIR

    shapes = {p.stem: {k: t.values.shape for k, t in read_case_file(p).items()}
              for p in CASES_DIR.glob("*.m")}
    assert shapes["data16m"]["bus"] == (68, 12)
    assert shapes["data16m"]["line"] == (86, 7)
    assert shapes["data16m"]["mac_con"] == (16, 21)
    assert shapes["data16m"]["exc_con"] == (9, 20)    # the "modified exc_con" wins
    assert shapes["datane"]["mac_con"] == (10, 21)
    assert shapes["d2asbeg"]["mac_con"] == (4, 21)     # rows continued with '...'


def _case_text(table: str, row: list[float]) -> str:
    """A minimal valid two-bus case with ``row`` as the (only or extra) row of ``table``."""
    base = {
        "bus": [[1, 1.0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0], [2, 1.0, 0, 0, 0, 0.5, 0.1, 0, 0, 3, 0, 0]],
        "line": [[1, 2, 0.01, 0.1, 0.02, 0, 0]],
        "mac_con": [[1, 1, 100, 0.1, 0, 1.0, 0.3, 0.2, 5, 0.05, 0.9, 0.5, 0.2, 1, 0.05, 3, 0,
                     0, 1, 0, 0]],
    }
    tables = dict(base)
    tables[table] = tables.get(table, [])[:0] + [row] if table in base else [row]
    if table == "bus":
        tables["bus"] = [row, base["bus"][1]]
    text = []
    for name, rows in tables.items():
        text.append(f"{name} = [")
        text += ["  " + " ".join(repr(float(v)) for v in r) + ";" for r in rows]
        text.append("];")
    return "\n".join(text)


# One distinctive value per column; the row is otherwise valid for the table.
ROWS = {
    "bus": [1, 1.01, 2.5, 0.3, 0.4, 0.05, 0.06, 0.07, 0.08, 1, 0.9, -0.8],
    "line": [1, 2, 0.011, 0.12, 0.013, 1.014, 1.5],
    "mac_con": [1, 1, 110, 0.11, 0.012, 1.13, 0.34, 0.25, 6.1, 0.052, 0.93, 0.54, 0.25, 1.1,
                0.061, 3.2, 0.7, 0.8, 1, 0.09, 0.31, 0.75, 0.65],
    "exc_con": [1, 1, 0.013, 41, 0.021, 0.022, 0.023, 9.5, -9.4, 1.1, 0.71, 3.1, 0.071, 4.2,
                0.81, 0.031, 1.2],
    "pss_con": [1, 1, 21, 9, 0.051, 0.021, 0.052, 0.022, 0.19, -0.049],
    "load_con": [2, 0.1, 0.2, 0.3, 0.4],
    "tcsc_con": [1, 1, 2, 1.5, 0.05, 0.04, -0.03],
    "svc_con": [1, 2, 110, 1.1, -0.9, 33.3, 0.051, 0.21, 0.22],
    "tg_con": [1, 1, 0.99, 20, 1.1, 0.2, 0.4, 0.3, 1.5, 6],
}


@pytest.mark.parametrize("table", sorted(TABLES))
def test_every_column_maps_to_its_field(tmp_path, table):
    """Each documented column number lands in its named field (a shifted or mistyped column
    number fails here)."""
    text = _case_text(table, ROWS[table])
    if table == "pss_con":
        text = _case_text("exc_con", ROWS["exc_con"]) + "\n" + \
            "pss_con = [" + " ".join(map(str, ROWS["pss_con"])) + "];"
    if table == "svc_con":       # an SVC sits at a PV bus
        text = text.replace("0.5 0.1 0.0 0.0 3.0", "0.5 0.1 0.0 0.0 2.0")
    path = tmp_path / "case.m"
    path.write_text(text)
    case = load_case(str(path))
    block = {"bus": case.bus, "line": case.line, "mac_con": case.machine,
             "exc_con": case.exciter, "pss_con": case.pss, "load_con": case.load,
             "tcsc_con": case.tcsc, "svc_con": case.svc, "tg_con": case.governor}[table]
    for column in TABLES[table]:
        if column.number <= len(ROWS[table]):
            assert block[column.field][0] == ROWS[table][column.number - 1], column


def test_absent_optional_columns_take_their_defaults(tmp_path):
    path = tmp_path / "case.m"
    path.write_text(_case_text("line", [1, 2, 0.01, 0.1, 0.0]))
    case = load_case(str(path))
    assert case.line["tap"][0] == 0 and case.line["phase"][0] == 0
    assert case.machine["p_share"][0] == 1 and case.machine["q_share"][0] == 1


def test_missing_required_column_names_table_and_line(tmp_path):
    path = tmp_path / "case.m"
    path.write_text(_case_text("line", [1, 2, 0.01]))
    with pytest.raises(CaseFileError, match=r"case\.m:\d+: line has 3 columns; column 4"):
        load_case(str(path))


@pytest.mark.parametrize("table, row, message", [
    ("exc_con", [4, 1, 0, 7.04, 0.4, 6.67, 1, 7.57, 0, 0.2, -0.2, 200, 4.365, 20, 4.83, 0.091,
                 1.096, 6.53, 1, 6.53], "exc_con row 1: exciter type 4 is unknown"),
    ("exc_con", [3, 1, 0, 7.04, 0, 6.67, 1, 7.57, 0, 0.2, -0.2, 200, 4.365, 20, 4.83, 0.091,
                 1.096, 6.53, 1, 6.53], "exc_con row 1: ST3 exciter needs T_A > 0"),
    ("tg_con", [3, 1, 1, 0.05, 0.3, 1, 0.1, -0.1, 0.5, 5, 0.2, 5, 1],
     "tg_con row 1: turbine model 3 is unknown"),
    ("tg_con", [1, 3, 1, 25, 1, 0.1, 0.5, 0, 1.25, 5], "tg_con row 1: machine 3 is not in"),
    ("svc_con", [1, 2, 100, 1, -1, 33, 0.05, 0, 0, 1], "svc_con row 1: the SVC bus must be "
                                                       "a PV bus"),
    ("exc_con", [1, 7, 0, 40, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9, 0.07, 5.2, 0.91, 0.03, 1],
     "exc_con row 1: machine 7 is not in mac_con"),
    ("load_con", [2, 0.6, 0, 0.6, 0], "load_con row 1: fractions"),
])
def test_unsupported_or_wrong_rows_name_table_row_and_line(tmp_path, table, row, message):
    path = tmp_path / "case.m"
    path.write_text(_case_text(table, row))
    with pytest.raises(CaseFileError) as info:
        load_case(str(path))
    assert message in str(info.value)
    assert str(info.value).startswith(f"{path}:")


def test_ignored_tables_are_dropped_and_reported(tmp_path):
    from tcscframe_pst.params import Overrides

    path = tmp_path / "case.m"
    path.write_text(_case_text("tg_con", [1, 1, 1, 25, 1, 0.1, 0.5, 0, 1.25, 5]))
    case = load_case(str(path), Overrides(ignore_tables=["tg_con"]))
    assert "tg_con" in case.ignored
    assert case.governor["type"].size == 0
    read = load_case(str(path))
    assert "tg_con" not in read.ignored
    np.testing.assert_array_equal(read.governor["t5"], [5.0])


def test_turbine_governors_from_overrides():
    """overrides.tg_con rows land in their fields as the file's do (above); giving the table
    and ignoring it is refused."""
    from tcscframe.errors import ModelError
    from tcscframe_pst.params import Overrides

    row = ROWS["tg_con"]
    case = load_case("datane", Overrides(tg_con=[row]))
    from tcscframe_pst.columns import GOVERNOR

    assert [float(case.governor[c.field][0]) for c in GOVERNOR] == row
    with pytest.raises(ModelError, match=r"overrides.tg_con is given and listed in "
                                         r"overrides.ignore_tables"):
        load_case("datane", Overrides(tg_con=[row], ignore_tables=["tg_con"]))


def test_a_wrong_override_row_names_the_override():
    from tcscframe.errors import ModelError
    from tcscframe_pst.params import Overrides

    with pytest.raises(ModelError, match=r"^overrides\.exc_con row 1: machine 99 is not in"):
        load_case("data16m", Overrides(exc_con=[[1, 99, 0, 30]]))
