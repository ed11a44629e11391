"""The seeded SDPLIB-like set (tcscframe.testing.sdp_library): each reference from its second
method agrees with Clarabel on the problem as read back from its SDPA file; problems without
a reference have equal primal and dual optima; ipm's answers agree."""

import pytest

from tcscframe.testing.sdp_library import generated_library, theta_cycle_sdpa
from tcscframe.testing.sdpa import (read_sdpa, sdpa_dual_to_cvxpy, sdpa_to_cvxpy,
                                    solve_with_backend, write_sdpa)

LIBRARY = generated_library()


@pytest.mark.parametrize("item", LIBRARY, ids=[item.name for item in LIBRARY])
def test_generated_problem_matches_its_reference(tmp_path, item):
    data = read_sdpa(write_sdpa(item.problem, tmp_path / f"{item.name}.dat-s"))
    primal, _x = sdpa_to_cvxpy(data)
    assert solve_with_backend(primal, "clarabel").status.value == "optimal"
    if item.reference is None:
        dual, _Y = sdpa_dual_to_cvxpy(data)
        assert solve_with_backend(dual, "clarabel").status.value == "optimal"
        reference = dual.value
    else:
        reference = item.reference
    scale = max(1.0, abs(reference))
    assert abs(primal.value - reference) <= 1e-6 * scale
    again, _x = sdpa_to_cvxpy(data)
    assert solve_with_backend(again, "ipm").status.value == "optimal"
    assert abs(again.value - reference) <= 1e-5 * scale


def test_theta_cycle_rejects_an_even_cycle():
    with pytest.raises(ValueError, match="odd"):
        theta_cycle_sdpa(6)
