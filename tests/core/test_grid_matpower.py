"""The MATPOWER reader and its load flow: PYPOWER's cases (case9 ... case300) written out as
``.m`` files agree with PYPOWER's own Newton-Raphson to 1e-8 in voltage and angle; a file in
MATPOWER's own layout (comments, gencost, bus_name) is read; bad files are one-line
``FILE:LINE`` errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tcscframe import grid
from tcscframe.errors import ModelError

pypower = pytest.importorskip("pypower.api")

SHIPPED = Path(__file__).resolve().parents[2] / "plugins" / "tcscframe_matpower" / "cases"
OPTIONS = dict(VERBOSE=0, OUT_ALL=0, PF_TOL=1e-12)


def _pypower_solution(ppc):
    result, ok = pypower.runpf(ppc, pypower.ppoption(**OPTIONS))
    assert ok
    return result["bus"][:, 7], np.deg2rad(result["bus"][:, 8])


def _assert_agrees(case, ppc, q_limits=False):
    network, flow = grid.matpower_load_flow(case, q_limits=q_limits, tolerance=1e-12)
    magnitude, angle = _pypower_solution(ppc)
    assert np.max(np.abs(np.abs(flow.voltage) - magnitude[network.buses])) < 1e-8
    assert np.max(np.abs(np.angle(flow.voltage) - angle[network.buses])) < 1e-8
    return network, flow


@pytest.mark.parametrize("name", ["case9", "case14", "case30", "case39", "case57", "case118",
                                  "case300"])
def test_load_flow_agrees_with_pypower(name, tmp_path):
    ppc = getattr(pypower, name)()
    path = grid.write_matpower(tmp_path / f"{name}.m", name, ppc["baseMVA"], ppc["bus"],
                               ppc["gen"], ppc["branch"])
    case = grid.read_matpower(path)
    assert case.bus.shape == ppc["bus"].shape and case.base_mva == ppc["baseMVA"]
    _, flow = _assert_agrees(case, ppc)
    assert flow.mismatch <= 1e-12


@pytest.mark.parametrize("name", ["case14", "case39"])
def test_shipped_cases_are_pypowers_and_solve_like_it(name):
    case = grid.read_matpower(SHIPPED / f"{name}.m")
    ppc = getattr(pypower, name)()
    assert np.array_equal(case.bus, ppc["bus"]) and np.array_equal(case.branch, ppc["branch"])
    _assert_agrees(case, ppc)


CASE9_AS_MATPOWER_WRITES_IT = """\
function mpc = case9
%CASE9    Power flow data for 9 bus, 3 generator case.
%   Please see CASEFORMAT for details on the case file format.

%% MATPOWER Case Format : Version 2
mpc.version = '2';

%%-----  Power Flow Data  -----%%
%% system MVA base
mpc.baseMVA = 100;

%% bus data
%	bus_i	type	Pd	Qd	Gs	Bs	area	Vm	Va	baseKV	zone	Vmax	Vmin
mpc.bus = [
	1	3	0	0	0	0	1	1	0	345	1	1.1	0.9;
	2	2	0	0	0	0	1	1	0	345	1	1.1	0.9;
	3	2	0	0	0	0	1	1	0	345	1	1.1	0.9;
	4	1	0	0	0	0	1	1	0	345	1	1.1	0.9;
	5	1	90	30	0	0	1	1	0	345	1	1.1	0.9;
	6	1	0	0	0	0	1	1	0	345	1	1.1	0.9;
	7	1	100	35	0	0	1	1	0	345	1	1.1	0.9;
	8	1	0	0	0	0	1	1	0	345	1	1.1	0.9;
	9	1	125	50	0	0	1	1	0	345	1	1.1	0.9;
];

%% generator data
%	bus	Pg	Qg	Qmax	Qmin	Vg	mBase	status	Pmax	Pmin
mpc.gen = [
	1	0	0	300	-300	1	100	1	250	10;
	2	163	0	300	-300	1	100	1	300	10;
	3	85	0	300	-300	1	100	1	270	10;
];

%% branch data
%	fbus	tbus	r	x	b	rateA	rateB	rateC	ratio	angle	status	angmin	angmax
mpc.branch = [
	1	4	0	0.0576	0	250	250	250	0	0	1	-360	360;
	4	5	0.017	0.092	0.158	250	250	250	0	0	1	-360	360;
	5	6	0.039	0.17	0.358	150	150	150	0	0	1	-360	360;
	3	6	0	0.0586	0	300	300	300	0	0	1	-360	360;
	6	7	0.0119	0.1008	0.209	150	150	150	0	0	1	-360	360;
	7	8	0.0085	0.072	0.149	250	250	250	0	0	1	-360	360;
	8	2	0	0.0625	0	250	250	250	0	0	1	-360	360;
	8	9	0.032	0.161	0.306	250	250	250	0	0	1	-360	360;
	9	4	0.01	0.085	0.176	250	250	250	0	0	1	-360	360;
];

%%-----  OPF Data  -----%%
%% generator cost data
mpc.gencost = [
	2	1500	0	3	0.11	5	150;
	2	2000	0	3	0.085	1.2	600;
	2	3000	0	3	0.1225	1	335;
];

mpc.bus_name = {
	'Bus 1 % HV';
	'Bus 2';
};
"""


def test_a_file_in_matpowers_layout_is_read(tmp_path):
    path = tmp_path / "case9.m"
    path.write_text(CASE9_AS_MATPOWER_WRITES_IT)
    case = grid.read_matpower(path)
    assert case.gen.shape == (3, 10) and case.branch_lines[0] == 37
    _assert_agrees(case, pypower.case9())


def test_isolated_buses_are_left_out_with_their_branches(tmp_path):
    """A type-4 bus hung on case9 by a branch: the solution is case9's (MATPOWER ext2int)."""
    text = CASE9_AS_MATPOWER_WRITES_IT.replace(
        "\t9\t1\t125\t50\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;\n",
        "\t9\t1\t125\t50\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;\n"
        "\t10\t4\t10\t0\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;\n").replace(
        "\t9\t4\t0.01\t0.085\t0.176\t250\t250\t250\t0\t0\t1\t-360\t360;\n",
        "\t9\t4\t0.01\t0.085\t0.176\t250\t250\t250\t0\t0\t1\t-360\t360;\n"
        "\t9\t10\t0.01\t0.085\t0.176\t250\t250\t250\t0\t0\t1\t-360\t360;\n")
    path = tmp_path / "case9i.m"
    path.write_text(text)
    network, _ = _assert_agrees(grid.read_matpower(path), pypower.case9())
    assert network.buses.tolist() == list(range(9))


def test_q_limits_as_pypower_with_the_limited_buses_pq(tmp_path):
    """case14 with the Q_max of the generators at buses 6 and 8 lowered below what they
    produce (12.7 and 17.6 MVAr): those buses are switched to PQ at their limit, and PYPOWER
    with them declared PQ at the same Q gives the same voltages."""
    ppc = pypower.case14()
    ppc["gen"][3, 3], ppc["gen"][4, 3] = 10.0, 15.0
    path = grid.write_matpower(tmp_path / "c.m", "c", 100, ppc["bus"], ppc["gen"],
                               ppc["branch"])
    case = grid.read_matpower(path)
    network, flow = grid.matpower_load_flow(case, q_limits=True, tolerance=1e-12)
    assert flow.limited == (5, 7)
    reference = pypower.case14()
    for bus in flow.limited:
        reference["bus"][bus, 1] = 1
        g = np.flatnonzero(reference["gen"][:, 0] == bus + 1)[0]
        reference["gen"][g, 2] = flow.generation[bus].imag * 100
    magnitude, angle = _pypower_solution(reference)
    assert np.max(np.abs(np.abs(flow.voltage) - magnitude)) < 1e-8
    assert np.max(np.abs(np.angle(flow.voltage) - angle)) < 1e-8
    assert flow.generation[[5, 7]].imag == pytest.approx([0.10, 0.15], abs=1e-12)


def _mutated(tmp_path, old, new):
    assert old in CASE9_AS_MATPOWER_WRITES_IT
    path = tmp_path / "bad.m"
    path.write_text(CASE9_AS_MATPOWER_WRITES_IT.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, message", [
    ("mpc.version = '2';", "mpc.version = '1';", r"bad.m:6: .*version '1' is not supported"),
    ("mpc.baseMVA = 100;", "mpc.baseMVA = 0;", r"bad.m:10: mpc.baseMVA must be positive"),
    ("mpc.baseMVA = 100;", "", r"bad.m: mpc.baseMVA is missing"),
    ("\t2\t2\t0\t0\t0\t0\t1\t1\t0\t345\t1\t1.1\t0.9;", "\t2\t2\t0\t0\t0\t0\t1\t1\t0\t345\t1;",
     r"bad.m:16: mpc.bus row has 11 columns"),
    ("\t5\t1\t90\t30", "\t5\t1\t9x0\t30", r"bad.m:19: '9x0' is not a number"),
    ("\t8\t9\t0.032", "\t8\t99\t0.032", r"bad.m:44: bus 99 is not in mpc.bus"),
    ("\t6\t1\t0\t0", "\t5\t1\t0\t0", r"bad.m:20: bus 5 is listed twice \(first on line 19\)"),
    ("\t4\t1\t0\t0", "\t4\t7\t0\t0", r"bad.m:18: bus type 7 is not"),
    ("mpc.gencost = [", "mpc.dcline = [", r"bad.m:50: mpc.dcline is not supported"),
    ("%% bus data", "x = 3;", r"bad.m:12: not a MATPOWER case statement"),
    ("mpc.branch = [", "mpc.branch = {", r"bad.m:36: mpc.branch must be a matrix"),
    ("\t1\t3\t0", "\t1\t1\t0", r"bad.m: 0 reference buses"),
])
def test_bad_files_are_one_line_errors_with_file_and_line(tmp_path, old, new, message):
    with pytest.raises(ModelError, match=message) as error:
        grid.read_matpower(_mutated(tmp_path, old, new))
    assert "\n" not in str(error.value)


def test_an_unclosed_matrix_names_where_it_opened(tmp_path):
    path = tmp_path / "bad.m"
    path.write_text(CASE9_AS_MATPOWER_WRITES_IT.split("%% generator data")[0].replace("];", ""))
    with pytest.raises(ModelError, match=r"bad.m:14: mpc.bus opens \[ and the file ends"):
        grid.read_matpower(path)
