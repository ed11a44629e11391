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
    pytest.importorskip("sdpap")
    from tcscframe_solvers.statuses import sdpa_status

    assert sdpa_status("pdFEAS", has_objective=False) is SolverStatus.OPTIMAL
    assert sdpa_status("pFEAS", has_objective=False) is SolverStatus.OPTIMAL
    assert sdpa_status("pdFEAS", has_objective=True) is SolverStatus.OPTIMAL_INACCURATE
    assert sdpa_status("pdINF", has_objective=False) is SolverStatus.INFEASIBLE
    assert sdpa_status("pdOPT", has_objective=True) is SolverStatus.OPTIMAL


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
