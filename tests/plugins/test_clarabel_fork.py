"""Clarabel in a forked worker after a solve in the parent (what a study or the verify stage
does from a notebook or a test process): faer's rayon thread pool, created by the parent's
solve, is not copied by fork, and a child that needs it waits for ever. The backend's default
(one factorisation thread) never needs it, whoever created the pool."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from tcscframe.lmi.problem import LmiProblem, solve_lmi
from tcscframe.registry import get_registry


def _lyapunov_problem(n=40):
    """A Lyapunov LMI of a stable random system, large enough (820 unknowns) for Clarabel's
    'auto' to factorise with faer's threads."""
    rng = np.random.default_rng(0)
    a = rng.standard_normal((n, n))
    a -= (np.max(np.linalg.eigvals(a).real) + 1.0) * np.eye(n)
    problem = LmiProblem("lyapunov")
    x = problem.symmetric("X", n)
    problem.require_positive("positive", x, 1e-3)
    problem.require_negative("decrease", a.T @ x + x @ a, 1e-3)
    problem.require_positive("bound", 1e3 * np.eye(n) - x)
    return problem


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_child_solves_with_clarabel_after_the_parent_did():
    registry = get_registry()
    if not registry.entry("solver backend", "clarabel").available:
        pytest.skip("clarabel is not installed")
    # the parent solves first with Clarabel's own defaults (several threads: the pool exists)
    threaded = registry.create_backend("clarabel", {"max_threads": 2})
    assert solve_lmi(_lyapunov_problem(), threaded).x is not None
    backend = registry.create_backend("clarabel")
    pid = os.fork()
    if pid == 0:  # the child: solve again, exit 0 on success; the alarm ends a deadlock
        signal.alarm(60)
        try:
            ok = solve_lmi(_lyapunov_problem(), backend).x is not None
        finally:
            os._exit(0 if ok else 1)
    _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, status
