"""The small rules of the best-margin analysis LMI, each against values built by hand: when
the Lyapunov bound counts as active (which triggers the retry with a larger bound), when a
margin is met, and the message suffix that reports t*."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from tcscframe.analysis.certificates import _bound_active, best_margin_note, margin_met
from tcscframe.lmi.problem import LmiProblem
from tcscframe.types import SolverStatus

BOUND = 1e4


def _problem():
    problem = LmiProblem("p")
    problem.symmetric("X", 3)
    problem.matrix("F", 3, 3)       # a free slack: never a Lyapunov matrix
    return problem


@pytest.mark.parametrize("largest, active", [(0.6 * BOUND, True), (0.4 * BOUND, False),
                                             (0.5 * BOUND, False)])
def test_bound_is_active_when_the_largest_eigenvalue_passes_half_the_bound(largest, active):
    # the largest eigenvalue is the last of eigvalsh's ascending list; the others are small
    values = {"X": np.diag([largest, 1.0, 2.0]), "F": np.zeros((3, 3))}
    assert _bound_active(_problem(), SimpleNamespace(values=values), BOUND) is active


def test_only_symmetric_unknowns_count_for_the_bound():
    values = {"X": np.eye(3), "F": np.diag([0.0, 0.0, 10 * BOUND])}
    assert _bound_active(_problem(), SimpleNamespace(values=values), BOUND) is False


def _solution(status, x=np.zeros(1)):
    return SimpleNamespace(x=x, report=SimpleNamespace(status=status))


@pytest.mark.parametrize("solution, best, met", [
    (_solution(SolverStatus.OPTIMAL), -0.2, True),
    (_solution(SolverStatus.OPTIMAL), -0.05, False),       # t* = -margin is not below it
    (_solution(SolverStatus.OPTIMAL), 0.3, False),
    (_solution(SolverStatus.OPTIMAL), None, True),         # feasibility form: met by construction
    (_solution(SolverStatus.ITERATION_LIMIT), -0.2, False),
    (_solution(SolverStatus.OPTIMAL, x=None), -0.2, False)])
def test_margin_is_met_only_by_a_solved_point_below_minus_the_margin(solution, best, met):
    assert margin_met(solution, best, 0.05) is met


def test_best_margin_note():
    assert best_margin_note(None, "anything") == ""
    assert best_margin_note(-0.04213, "no common Lyapunov matrix") == \
        "; best margin reached -0.0421 (scaled, > 0 means no common Lyapunov matrix)"
