"""The seeded SDPLIB-like set (tcscframe.testing.sdp_library): each reference from its second
method agrees with Clarabel on the problem as read back from its SDPA file; problems without
a reference: ipm's answer against Clarabel's on the dual formulation or, where that is not
optimal (SDPLIB-like control problems), ipm's point feasible by eigenvalues and at least as
good as Clarabel's."""

import numpy as np
import pytest

from tcscframe.testing.sdp_library import generated_library, theta_cycle_sdpa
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
