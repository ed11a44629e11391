"""The modal verification LMI (tcscframe.analysis.modal_lmi) on families with a known answer.

The family ``M_k = S blkdiag(sigma_k,j I + omega_k,j J, -r_k) S^-1`` shares one similarity
``S``: in its coordinates every vertex is block diagonal and normal, so ``X = S S^T`` is a
common Lyapunov matrix for every region that contains all the vertices' eigenvalues, and no
Lyapunov matrix exists for a region that leaves one of them out (a certificate of the hull
certifies each vertex; Chilali & Gahinet 1996, Theorem 2.2). The region's bounds — damping,
decay rate, pole magnitude — are therefore decided by the vertices' eigenvalues computed here
with numpy. A certificate found is re-checked by the sector block built in tests/support.
"""

import re
import time

import numpy as np
import pytest

from support.independent import min_damping, sector_lmi_margin
from tcscframe.analysis.modal_lmi import critical_groups, modal_certificate, real_modal_basis
from tcscframe.registry import get_registry
from tcscframe.types import Specification

#: (sigma, omega) of the two complex pairs and the real pole of each vertex
VERTICES = [((-0.3, 2.0), (-0.8, 5.0), -1.5),
            ((-0.35, 2.2), (-0.9, 5.5), -2.0),
            ((-0.28, 1.9), (-0.85, 4.8), -1.2)]


@pytest.fixture(scope="module")
def backend():
    return get_registry().create_backend("auto")


def _family():
    rng = np.random.default_rng(7)
    S = np.diag([1.0, 3.0, 0.5, 2.0, 1.0]) @ (rng.standard_normal((5, 5)) + 3 * np.eye(5))
    family = {}
    for k, (first, second, real) in enumerate(VERTICES):
        modal = np.zeros((5, 5))
        for offset, (sigma, omega) in ((0, first), (2, second)):
            modal[offset:offset + 2, offset:offset + 2] = [[sigma, omega], [-omega, sigma]]
        modal[4, 4] = real
        family[f"v{k}"] = S @ modal @ np.linalg.inv(S)
    return family


def _eigenvalues(family):
    return np.concatenate([np.linalg.eigvals(M) for M in family.values()])


def test_the_real_modal_basis_block_diagonalises_with_orthogonal_unit_columns():
    M = _family()["v0"]
    basis = real_modal_basis(M)
    assert sorted(len(g) for g in basis.groups) == [1, 2, 2]
    assert sorted(i for g in basis.groups for i in g) == list(range(5))
    np.testing.assert_allclose(basis.T_inv, np.linalg.inv(basis.T), atol=1e-12)
    modal = basis.T_inv @ M @ basis.T
    eigenvalues = np.linalg.eigvals(M)
    for group, lam in zip(basis.groups, basis.eigenvalues):
        assert lam.imag >= 0
        assert np.min(np.abs(eigenvalues - lam)) < 1e-10
        block = modal[np.ix_(group, group)]
        if len(group) == 1:
            assert block[0, 0] == pytest.approx(lam.real, abs=1e-10)
            assert np.linalg.norm(basis.T[:, group[0]]) == pytest.approx(1.0)
        else:
            # [[s, w], [-w, s]] with w = Im lambda > 0
            np.testing.assert_allclose(block, [[lam.real, lam.imag], [-lam.imag, lam.real]],
                                       atol=1e-10)
            a, b = basis.T[:, group[0]], basis.T[:, group[1]]
            assert a @ b == pytest.approx(0.0, abs=1e-12)
            assert a @ a + b @ b == pytest.approx(1.0)
    mask = np.zeros_like(modal, bool)
    for group in basis.groups:
        mask[np.ix_(group, group)] = True
    assert np.max(np.abs(modal[~mask])) < 1e-10
    assert basis.condition == pytest.approx(np.linalg.cond(basis.T))
    # a conjugate listed first is turned round: the group's eigenvalue has Im >= 0
    flipped = real_modal_basis(np.array([[-1.0, -3.0], [3.0, -1.0]]))
    assert flipped.eigenvalues[0] == pytest.approx(-1.0 + 3.0j)


def test_critical_groups_take_the_least_damped_modes_until_the_block_is_full():
    family = _family()
    mean = sum(family.values()) / len(family)
    basis = real_modal_basis(mean)
    spec = Specification(0.05)
    # the groups by their mean eigenvalue: the 2 rad/s pair (worst vertex damping 0.146), the
    # 5 rad/s pair (0.158) and the real pole (damping 1)
    frequency = np.abs(basis.eigenvalues.imag)
    pair_least = int(np.argmin(np.where(frequency > 0, frequency, np.inf)))
    pair_next = int(np.argmax(frequency))
    real = int(np.argmin(frequency))
    assert frequency[pair_least] == pytest.approx(2.03, abs=0.01)
    assert len({pair_least, pair_next, real}) == 3
    # the least damped pair first, then the other, the real pole last; a group that does not
    # fit ends the choice
    assert critical_groups(basis, family, spec, 2) == [pair_least]
    assert critical_groups(basis, family, spec, 3) == [pair_least]
    assert critical_groups(basis, family, spec, 4) == sorted([pair_least, pair_next])
    assert critical_groups(basis, family, spec, 5) == sorted([pair_least, pair_next, real])
    assert critical_groups(basis, family, spec, 1) == []



def test_critical_groups_follow_the_specification_region():
    """A fast, lightly damped pair (-1.2 +- 20j, damping 0.06, decay 1.2 1/s) and a slow, well
    damped one (-0.3 +- 1j, damping 0.29, decay 0.3 1/s). With a damping ratio of 0.03 alone
    the fast pair is nearer the boundary (margin 0.03 against 0.26); with a decay rate of
    0.29 1/s as well the slow pair is (its strip margin 0.01), and with a disk of radius 20.1
    rad/s the fast pair again (its disk margin 0.003, the slow pair's 0.95)."""
    modal = np.zeros((5, 5))
    modal[:2, :2] = [[-1.2, 20.0], [-20.0, -1.2]]
    modal[2:4, 2:4] = [[-0.3, 1.0], [-1.0, -0.3]]
    modal[4, 4] = -5.0
    rng = np.random.default_rng(3)
    S = rng.standard_normal((5, 5)) + 4 * np.eye(5)
    family = {"v": S @ modal @ np.linalg.inv(S)}
    basis = real_modal_basis(family["v"])
    frequency = np.abs(basis.eigenvalues.imag)
    fast, slow = int(np.argmax(frequency)), int(np.argmin(np.where(frequency > 0, frequency,
                                                                   np.inf)))
    assert frequency[fast] == pytest.approx(20.0) and frequency[slow] == pytest.approx(1.0)
    assert critical_groups(basis, family, Specification(0.03), 2) == [fast]
    assert critical_groups(basis, family, Specification(0.03, min_decay_rate=0.29), 2) == [slow]
    assert critical_groups(basis, family, Specification(0.03, min_decay_rate=0.29,
                                                        max_pole_magnitude=20.1), 2) == [fast]

@pytest.mark.parametrize("structure, full_block, label, unknowns", [
    ("blocks", 2, "blocks, full block of 2", 3 + 3 + 1),
    ("blocks", 4, "blocks, full block of 4", 10 + 1),
    ("full", 2, "dense", 15),
    ("blocks", 5, "dense", 15)])
def test_the_modal_lmi_certifies_below_and_refuses_above_the_vertex_damping(
        backend, structure, full_block, label, unknowns):
    family = _family()
    zeta = min(min_damping(M) for M in family.values())
    started = time.perf_counter()
    below = modal_certificate(family, Specification(0.9 * zeta), backend,
                              structure=structure, full_block=full_block)
    wall = time.perf_counter() - started
    assert below.feasible, below.message
    assert below.specification == Specification(0.9 * zeta)
    # the times reported: the construction within the total, the total within the call
    total, built = (float(v) for v in re.fullmatch(
        r".*unknowns, (\d+\.\d\d) s \((\d+\.\d\d) s construction\)", below.message).groups())
    assert built <= total <= wall + 0.01
    assert set(below.condition_numbers) == {"T", "X", "X (modal)"}
    assert below.condition_numbers["X (modal)"] == pytest.approx(
        np.linalg.cond(below.lyapunov["X (modal)"]), rel=1e-6)
    assert below.condition == f"quadratic-d-stability (modal, {label})"
    assert below.message.startswith("certified")
    # certified in the original coordinates (the eigenvalue check below): no modal fallback
    assert "modal coordinates" not in below.message
    assert not below.checked_by.startswith("in the closed-loop modal coordinates")
    assert below.solve is not None and below.solve.backend == backend.name
    assert f"; {unknowns} unknowns, " in below.message
    X = below.lyapunov["X"]
    assert np.linalg.eigvalsh(X)[0] > 0
    assert max(sector_lmi_margin(M, X, 0.9 * zeta) for M in family.values()) < 0
    T = below.lyapunov["T"]
    np.testing.assert_allclose(T @ below.lyapunov["X (modal)"] @ T.T, X, rtol=1e-10,
                               atol=1e-12 * np.abs(X).max())
    assert below.condition_numbers["T"] == pytest.approx(np.linalg.cond(T))
    assert below.condition_numbers["X"] == pytest.approx(np.linalg.cond(X), rel=1e-6)
    assert set(below.margins) == {f"v{k}:sector" for k in range(3)} | {"lyapunov>0"}
    assert all(v < 0 for v in below.margins.values())
    above = modal_certificate(family, Specification(min(1.05 * zeta, 0.99)), backend,
                              structure=structure, full_block=full_block)
    assert not above.feasible
    assert "numerical failure" not in above.message, above.message
    assert above.message.startswith(
        "not certified: no Lyapunov matrix of this structure"
        + (" (a sufficient test: the dense one may still succeed)" if label != "dense" else "")
        + " within the bounds; best margin reached ")
    assert "no such matrix" in above.message


@pytest.mark.parametrize("bound", ["decay", "magnitude"])
def test_the_strip_and_the_disk_are_scaled_with_the_time_scale(backend, bound):
    """Decay rate and pole magnitude are rates: the modal LMI divides them by its time scale
    (about 3 1/s here). The verdict flips where the vertices' eigenvalues say."""
    family = _family()
    eigenvalues = _eigenvalues(family)
    if bound == "decay":
        edge = float(np.min(-eigenvalues.real))            # 0.28 1/s

        def spec(factor):
            return Specification(0.05, min_decay_rate=factor * edge)
    else:
        edge = float(np.max(np.abs(eigenvalues)))          # about 5.6 rad/s

        def spec(factor):
            return Specification(0.05, max_pole_magnitude=edge / factor)
    inside = modal_certificate(family, spec(0.9), backend, structure="full")
    assert inside.feasible, inside.message
    key = "strip" if bound == "decay" else "disk"
    assert {f"v{k}:{key}" for k in range(3)} <= set(inside.margins)
    outside = modal_certificate(family, spec(1.1), backend, structure="full")
    assert not outside.feasible


def test_an_unknown_structure_is_refused(backend):
    with pytest.raises(ValueError, match=r"^structure must be one of \('blocks', 'full'\)$"):
        modal_certificate(_family(), Specification(0.05), backend, structure="dense")


def test_the_defaults_are_the_blocks_structure_with_a_full_block_of_thirty(backend):
    """Five states: within the default full block of 30 the blocks structure is the dense
    LMI, certified below the vertex damping."""
    family = _family()
    zeta = min(min_damping(M) for M in family.values())
    result = modal_certificate(family, Specification(0.9 * zeta), backend)
    assert result.feasible and result.condition == "quadratic-d-stability (modal, dense)"


# --------------------------------------------------------------------------------------------
# A certificate that only the modal coordinates can resolve
# --------------------------------------------------------------------------------------------
#: (sigma, omega) of the two pairs of the nearly parallel family (damping 0.148 and 0.164)
PARALLEL_PAIRS = ((-0.3, 2.0), (-0.5, 3.0))


def _nearly_parallel(delta=1e-5):
    """``M = S blkdiag(pairs) S^-1`` whose second pair's real eigenvector basis lies within
    ``delta`` of the first's (``S = [a, b, a + delta u, b + delta w]``, ``a, b, u, w``
    orthonormal): ``cond(S)`` is about ``2 / delta``. In modal coordinates ``M`` is block
    diagonal and normal, so ``X_m = I`` already certifies every region containing its
    eigenvalues; in the original coordinates any ``X = T X_m T^T`` has a Jacobi-scaled
    smallest eigenvalue of order ``delta^2`` (two columns of ``T`` differ by ``delta``), far
    inside the certificate tolerance 1e-9: that check cannot pass, whatever the solver."""
    Q, _ = np.linalg.qr(np.random.default_rng(1).standard_normal((4, 4)))
    a, b, u, w = Q.T
    S = np.column_stack([a, b, a + delta * u, b + delta * w])
    modal = np.zeros((4, 4))
    for offset, (sigma, omega) in zip((0, 2), PARALLEL_PAIRS):
        modal[offset:offset + 2, offset:offset + 2] = [[sigma, omega], [-omega, sigma]]
    return {"v": S @ modal @ np.linalg.inv(S)}


def _jacobi_extreme(block, largest=True):
    """The largest (or smallest) eigenvalue of ``D^-1/2 B D^-1/2``, ``D = |diag B|``."""
    block = 0.5 * (block + block.T)
    scale = 1 / np.sqrt(np.abs(np.diag(block)))
    values = np.linalg.eigvalsh(block * scale[:, None] * scale[None, :])
    return values[-1] if largest else values[0]


def _sector(N, zeta):
    theta = np.arccos(zeta)
    symmetric, skew = np.sin(theta) * (N + N.T), np.cos(theta) * (N - N.T)
    return np.block([[symmetric, skew], [-skew, symmetric]])


@pytest.mark.parametrize("structure, full_block", [("full", 30), ("blocks", 2)])
def test_a_certificate_found_only_in_modal_coordinates_says_so(backend, structure, full_block):
    family = _nearly_parallel()
    M = family["v"]
    zeta = 0.9 * min_damping(M)
    result = modal_certificate(family, Specification(zeta), backend, structure=structure,
                               full_block=full_block)
    assert result.feasible, result.message
    T, X_m, X = result.lyapunov["T"], result.lyapunov["X (modal)"], result.lyapunov["X"]
    cond_T = np.linalg.cond(T)
    assert 1e5 < cond_T < 1e6
    # the original coordinates: the positivity of X is below the tolerance by eigenvalues
    assert 0 < _jacobi_extreme(X, largest=False) < 1e-9
    # the modal coordinates: X_m certifies T^-1 M T by the test's own sector block
    M_m = np.linalg.solve(T, M @ T)
    assert np.linalg.eigvalsh(X_m)[0] > 0 and sector_lmi_margin(M_m, X_m, zeta) < 0
    # the worst modal margin reported is that of the Jacobi-scaled blocks (scale-free: the
    # LMI's time scale drops out)
    worst = max(_jacobi_extreme(_sector(M_m @ X_m, zeta)), -_jacobi_extreme(X_m, False))
    assert worst < -1e-3
    assert result.message.startswith(
        f"certified in the closed-loop modal coordinates (worst margin {worst:.3g}); the "
        f"check in the original coordinates is inconclusive (cond T = {cond_T:.3g}); ")
    assert result.checked_by.startswith("in the closed-loop modal coordinates: eigenvalues "
                                        "of 2 Jacobi-scaled blocks")
    assert result.condition_numbers["T"] == pytest.approx(cond_T)
    assert result.condition_numbers["X (modal)"] == pytest.approx(np.linalg.cond(X_m), rel=1e-6)
    assert result.specification == Specification(zeta)
    # the record keeps the original coordinates' margins, which are not a certificate
    assert set(result.margins) == {"v:sector", "lyapunov>0"}
    assert max(result.margins.values()) > -1e-9
    assert result.solve is not None and result.solve.backend == backend.name
    # above the damping of the eigenvalues no X_m exists: refused, not a numerical failure
    above = modal_certificate(family, Specification(1.05 * min_damping(M)), backend,
                              structure=structure, full_block=full_block)
    assert not above.feasible
    assert above.message.startswith("not certified: no Lyapunov matrix of this structure")
    assert not above.checked_by.startswith("in the closed-loop modal coordinates")


@pytest.mark.parametrize("bound", ["decay", "magnitude"])
def test_modal_coordinates_scale_the_strip_and_the_disk(backend, bound):
    """The modal fallback checks the strip and the disk at the LMI's time scale: certified
    inside the eigenvalues' bounds (decay 0.3 1/s, magnitude 3.04 rad/s), refused outside."""
    family = _nearly_parallel()
    eigenvalues = np.linalg.eigvals(family["v"])
    if bound == "decay":
        edge = float(np.min(-eigenvalues.real))
        assert edge == pytest.approx(0.3, rel=1e-5)

        def spec(factor):
            return Specification(0.05, min_decay_rate=factor * edge)
    else:
        edge = float(np.max(np.abs(eigenvalues)))
        assert edge == pytest.approx(np.hypot(0.5, 3.0), rel=1e-5)

        def spec(factor):
            return Specification(0.05, max_pole_magnitude=edge / factor)
    key = "strip" if bound == "decay" else "disk"
    inside = modal_certificate(family, spec(0.9), backend)
    assert inside.feasible, inside.message
    assert inside.message.startswith("certified in the closed-loop modal coordinates")
    assert inside.checked_by.startswith("in the closed-loop modal coordinates: eigenvalues "
                                        "of 3 Jacobi-scaled blocks")
    assert set(inside.margins) == {"v:sector", f"v:{key}", "lyapunov>0"}
    outside = modal_certificate(family, spec(1.1), backend)
    assert not outside.feasible
    assert outside.message.startswith("not certified")


# --------------------------------------------------------------------------------------------
# A first solve that fails: the best-margin re-solve and the failure messages
# --------------------------------------------------------------------------------------------
class Scripted:
    """The real backend, but each call to ``solve_lmi`` follows the next entry of ``script``:
    ``"real"`` solves; ``"inaccurate"`` solves and calls the result ``optimal_inaccurate``;
    ``"stall"`` returns no point with an iteration limit; ``("zero", slack, status)`` returns
    the all-zero point (``X_m = 0``, no certificate) with the best-margin slack, if the
    problem has one, at ``slack``, and ``status`` (``"zero"``: -1, optimal)."""

    def __init__(self, backend, *script):
        self.backend, self.script, self.problems = backend, list(script), []

    def __getattr__(self, name):
        return getattr(self.backend, name)

    def solve_lmi(self, problem, *, verbose=False):
        from dataclasses import replace

        from tcscframe.types import SolveReport, SolverStatus

        self.problems.append(problem.name)
        step = self.script.pop(0)
        if step == "real":
            return self.backend.solve_lmi(problem, verbose=verbose)
        if step == "inaccurate":
            x, report = self.backend.solve_lmi(problem, verbose=verbose)
            return x, replace(report, status=SolverStatus.OPTIMAL_INACCURATE)
        if step == "stall":
            return None, SolveReport(self.backend.name, SolverStatus.ITERATION_LIMIT,
                                     message="stalled on purpose")
        _zero, slack, status = ("zero", -1.0, SolverStatus.OPTIMAL) if step == "zero" else step
        x = np.zeros(problem.n_unknowns)
        for unknown in problem.unknowns:
            if unknown.name == "best-margin":
                x[unknown.offset] = slack
        return x, SolveReport(self.backend.name, status, message="zero point")


def test_a_failed_first_solve_is_re_solved_with_the_best_margin(backend):
    """The stalled feasibility solve is followed by the best-margin problem, whose point is
    checked like any other: certified below the vertex damping (the same eigenvalue check
    as the sector block built here), refused with the slack's value above it."""
    family = _family()
    zeta = min(min_damping(M) for M in family.values())
    scripted = Scripted(backend, "stall", "real")
    below = modal_certificate(family, Specification(0.9 * zeta), scripted, structure="full")
    assert scripted.problems == ["verification (modal)", "verification (modal) (best margin)"]
    assert below.feasible, below.message
    assert below.message.startswith("certified; 15 unknowns, ")
    assert below.solve.status.value in ("optimal", "accepted")
    X = below.lyapunov["X"]
    assert max(sector_lmi_margin(M, X, 0.9 * zeta) for M in family.values()) < 0
    scripted = Scripted(backend, "stall", "real")
    above = modal_certificate(family, Specification(1.05 * zeta), scripted, structure="full")
    assert not above.feasible
    assert above.message.startswith("not certified: no Lyapunov matrix of this structure "
                                    "within the bounds; best margin reached ")
    reached = float(above.message.split("best margin reached ")[1].split(" ")[0])
    assert reached > 0  # the slack proves no such matrix, as the eigenvalues say
    assert "(scaled, > 0 means no such matrix); 15 unknowns" in above.message


def test_solves_that_give_no_certificate_are_numerical_failures(backend):
    family = _family()
    spec = Specification(0.9 * min(min_damping(M) for M in family.values()))
    # both solves stall: no point, nothing checked
    stalled = modal_certificate(family, spec, Scripted(backend, "stall", "stall"),
                                structure="full")
    assert not stalled.feasible
    assert stalled.message.startswith(
        f"numerical failure: solver {backend.name} status iteration_limit (stalled on "
        "purpose); 15 unknowns, ")
    assert "best margin" not in stalled.message
    assert stalled.lyapunov == {} and stalled.margins == {}
    assert set(stalled.condition_numbers) == {"T"}
    assert stalled.checked_by == "not checked: no blocks to check (the solver returned no point)"
    # the re-solve's point claims a margin of -1 but X_m = 0 is no certificate
    zero = modal_certificate(family, spec, Scripted(backend, "stall", "zero"), structure="full")
    assert not zero.feasible
    assert zero.message.startswith(
        "numerical failure: the solver's point meets the LMIs to its tolerance but fails the "
        "eigenvalue check (worst block ")
    assert "; best margin reached -1 (scaled, > 0 means no such matrix); 15 unknowns" in \
        zero.message
    np.testing.assert_array_equal(zero.lyapunov["X (modal)"], np.zeros((5, 5)))
    assert zero.checked_by.startswith("eigenvalues of 4 Jacobi-scaled blocks")
    # a first solve called optimal whose point fails the check: no re-solve, no best margin
    scripted = Scripted(backend, "zero")
    first = modal_certificate(family, spec, scripted, structure="full")
    assert scripted.problems == ["verification (modal)"]
    assert not first.feasible
    assert first.message.startswith("numerical failure: the solver's point meets the LMIs")
    assert "best margin" not in first.message


def test_the_record_says_how_the_solves_ended(backend):
    """A certificate from a solve called ``optimal_inaccurate`` says so (it is checked by
    eigenvalues all the same); a point returned at an iteration limit is a solver failure
    whatever it is; a best margin of exactly 0 (the margin of 1e-6 missed) is a refusal."""
    from tcscframe.types import SolverStatus

    family = _family()
    spec = Specification(0.9 * min(min_damping(M) for M in family.values()))
    inaccurate = modal_certificate(family, spec, Scripted(backend, "inaccurate"),
                                   structure="full")
    assert inaccurate.feasible
    assert inaccurate.message.startswith(
        "certified (from a solve that ended optimal_inaccurate; checked by eigenvalues); ")
    limit = ("zero", -1.0, SolverStatus.ITERATION_LIMIT)
    stopped = modal_certificate(family, spec, Scripted(backend, limit, limit),
                                structure="full")
    assert not stopped.feasible
    assert stopped.message.startswith(
        f"numerical failure: solver {backend.name} status iteration_limit (zero point); "
        "best margin reached -1 ")
    at_zero = modal_certificate(family, spec,
                                Scripted(backend, "stall", ("zero", 0.0, SolverStatus.OPTIMAL)),
                                structure="full")
    assert at_zero.message.startswith("not certified: no Lyapunov matrix of this structure "
                                      "within the bounds; best margin reached 0 ")


def test_a_specification_just_below_the_vertex_damping_needs_the_feasibility_solve_only(
        backend):
    """At 1e-5 below the vertices' damping the margin of 1e-6 is within reach of ``X_m``
    under its bound (the LMI is homogeneous in ``X_m``): one solve, no best-margin one."""
    family = _family()
    zeta = min(min_damping(M) for M in family.values())
    scripted = Scripted(backend, "real", "real")
    result = modal_certificate(family, Specification(zeta * (1 - 1e-5)), scripted,
                               structure="full")
    assert result.feasible, result.message
    assert scripted.problems == ["verification (modal)"]


def test_above_thirty_states_the_default_is_a_full_block_of_thirty(backend):
    """31 states, 15 pairs and a real pole: the 15 pairs take the default full block of 30
    coordinates (465 unknowns), the real pole its own 1 x 1 block."""
    import scipy.linalg as sla

    pairs = [np.array([[-0.1 * (k + 1), 1.0 + k], [-(1.0 + k), -0.1 * (k + 1)]])
             for k in range(15)]
    S = np.eye(31) + 0.1 * np.random.default_rng(0).standard_normal((31, 31))
    family = {"v": S @ sla.block_diag(*pairs, [[-3.0]]) @ np.linalg.inv(S)}
    result = modal_certificate(family, Specification(0.9 * min_damping(family["v"])), backend)
    assert result.feasible, result.message
    assert result.condition == "quadratic-d-stability (modal, blocks, full block of 30)"
    assert "; 466 unknowns, " in result.message
