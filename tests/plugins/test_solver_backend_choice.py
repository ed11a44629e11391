"""Solver backends beyond the conformance checks (which every registered backend runs:
``tests/conformance/test_solver_backends.py``, shipped in
:mod:`tcscframe.testing.backend_checks`): the registry's choice and errors, the licence notes
of the GPL backends, and SDPA's status mapping."""

from __future__ import annotations

import pytest

from tcscframe.errors import PluginError, SolverUnavailableError
from tcscframe.registry import get_registry
from tcscframe.types import SolverStatus

REGISTRY = get_registry()
BACKENDS = REGISTRY.names("solver backend")


def test_at_least_one_sdp_backend_is_installed():
    assert REGISTRY.backend_preference(), "no SDP backend available for 'auto'"


@pytest.mark.parametrize("name", ["cvxopt", "sdpa"])
def test_gpl_backends_say_so(name):
    # the conformance check asks it of any backend requiring a known GPL module; these two
    # must say it whatever they require
    assert "GPL" in REGISTRY.get("solver backend", name).licence_note


def test_sdpa_feasible_phase_without_objective_is_optimal():
    # SDPA's relative gap is 0/0 without an objective: it ends pdFEAS (seen on stage 1 of the
    # 23-state stand-in, primal and dual errors below 1e-9); with an objective pdFEAS stays
    # short of optimal
    from tcscframe_solvers.statuses import sdpa_status

    assert sdpa_status("pdFEAS", has_objective=False) is SolverStatus.OPTIMAL
    assert sdpa_status("pFEAS", has_objective=False) is SolverStatus.OPTIMAL
    assert sdpa_status("pdFEAS", has_objective=True) is SolverStatus.OPTIMAL_INACCURATE
    assert sdpa_status("dUNBD", has_objective=False) is SolverStatus.INFEASIBLE
    # "primal and dual infeasible" certifies neither: SDPA says it of an unbounded LP
    # (tcscframe.testing.backend_checks.check_backend_cone_program_certificates)
    assert sdpa_status("pdINF", has_objective=False) is SolverStatus.SOLVER_ERROR
    assert sdpa_status("pdOPT", has_objective=True) is SolverStatus.OPTIMAL


def test_one_rule_for_a_solve_stopped_short():
    """Both relative residuals below 1e-3: optimal_inaccurate; otherwise the stop's own status,
    on every path (CVXOPT's result dictionary read without CVXOPT installed)."""
    from tcscframe_solvers.statuses import cvxopt_status, stopped_status

    limit, error = SolverStatus.ITERATION_LIMIT, SolverStatus.SOLVER_ERROR
    assert stopped_status(1e-6, 1e-6, limit) is SolverStatus.OPTIMAL_INACCURATE
    assert stopped_status(1e-6, 1e-2, limit) is limit  # primal alone is not enough
    assert stopped_status(1e-2, 1e-6, error) is error
    assert stopped_status(1e-6, None, error) is error
    unknown = {"status": "unknown", "x": [0.0], "iterations": 100,
               "primal infeasibility": 1e-7, "dual infeasibility": 5e-3}
    assert cvxopt_status(unknown, 100)[0] is limit
    assert cvxopt_status(dict(unknown, iterations=12), 100)[0] is error
    assert cvxopt_status(dict(unknown, **{"dual infeasibility": 1e-5}), 100)[0] is \
        SolverStatus.OPTIMAL_INACCURATE
    assert cvxopt_status(dict(unknown, status="optimal"), 100)[0] is SolverStatus.OPTIMAL


def test_one_cholesky_shift_table():
    """A matrix indefinite by round-off (smallest eigenvalue -1e-14) factors after the first
    non-zero shift of the table (1e-12); one indefinite by 1e-3 does not, whatever the shift."""
    import numpy as np

    from tcscframe_solvers.statuses import CHOLESKY_SHIFTS, regularised_cholesky

    v = np.array([1.0, -1.0, 2.0]) / np.sqrt(6.0)
    singular = np.eye(3) - (1.0 + 1e-14) * np.outer(v, v)
    factor, shift = regularised_cholesky(singular)
    assert shift == CHOLESKY_SHIFTS[1] == 1e-12
    L = np.tril(factor)
    np.testing.assert_allclose(L @ L.T, singular + shift * np.eye(3), atol=1e-12)
    with pytest.raises(ArithmeticError):
        regularised_cholesky(np.diag([1.0, 1.0, -1e-3]))


def test_unknown_backend_lists_installed():
    with pytest.raises(PluginError) as info:
        REGISTRY.create_backend("no-such-solver")
    for name in BACKENDS:
        assert name in str(info.value)


def test_missing_backend_names_installed_ones():
    missing = [e for e in REGISTRY.entries["solver backend"].values() if not e.available]
    if not missing:
        pytest.skip("every registered backend is installed here")
    with pytest.raises(SolverUnavailableError) as info:
        REGISTRY.create_backend(missing[0].name)
    installed = [e.name for e in REGISTRY.entries["solver backend"].values() if e.available]
    assert all(name in str(info.value) for name in installed)


def test_auto_prefers_lowest_priority():
    ranked = REGISTRY.backend_preference()
    backend = REGISTRY.create_backend("auto")
    assert backend.name == ranked[0].name
    priorities = [e.cls.auto_priority for e in ranked]
    assert priorities == sorted(priorities)


def test_bad_options_are_configuration_errors():
    from tcscframe.errors import ConfigurationError

    with pytest.raises(ConfigurationError):
        REGISTRY.create("solver backend", "clarabel", {"max_iter": -1})
    with pytest.raises(ConfigurationError):
        REGISTRY.create("solver backend", "clarabel", {"no_such_option": 1})


def test_blas_limit_reaches_every_loaded_blas():
    """Inside a solve's limit every BLAS threadpoolctl sees runs one thread, and the outer
    setting (two threads here) comes back after it; None leaves the counts as they are."""
    import numpy  # noqa: F401 - its BLAS loaded
    from threadpoolctl import threadpool_info, threadpool_limits

    from tcscframe_solvers.limits import blas_limit

    def counts():
        return [pool["num_threads"] for pool in threadpool_info()
                if pool["user_api"] == "blas"]

    assert counts(), "no BLAS found by threadpoolctl"
    with threadpool_limits(limits=2, user_api="blas"):
        outer = counts()
        assert all(n <= 2 for n in outer)
        with blas_limit(1):
            assert set(counts()) == {1}
        assert counts() == outer
        with blas_limit(None):
            assert counts() == outer
