"""The PSS/E RAW reader: PYPOWER's cases written as RAW v33 (by the small writer below, which
shares no code with the reader) solve as PYPOWER solves them, transformers in every supported
winding and impedance code; unsupported data is a one-line ``FILE:LINE`` error."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe import grid
from tcscframe.errors import ModelError

pypower = pytest.importorskip("pypower.api")

KV = 138.0


def _raw(ppc, encoding="pu", shunt_as="bus"):
    """RAW v33 text of a PYPOWER case: every bus at 138 kV, loads as PL/QL, bus shunts as
    fixed shunts, branches with a tap or a shift as two-winding transformers written with
    ``encoding`` ("pu": CW=1, CZ=1, t2=1; "scaled": CW=1 with t2 = 1.05; "kv": CW=2, CZ=2 on a
    50 MVA winding base)."""
    base = float(ppc["baseMVA"])
    out = [f"0, {base}, 33, 0, 1, 60.00 / test case", "title one", "title two"]
    for b in ppc["bus"].tolist():
        out.append(f"{int(b[0])}, 'B{int(b[0])}', {KV}, {int(b[1])}, 1, 1, 1, {b[7]!r}, "
                   f"{b[8]!r}, 1.1, 0.9, 1.1, 0.9")
    out.append("0 / END OF BUS DATA, BEGIN LOAD DATA")
    for b in ppc["bus"].tolist():
        if b[2] or b[3]:
            out.append(f"{int(b[0])}, '1', 1, 1, 1, {b[2]!r}, {b[3]!r}, 0, 0, 0, 0, 1, 1, 0")
    out.append("0 / END OF LOAD DATA, BEGIN FIXED SHUNT DATA")
    for b in ppc["bus"].tolist():
        if b[4] or b[5]:
            out.append(f"{int(b[0])}, '1', 1, {b[4]!r}, {b[5]!r}")
    out.append("0 / END OF FIXED SHUNT DATA, BEGIN GENERATOR DATA")
    for g in ppc["gen"].tolist():
        out.append(f"{int(g[0])}, '1', {g[1]!r}, {g[2]!r}, {g[3]!r}, {g[4]!r}, {g[5]!r}, 0, "
                   f"{g[6]!r}, 0, 1, 0, 0, 1, {int(g[7])}, 100, {g[8]!r}, {g[9]!r}, 1, 1")
    out.append("0 / END OF GENERATOR DATA, BEGIN BRANCH DATA")
    transformers = []
    for r in ppc["branch"].tolist():
        if r[8] or r[9]:
            transformers.append(r)
            continue
        out.append(f"{int(r[0])}, {int(r[1])}, '1', {r[2]!r}, {r[3]!r}, {r[4]!r}, 0, 0, 0, "
                   f"0, 0, 0, 0, {int(r[10])}, 1, 0, 1, 1")
    out.append("0 / END OF BRANCH DATA, BEGIN TRANSFORMER DATA")
    for r in transformers:
        tap = r[8] or 1.0
        if encoding == "kv":
            out += [f"{int(r[0])}, {int(r[1])}, 0, '1', 2, 2, 1, 0, 0, 2, 'T', {int(r[10])}, 1, 1",
                    f"{r[2] * 50 / base!r}, {r[3] * 50 / base!r}, 50",
                    f"{tap * KV!r}, 0, {r[9]!r}, 0, 0, 0, 0, 0, 1.1, 0.9, 1.1, 0.9, 33, 0, 0, 0",
                    f"{KV!r}, 0"]
        else:
            t2 = 1.05 if encoding == "scaled" else 1.0
            out += [f"{int(r[0])}, {int(r[1])}, 0, '1', 1, 1, 1, 0, 0, 2, 'T', {int(r[10])}, 1, 1",
                    f"{r[2] / t2 ** 2!r}, {r[3] / t2 ** 2!r}, {base}",
                    f"{tap * t2!r}, 0, {r[9]!r}, 0, 0, 0, 0, 0, 1.1, 0.9, 1.1, 0.9, 33, 0, 0, 0",
                    f"{t2!r}, 0"]
    out += ["0 / END OF TRANSFORMER DATA, BEGIN AREA DATA", "1, 0, 0, 10, 'AREA1'",
            "0 / END OF AREA DATA", "0", "0", "0", "0", "0", "0", "0", "0", "0", "0", "0", "0",
            "Q"]
    return "\n".join(out) + "\n"


@pytest.mark.parametrize("name, encoding", [("case9", "pu"), ("case14", "pu"),
                                            ("case14", "scaled"), ("case14", "kv"),
                                            ("case30", "pu"), ("case118", "kv")])
def test_raw_cases_solve_as_pypower(tmp_path, name, encoding):
    ppc = getattr(pypower, name)()
    if name == "case14":
        ppc["branch"][10, 9] = -3.0            # a phase shift too (on the 6-11 line)
    path = tmp_path / f"{name}.raw"
    path.write_text(_raw(ppc, encoding))
    network, flow = grid.matpower_load_flow(grid.read_psse_raw(path), tolerance=1e-12)
    result, ok = pypower.runpf(ppc, pypower.ppoption(VERBOSE=0, OUT_ALL=0, PF_TOL=1e-12))
    assert ok
    assert np.max(np.abs(np.abs(flow.voltage) - result["bus"][network.buses, 7])) < 1e-8
    assert np.max(np.abs(np.angle(flow.voltage)
                         - np.deg2rad(result["bus"][network.buses, 8]))) < 1e-8


def _bad(tmp_path, old, new):
    text = _raw(pypower.case9())
    assert old in text
    path = tmp_path / "bad.raw"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old, new, message", [
    ("0, 100.0, 33,", "0, 100.0, 34,", r"bad.raw:1: RAW version 34 is not supported"),
    ("0, 100.0, 33,", "1, 100.0, 33,", r"bad.raw:1: IC = 1"),
    ("1, '1', 0, 0, 300, -300, 1, 0,", "1, '1', 0, 0, 300, -300, 1, 4,",
     r"bad.raw:\d+: the swing bus generator at bus 1 regulates bus 4; a swing bus holds"),
    ("2, '1', 163, 0, 300, -300, 1, 0,", "2, '1', 163, 0, 300, -300, 1, 3,",
     r"bad.raw:\d+: generator at bus 2 regulates bus 3, which is not a PQ bus"),
    ("2, '1', 163, 0, 300, -300, 1, 0,", "2, '1', 163, 0, 300, -300, 1, 77,",
     r"bad.raw:\d+: bus 77 is not in the bus data"),
    ("4, 5, '1', 0.017", "4, 55, '1', 0.017", r"bad.raw:\d+: bus 55 is not in the bus data"),
    ("4, 5, '1', 0.017", "4, 5, '1', 0.0x17", r"bad.raw:\d+: field 4 '0.0x17' is not a number"),
    ("0 / END OF AREA DATA\n0\n", "0 / END OF AREA DATA\n1, 2, 1, 100, 1, 1\n",
     r"bad.raw:\d+: two-terminal DC line data is not supported"),
])
def test_unsupported_or_bad_data_is_a_one_line_error(tmp_path, old, new, message):
    with pytest.raises(ModelError, match=message) as error:
        grid.read_psse_raw(_bad(tmp_path, old, new))
    assert "\n" not in str(error.value)


#: Bus 5's 90 + j30 load of case9 split into its PSS/E parts (MW, Mvar at 1 pu): PL, QL; IP, IQ
#: (IQ > 0 inductive); YP, YQ (YQ < 0 inductive).
PARTS = (40.0, 10.0, 30.0, 15.0, 20.0, -5.0)


def _zip_case9(tmp_path):
    pl, ql, ip, iq, yp, yq = PARTS
    return _bad(tmp_path, "5, '1', 1, 1, 1, 90.0, 30.0, 0, 0, 0, 0",
                f"5, '1', 1, 1, 1, {pl}, {ql}, {ip}, {iq}, {yp}, {yq}")


def test_constant_current_and_admittance_loads_by_hand(tmp_path):
    """PSS/E's load record draws PL + jQL + (IP + jIQ)|V| + (YP - jYQ)|V|^2 (MW, Mvar): at
    the solved voltages bus 5's injection V conj(Y V) must be minus that, computed by hand
    from the solved |V5|; and the same network with bus 5's load written as constant power
    at that value (PYPOWER's constant-power load flow) has the same voltages."""
    network, flow = grid.matpower_load_flow(grid.read_psse_raw(_zip_case9(tmp_path)),
                                            tolerance=1e-12)
    pl, ql, ip, iq, yp, yq = PARTS
    k = list(network.names).index("bus5")
    v = abs(flow.voltage[k])
    assert v < 0.99                                  # away from 1 pu: the parts matter
    drawn = (pl + 1j * ql) + (ip + 1j * iq) * v + (yp - 1j * yq) * v ** 2
    assert flow.injection[k] * 100.0 == pytest.approx(-drawn, abs=1e-8)
    ppc = pypower.case9()
    ppc["bus"][4, 2:4] = drawn.real, drawn.imag
    result, ok = pypower.runpf(ppc, pypower.ppoption(VERBOSE=0, OUT_ALL=0, PF_TOL=1e-12))
    assert ok
    assert np.max(np.abs(np.abs(flow.voltage) - result["bus"][network.buses, 7])) < 1e-8
    assert np.max(np.abs(np.angle(flow.voltage)
                         - np.deg2rad(result["bus"][network.buses, 8]))) < 1e-8


def test_load_parts_solve_alike_on_sparse_and_dense_networks(tmp_path):
    network = grid.matpower_network(grid.read_psse_raw(_zip_case9(tmp_path)))
    solutions = [grid.solve_load_flow(
        network.admittance_matrix(dense=dense), network.bus_type, network.generation,
        network.load, (network.magnitude, network.angle), load_current=network.load_current,
        load_admittance=network.load_admittance, tolerance=1e-12) for dense in (False, True)]
    assert solutions[0].voltage == pytest.approx(solutions[1].voltage, abs=1e-12)
    assert solutions[0].iterations <= 6       # Newton's quadratic convergence kept


def test_remote_voltage_regulation_holds_the_regulated_bus(tmp_path):
    """case14's condenser at bus 8 holding bus 7 at 1.065 pu (IREG = 7, VS = 1.065) instead of
    its own bus: |V7| is the setpoint, and PYPOWER with bus 8 a PQ bus producing the Q solved
    for it has the same voltages (a second load flow that knows no remote regulation)."""
    text = _raw(pypower.case14())
    old = "8, '1', 0.0, 17.4, 24.0, -6.0, 1.09, 0,"
    assert old in text
    path = tmp_path / "remote.raw"
    path.write_text(text.replace(old, "8, '1', 0.0, 17.4, 24.0, -6.0, 1.065, 7,"))
    network, flow = grid.matpower_load_flow(grid.read_psse_raw(path), tolerance=1e-12)
    names = list(network.names)
    v7, v8 = (abs(flow.voltage[names.index(b)]) for b in ("bus7", "bus8"))
    assert v7 == pytest.approx(1.065, abs=1e-12) and abs(v8 - 1.09) > 1e-3
    q8 = flow.generation[names.index("bus8")].imag * 100.0
    ppc = pypower.case14()
    ppc["bus"][7, 1] = 1                                      # bus 8 PQ
    ppc["gen"][4, 2] = q8
    result, ok = pypower.runpf(ppc, pypower.ppoption(VERBOSE=0, OUT_ALL=0, PF_TOL=1e-12,
                                                     ENFORCE_Q_LIMS=0))
    assert ok
    assert np.max(np.abs(np.abs(flow.voltage) - result["bus"][network.buses, 7])) < 1e-8
    assert np.max(np.abs(np.angle(flow.voltage)
                         - np.deg2rad(result["bus"][network.buses, 8]))) < 1e-8
    dense = grid.solve_load_flow(network.admittance_matrix(dense=True), network.bus_type,
                                 network.generation, network.load,
                                 (network.magnitude, network.angle),
                                 regulated=network.regulated, tolerance=1e-12)
    assert dense.voltage == pytest.approx(flow.voltage, abs=1e-12)


def test_remote_regulation_ends_at_a_q_limit(tmp_path):
    """A regulator that would need more than its Q range stops at the limit (PV to PQ) and the
    remote bus is free again: bus 8's condenser (Q at most 24 Mvar) cannot hold bus 7 at
    1.1 pu; at the solution bus 8 produces 24 Mvar and |V7| < 1.1."""
    text = _raw(pypower.case14())
    path = tmp_path / "remote.raw"
    path.write_text(text.replace("8, '1', 0.0, 17.4, 24.0, -6.0, 1.09, 0,",
                                 "8, '1', 0.0, 17.4, 24.0, -6.0, 1.1, 7,"))
    network, flow = grid.matpower_load_flow(grid.read_psse_raw(path), q_limits=True,
                                            tolerance=1e-12)
    k7, k8 = (list(network.names).index(b) for b in ("bus7", "bus8"))
    assert flow.generation[k8].imag * 100 == pytest.approx(24.0, abs=1e-8)
    assert abs(flow.voltage[k7]) < 1.1 - 1e-3 and k8 in flow.limited


THREE_WINDING = """4, 8, 9, '1', 1, {cz}, 1, 0, 0, 2, 'T3W', {stat}, 1, 1
0.0, {z12!r}, {sbase}, 0.0, {z23!r}, {sbase}, 0.0, {z31!r}, {sbase}, 1.0, 0.0
0.978, 0, 0.0, 0, 0, 0, 0, 0, 1.1, 0.9, 1.1, 0.9, 33, 0, 0, 0, 0
1.0, 0, 0.0, 0, 0, 0, 0, 0, 1.1, 0.9, 1.1, 0.9, 33, 0, 0, 0, 0
1.0, 0, 0.0, 0, 0, 0, 0, 0, 1.1, 0.9, 1.1, 0.9, 33, 0, 0, 0, 0
"""


def _case14_three_winding(tmp_path, cz=1, stat=1):
    """IEEE 14-bus with its star point, bus 7, and the branches 4-7 (tap 0.978 at bus 4),
    7-8 and 7-9 written as one three-winding transformer 4-8-9: the measured impedances
    Z12 = Z1 + Z2 and cyclically (CZ 2: on a 50 MVA winding base)."""
    ppc = pypower.case14()
    keep = [k for k, r in enumerate(ppc["branch"]) if 7 not in (r[0], r[1])]
    z1, z2, z3 = 0.20912, 0.17615, 0.11001            # 4-7, 7-8, 7-9 (reactances, pu)
    ppc["branch"] = ppc["branch"][keep]
    ppc["bus"] = ppc["bus"][ppc["bus"][:, 0] != 7]
    scale, sbase = (0.5, 50.0) if cz == 2 else (1.0, 100.0)
    record = THREE_WINDING.format(cz=cz, stat=stat, sbase=sbase, z12=(z1 + z2) * scale,
                                  z23=(z2 + z3) * scale, z31=(z3 + z1) * scale)
    text = _raw(ppc).replace("0 / END OF TRANSFORMER DATA", record + "0 / END OF TRANSFORMER "
                                                                     "DATA")
    path = tmp_path / "three.raw"
    path.write_text(text)
    return path


@pytest.mark.parametrize("cz", [1, 2])
def test_a_three_winding_transformer_is_its_star_equivalent(tmp_path, cz):
    """Read as its star equivalent (a new star bus, bus15, and Z1 = (Z12 + Z31 - Z23)/2 ...),
    the transformer gives PYPOWER's case14, whose data hold that star explicitly as bus 7:
    every voltage within 1e-8, the star bus's equal to bus 7's."""
    network, flow = grid.matpower_load_flow(grid.read_psse_raw(_case14_three_winding(
        tmp_path, cz)), tolerance=1e-12)
    result, ok = pypower.runpf(pypower.case14(), pypower.ppoption(VERBOSE=0, OUT_ALL=0,
                                                                   PF_TOL=1e-12))
    assert ok
    names = list(network.names)
    assert names[-1] == "bus15" and len(network.branches) == 20 - 3 + 3
    expected = {f"bus{int(b[0])}": b[7] * np.exp(1j * np.deg2rad(b[8]))
                for b in result["bus"]}
    expected["bus15"] = expected.pop("bus7")
    ours = np.array([flow.voltage[names.index(n)] for n in expected])
    assert np.max(np.abs(ours - np.array(list(expected.values())))) < 1e-8


def test_a_transformer_with_one_winding_out_is_refused_with_its_line(tmp_path):
    path = _case14_three_winding(tmp_path, stat=2)
    line = path.read_text().splitlines().index(
        next(t for t in path.read_text().splitlines() if t.startswith("4, 8, 9,"))) + 1
    with pytest.raises(ModelError, match=rf"three.raw:{line}: transformer status STAT = 2"):
        grid.read_psse_raw(path)


def test_load_parts_stay_with_their_buses_beside_a_three_winding_transformer(tmp_path):
    """The star bus of a three-winding transformer is appended after the file's buses: the
    constant-current and -admittance parts of bus 5's load still belong to bus 5 (one row of
    ``load_parts`` per bus row, the star bus's zero), and the load flow draws them there:
    bus 5's injection is minus PL + jQL + (IP + jIQ)|V| + (YP - jYQ)|V|^2 at its solved |V|."""
    path = _case14_three_winding(tmp_path)
    text = path.read_text()
    old = "5, '1', 1, 1, 1, 7.6, 1.6, 0, 0, 0, 0,"
    assert old in text
    pl, ql, ip, iq, yp, yq = 3.6, 0.6, 2.0, 0.5, 2.0, -0.5      # 7.6 + j1.6 at 1 pu
    path.write_text(text.replace(old, f"5, '1', 1, 1, 1, {pl}, {ql}, {ip}, {iq}, {yp}, {yq},"))
    case = grid.read_psse_raw(path)
    assert case.load_parts.shape == (case.bus.shape[0], 4)
    assert not np.any(case.load_parts[-1])                      # the star bus draws nothing
    network, flow = grid.matpower_load_flow(case, tolerance=1e-12)
    k = list(network.names).index("bus5")
    v = abs(flow.voltage[k])
    drawn = (pl + 1j * ql) + (ip + 1j * iq) * v + (yp - 1j * yq) * v ** 2
    assert flow.injection[k] * 100.0 == pytest.approx(-drawn, abs=1e-8)
