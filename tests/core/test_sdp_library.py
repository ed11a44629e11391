"""The seeded SDPLIB-like set (tcscframe.testing.sdp_library): each reference from its second
method agrees with Clarabel on the problem as read back from its SDPA file; problems without
a reference: ipm's answer against Clarabel's on the dual formulation or, where that is not
optimal (SDPLIB-like control problems), ipm's point feasible by eigenvalues and at least as
good as Clarabel's."""

import numpy as np
import pytest

from tcscframe.testing.sdp_library import (generated_library, graph_partition_sdpa,
                                         multi_load_truss_sdpa, sdplib_sized_library,
                                         theta_cycle_sdpa, truss_sdpa)
from support.solve import solve_with_backend
from tcscframe.testing.sdpa import (read_sdpa, sdpa_dual_to_cvxpy, sdpa_to_cvxpy,
                                    write_sdpa)

LIBRARY = generated_library()


@pytest.mark.filterwarnings("ignore:Solution may be inaccurate")  # Clarabel, said above
@pytest.mark.parametrize("item", LIBRARY, ids=[item.name for item in LIBRARY])
def test_generated_problem_matches_its_reference(tmp_path, item):
    data = read_sdpa(write_sdpa(item.problem, tmp_path / f"{item.name}.dat-s"))
    ours, x = sdpa_to_cvxpy(data)
    assert solve_with_backend(ours, "ipm").status.value == "optimal"
    primal, _x = sdpa_to_cvxpy(data)
    assert solve_with_backend(primal, "clarabel").status.value == "optimal"
    reference = item.reference
    if reference is not None:
        assert abs(primal.value - reference) <= 1e-6 * max(1.0, abs(reference))
    else:
        dual, _Y = sdpa_dual_to_cvxpy(data)
        if solve_with_backend(dual, "clarabel").status.value == "optimal":
            reference = dual.value
    if reference is not None:
        assert abs(ours.value - reference) <= 1e-5 * max(1.0, abs(reference))
    else:
        assert data.min_eigenvalue(x.value) >= -1e-6 * max(1.0, np.abs(data.value).max())
        assert ours.value <= primal.value + 1e-5 * max(1.0, abs(primal.value))


def test_theta_cycle_rejects_an_even_cycle():
    with pytest.raises(ValueError, match="odd"):
        theta_cycle_sdpa(6)


#: SDPLIB 1.2's ``m`` and largest block of some of its problems (Borchers 1999, its table):
#: the stand-ins are posed at these sizes (largest PSD block; diagonal blocks aside).
SDPLIB_M = {"control1": (21, 10), "control2": (66, 20), "control11": (1596, 110),
            "mcp124-1": (124, 124), "mcp500-4": (500, 500), "gpp124-1": (125, 124),
            "gpp500-4": (501, 500), "theta1": (104, 50), "truss8": (496, 19)}


@pytest.mark.parametrize("name", ["control1", "control2", "mcp124-1", "gpp124-1", "truss8"])
def test_sdplib_sized_stand_ins_have_sdplib_sizes(name):
    (item,) = sdplib_sized_library([name])
    m, block = SDPLIB_M[name]
    assert item.problem.m == m and max(item.problem.block_sizes) == block  # PSD blocks


def test_sdplib_sized_theta_is_near_theta1():
    """theta1 has 103 edges on 50 vertices; the stand-in's random graph at density 0.1 is
    within a few edges (m = edges + 1)."""
    (item,) = sdplib_sized_library(["theta1"])
    assert abs(item.problem.m - SDPLIB_M["theta1"][0]) <= 15


def test_multi_load_truss_with_one_load_is_the_single_load_problem():
    """One load: the multi-load form is the single-load one (whose optimum the force LP
    gives), so ipm's optimum matches that second method."""
    single = truss_sdpa(3, 4, 9)
    multi = multi_load_truss_sdpa(3, 4, 9, 1)
    problem, _x = sdpa_to_cvxpy(multi.problem)
    assert solve_with_backend(problem, "ipm").status.value == "optimal"
    assert abs(problem.value - single.reference) <= 1e-6 * abs(single.reference)


def test_graph_partition_matches_clarabel_on_its_dual():
    item = graph_partition_sdpa(2, 16, 0.3)
    ours, _x = sdpa_to_cvxpy(item.problem)
    dual, _Y = sdpa_dual_to_cvxpy(item.problem)
    assert solve_with_backend(ours, "ipm").status.value == "optimal"
    assert solve_with_backend(dual, "clarabel").status.value == "optimal"
    assert abs(ours.value - dual.value) <= 1e-5 * abs(dual.value)
