"""The small rules of the best-margin analysis LMI, each against values built by hand: when
the Lyapunov bound counts as active (which triggers the retry with a larger bound), the
message suffix that reports t*, and the verdict of a certificate (tests/core/
test_certificate_rules.py holds the one certificate rule itself)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from tcscframe.analysis.certificates import _bound_active, best_margin_note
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


def test_best_margin_note():
    assert best_margin_note(None, "anything") == ""
    assert best_margin_note(-0.04213, "no common Lyapunov matrix") == \
        "; best margin reached -0.0421 (scaled, > 0 means no common Lyapunov matrix)"


def _certificate(status, best, margins, message="it said so"):
    from tcscframe.analysis.certificates import lmi_certificate
    from tcscframe.types import Specification

    report = SimpleNamespace(status=status, backend="hand", message=message)
    solution = SimpleNamespace(x=np.zeros(1), report=report)
    spec = Specification(0.05)
    lyapunov = {"X": np.eye(2)}
    return lmi_certificate("quadratic-d-stability", spec, solution, best, margins,
                           {"X": 1.0}, lyapunov, margin=0.05, label="verification LMI",
                           meaning="no common Lyapunov matrix"), spec, report, lyapunov


FAILING = {"v1:sector": 0.25, "v2:sector": -0.1}


@pytest.mark.parametrize("status, best, numerical", [
    (SolverStatus.OPTIMAL, 0.3, False),     # accurate, t* > 0: a proof of no certificate
    (SolverStatus.OPTIMAL, 0.0, False),     # t* between -margin and 0: still a proof
    (SolverStatus.OPTIMAL, -0.05, False),   # t* = -margin exactly: not below it
    (SolverStatus.OPTIMAL, -0.2, True),     # t* says certified but the eigenvalues disagree
    (SolverStatus.OPTIMAL, None, True),     # no t*: nothing proven
    (SolverStatus.ITERATION_LIMIT, 0.3, True)])
def test_a_refusal_says_whether_it_is_a_proof_or_a_numerical_failure(status, best, numerical):
    certificate, spec, report, lyapunov = _certificate(status, best, FAILING)
    assert certificate.feasible is False
    expected = ("numerical failure: " if numerical else "") + \
        f"verification LMI not certified: solver hand status {status.value} (it said so); " \
        "worst block v1:sector margin 0.25"
    if best is not None:
        expected += f"; best margin reached {best:.3g} (scaled, > 0 means no common " \
            "Lyapunov matrix)"
    assert certificate.message == expected
    assert certificate.specification is spec and certificate.solve is report
    assert dict(certificate.margins) == FAILING
    assert dict(certificate.condition_numbers) == {"X": 1.0}
    assert list(certificate.lyapunov) == ["X"] and np.array_equal(certificate.lyapunov["X"],
                                                                  lyapunov["X"])
    assert certificate.condition == "quadratic-d-stability"


def test_a_certificate_needs_the_margin_and_every_block_negative():
    certified, *_ = _certificate(SolverStatus.OPTIMAL, -0.2, {"v1:sector": -0.1})
    assert certified.feasible is True
    assert certified.message == "certified; best margin reached -0.2 (scaled, > 0 means no " \
        "common Lyapunov matrix)"
    blocked, *_ = _certificate(SolverStatus.OPTIMAL, -0.2, {"v1:sector": -0.1, "v2": 1e-3})
    assert blocked.feasible is False
    # the eigenvalues of the returned matrices decide, not t* nor the solver's status: blocks
    # that all hold certify even when the reported t* misses the margin or the solve stopped
    short, *_ = _certificate(SolverStatus.OPTIMAL, 0.3, {"v1:sector": -0.1})
    assert short.feasible is True
    stopped, *_ = _certificate(SolverStatus.ITERATION_LIMIT, None, {"v1:sector": -0.1})
    assert stopped.feasible is True
    near, *_ = _certificate(SolverStatus.OPTIMAL, -0.2, {"v1:sector": -1e-12})  # within 1e-9
    assert near.feasible is False


def _shear(a):
    """``M = -I + a N`` (``N`` the 2 x 2 shift), unbalanced: ``X = diag(x1, x2)`` satisfies
    ``M X + X M^T < 0`` iff ``x1 > a^2 x2 / 4``, so with ``X >= I`` a certificate needs an
    eigenvalue above ``a^2 / 4`` (and no ``X`` with ``I <= X <= b I`` exists for much smaller
    ``b``: the (1, 1) entry must exceed ``a^2 / 4`` times the (2, 2) one's ``>= 1``)."""
    return {"M": np.array([[-1.0, a], [0.0, -1.0]])}


def test_the_best_margin_solve_retries_with_a_larger_bound_when_the_bound_is_active():
    from tcscframe.analysis.certificates import AnalysisOptions, quadratic_certificate
    from tcscframe.registry import get_registry
    from tcscframe.types import Specification

    backend = get_registry().create_backend("auto")
    options = AnalysisOptions(lyapunov_bound=10.0, balance=False)
    # a = 20: an eigenvalue above 100 is needed; bound 10 fails, the retry at 1000 certifies
    retried = quadratic_certificate(_shear(20.0), Specification(0.0), backend, options)
    assert retried.feasible, retried.message
    assert np.linalg.eigvalsh(retried.lyapunov["X"])[-1] > 100.0
    # a = 2: an eigenvalue above 1 suffices: certified within the first bound, no retry
    first = quadratic_certificate(_shear(2.0), Specification(0.0), backend, options)
    assert first.feasible and np.linalg.eigvalsh(first.lyapunov["X"])[-1] <= 10.0 * (1 + 1e-6)
    # a = 200: above 1e4 is needed, beyond the retry's 1000 too: refused
    refused = quadratic_certificate(_shear(200.0), Specification(0.0), backend, options)
    assert not refused.feasible


def test_no_point_from_the_solver_certifies_nothing_whatever_the_margins():
    """The documented rule of ``lmi_certificate``: certified only when the solver returned a
    point. Margins that would certify (every block negative) do not when ``x`` is None, and
    the message quotes no worst block (there is no point whose blocks it would be)."""
    from tcscframe.analysis.certificates import lmi_certificate
    from tcscframe.types import Specification

    report = SimpleNamespace(status=SolverStatus.ITERATION_LIMIT, backend="hand", message="")
    certificate = lmi_certificate("quadratic-d-stability", Specification(0.05),
                                  SimpleNamespace(x=None, report=report), None,
                                  {"v1:sector": -0.1}, {}, {}, margin=0.05,
                                  label="verification LMI", meaning="no common Lyapunov matrix")
    assert certificate.feasible is False
    assert certificate.message == "numerical failure: verification LMI not certified: solver " \
        "hand status iteration_limit"
