"""The network library (tcscframe.grid): branch admittances and Y-bus against PYPOWER's
``makeYbus`` (an independent implementation), series devices, islands, and the load flow's
options checked by properties that must hold."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe import grid
from tcscframe.errors import ModelError

pypower = pytest.importorskip("pypower.api")


def _case9_branches(ppc):
    """PYPOWER's case9 as a BranchTable (buses 1..9 are rows 0..8)."""
    b = ppc["branch"]
    return grid.branch_table(b[:, 0].astype(int) - 1, b[:, 1].astype(int) - 1, b[:, 2], b[:, 3],
                             b[:, 4], b[:, 8], np.deg2rad(b[:, 9]), b[:, 10] > 0)


@pytest.fixture
def case9_with_transformers():
    """case9 with an off-nominal tap, a phase shifter and a branch out: every term of the
    branch model is exercised."""
    ppc = pypower.case9()
    ppc["branch"][0, 8] = 0.975            # tap on 1-4
    ppc["branch"][3, 8], ppc["branch"][3, 9] = 1.02, -7.5    # tap and shift on 3-6
    ppc["branch"][5, 9] = 4.0                # a pure phase shifter on a line
    ppc["bus"][4, 4], ppc["bus"][6, 5] = 3.0, 25.0           # shunts G at 5, B at 7
    return ppc


@pytest.mark.parametrize("by_branch", [False, True])
def test_admittance_matrix_agrees_with_pypower_makeybus(case9_with_transformers, by_branch):
    from pypower.makeYbus import makeYbus

    ppc = case9_with_transformers
    bus, branch = ppc["bus"].copy(), ppc["branch"].copy()
    bus[:, 0] -= 1                           # makeYbus takes PYPOWER's internal 0-based numbers
    branch[:, :2] -= 1
    expected, _, _ = makeYbus(ppc["baseMVA"], bus, branch)
    shunt = (ppc["bus"][:, 4] + 1j * ppc["bus"][:, 5]) / ppc["baseMVA"]
    ours = grid.admittance_matrix(9, _case9_branches(ppc), shunt, by_branch=by_branch)
    assert np.max(np.abs(ours.toarray() - expected.toarray())) < 1e-12


def test_a_branch_out_of_service_contributes_nothing(case9_with_transformers):
    ppc = case9_with_transformers
    branches = _case9_branches(ppc)
    out = branches.in_service.copy()
    out[2] = False
    y_all = grid.admittance_matrix(9, branches).toarray()
    y_out = grid.admittance_matrix(9, branches.with_service(out)).toarray()
    single = grid.admittance_matrix(9, branches.with_service(np.arange(9) == 2)).toarray()
    assert np.allclose(y_all - y_out, single, atol=1e-12)


def test_dense_and_sparse_matrices_are_the_same_numbers(case9_with_transformers):
    branches = _case9_branches(case9_with_transformers)
    for by_branch in (False, True):
        assert np.array_equal(
            grid.admittance_matrix(9, branches, dense=True, by_branch=by_branch),
            grid.admittance_matrix(9, branches, by_branch=by_branch).toarray())


def test_series_device_is_the_branch_with_its_reactance_reduced(case9_with_transformers):
    """A TCSC of reactance X on branch k gives the Y-bus of the same network with branch k's
    series reactance x - X (the charging stays)."""
    branches = _case9_branches(case9_with_transformers)
    k, x_device = 6, 0.03
    network = grid.build_network(9, branches, device_branches=[("TCSC", k)])
    reduced = branches.reactance.copy()
    reduced[k] -= x_device
    expected = grid.admittance_matrix(9, grid.branch_table(
        branches.from_bus, branches.to_bus, branches.resistance, reduced, branches.charging,
        branches.tap, branches.shift, branches.in_service))
    assert np.max(np.abs(network.admittance_matrix([x_device]) - expected)) < 1e-12


def test_a_series_device_that_cancels_its_line_is_refused():
    branches = grid.branch_table([0], [1], [0.0], [0.1])
    network = grid.build_network(2, branches, device_branches=[("TCSC 1-2", 0)])
    with pytest.raises(ModelError, match="TCSC 1-2 reactance 0.1 cancels"):
        network.admittance_matrix([0.1])


def test_zero_impedance_branch_is_named():
    branches = grid.branch_table([0, 1], [1, 2], [0.01, 0.0], [0.1, 0.0], labels=["a", "b2-3"])
    with pytest.raises(ModelError, match="^b2-3 has zero impedance"):
        grid.admittance_matrix(3, branches)


# -- islands -----------------------------------------------------------------------------
def _chain(n, out=()):
    service = np.ones(n - 1, bool)
    service[list(out)] = False
    return grid.admittance_matrix(n, grid.branch_table(np.arange(n - 1), np.arange(1, n),
                                                       np.full(n - 1, 0.01),
                                                       np.full(n - 1, 0.1),
                                                       in_service=service))


def test_islands_are_the_connected_parts():
    parts = grid.islands(_chain(6, out=[1, 4]))
    assert [p.tolist() for p in parts] == [[2, 3, 4], [0, 1], [5]]


def test_a_split_network_is_named_before_the_load_flow():
    ybus = _chain(4, out=[2])
    types = [grid.BusType.SLACK, grid.BusType.PQ, grid.BusType.PQ, grid.BusType.PQ]
    with pytest.raises(ModelError) as error:
        grid.solve_load_flow(ybus, types, np.zeros(4), np.full(4, 0.1), np.ones(4, complex),
                             bus_names=["N1", "N2", "N3", "N4"])
    message = str(error.value)
    assert "splits into 2 islands" in message and "\n" not in message
    assert "3 buses N1, N2, N3 (slack N1)" in message and "N4 alone (no slack bus)" in message


# -- load flow options -------------------------------------------------------------------
def _case9_problem(ppc):
    base = ppc["baseMVA"]
    bus, gen = ppc["bus"], ppc["gen"]
    ybus = grid.admittance_matrix(9, _case9_branches(ppc),
                                  (bus[:, 4] + 1j * bus[:, 5]) / base)
    generation = np.zeros(9, complex)
    at = gen[:, 0].astype(int) - 1
    generation[at] = (gen[:, 1] + 1j * gen[:, 2]) / base
    magnitude = bus[:, 7].copy()
    magnitude[at] = gen[:, 5]
    load = (bus[:, 2] + 1j * bus[:, 3]) / base
    return ybus, bus[:, 1].astype(int), generation, load, (magnitude, np.zeros(9))


def test_load_flow_with_transformers_agrees_with_pypower(case9_with_transformers):
    ppc = case9_with_transformers
    result, ok = pypower.runpf(ppc, pypower.ppoption(VERBOSE=0, OUT_ALL=0, PF_TOL=1e-12))
    assert ok
    flow = grid.solve_load_flow(*_case9_problem(ppc), tolerance=1e-12)
    assert np.max(np.abs(np.abs(flow.voltage) - result["bus"][:, 7])) < 1e-8
    assert np.max(np.abs(np.angle(flow.voltage) - np.deg2rad(result["bus"][:, 8]))) < 1e-8


def test_dense_and_sparse_load_flows_agree(case9_with_transformers):
    ybus, *rest = _case9_problem(case9_with_transformers)
    sparse = grid.solve_load_flow(ybus, *rest)
    dense = grid.solve_load_flow(ybus.toarray(), *rest)
    assert np.max(np.abs(sparse.voltage - dense.voltage)) < 1e-12


def test_distributed_slack_shares_the_imbalance():
    """Generators 2 and 3 share the pickup 1:3, the slack's P stays scheduled, the network's
    balance holds, and with every share on the slack bus the result is the plain load flow."""
    ppc = pypower.case9()
    ybus, types, generation, load, start = _case9_problem(ppc)
    generation[0] = 0.70                    # the slack's schedule: an imbalance to pick up
    share = np.zeros(9)
    share[[1, 2]] = 0.25, 0.75
    flow = grid.solve_load_flow(ybus, types, generation, load, start, participation=share)
    assert flow.generation[0].real == pytest.approx(0.70, abs=1e-10)
    assert np.allclose(flow.generation.real[[1, 2]], generation.real[[1, 2]]
                       + share[[1, 2]] * flow.pickup, atol=1e-12)
    losses = np.sum(flow.injection.real)
    assert np.sum(flow.generation.real) == pytest.approx(np.sum(load.real) + losses, abs=1e-9)
    on_slack = grid.solve_load_flow(ybus, types, generation, load, start,
                                    participation=np.eye(9)[0])
    plain = grid.solve_load_flow(ybus, types, generation, load, start)
    assert np.max(np.abs(on_slack.voltage - plain.voltage)) < 1e-10
    assert on_slack.generation[0].real == pytest.approx(plain.generation[0].real, abs=1e-10)


def test_q_limits_switch_pv_buses_to_pq_as_a_load_flow_with_those_buses_pq():
    """A PV bus over its limit ends at the limit with a free voltage: the same solution as
    PYPOWER's load flow with that bus declared PQ at the limit (an independent solve)."""
    ppc = pypower.case9()
    ybus, types, generation, load, start = _case9_problem(ppc)
    q_max = np.full(9, np.inf)
    q_max[2] = 0.05                          # generator 3 produces about -0.11 ... raise load Q
    load = load.copy()
    load[8] += 0.6j                          # near bus 3's generator: it must supply more Q
    flow = grid.solve_load_flow(ybus, types, generation, load, start, q_max=q_max,
                                q_min=np.full(9, -np.inf), tolerance=1e-12)
    assert flow.limited == (2,) and flow.bus_type[2] == grid.BusType.PQ
    assert flow.generation[2].imag == pytest.approx(0.05, abs=1e-12)
    reference = pypower.case9()
    reference["bus"][8, 3] += 60.0
    reference["bus"][2, 1] = 1
    reference["gen"][2, 2] = 5.0
    result, ok = pypower.runpf(reference, pypower.ppoption(VERBOSE=0, OUT_ALL=0, PF_TOL=1e-12))
    assert ok
    assert np.max(np.abs(flow.voltage - result["bus"][:, 7]
                         * np.exp(1j * np.deg2rad(result["bus"][:, 8])))) < 1e-8


def test_load_flow_errors_are_one_line():
    ppc = pypower.case9()
    ybus, types, generation, load, start = _case9_problem(ppc)
    with pytest.raises(ModelError, match="diverged: no convergence after iteration"):
        grid.solve_load_flow(ybus, types, generation, 40 * load, start)
    with pytest.raises(ModelError, match="no slack bus"):
        grid.solve_load_flow(ybus, np.where(types == 3, 2, types), generation, load, start)
    with pytest.raises(ModelError, match="sum to 1"):
        grid.solve_load_flow(ybus, types, generation, load, start,
                             participation=np.full(9, 0.5))
    with pytest.raises(ModelError, match="bus type 7"):
        grid.solve_load_flow(ybus, np.where(types == 1, 7, types), generation, load, start)
