"""The SDPA sparse reader and writer (tcscframe.testing.sdpa).

Round trip of seeded random SDPs (written, read back, same data; the read problem's optimum
against the same SDP posed directly in cvxpy from the dense matrices, and against its dual);
a hand-checkable SDP with an analytic optimum; malformed files rejected with file:line.
"""

import cvxpy as cp
import numpy as np
import pytest

from support.solve import solve_with_backend
from tcscframe.testing.sdpa import (SdpaFormatError, SdpaProblem, format_sdpa, parse_sdpa,
                                    read_sdpa, sdpa_dual_to_cvxpy, sdpa_to_cvxpy,
                                    write_sdpa)


def _random_sdp(seed):
    """Dense blocks of a random SDP, strictly feasible on both sides (so the optimum is
    attained and equals the dual's): ``F_0 = sum F_i x0_i - X0`` with ``X0`` positive
    definite, ``c_i = tr(F_i Y0)`` with ``Y0`` positive definite."""
    rng = np.random.default_rng(seed)
    sizes = [int(k) if rng.random() < 0.7 else -int(k)
             for k in rng.integers(1, 6, rng.integers(1, 4))]
    m = int(rng.integers(1, 8))

    def symmetric(size, definite=False):
        k = abs(size)
        if definite:
            L = rng.standard_normal((k, k))
            M = L @ L.T + 0.5 * np.eye(k)
        else:
            M = rng.standard_normal((k, k)) * (rng.random((k, k)) < 0.6)
            M = np.round((M + M.T) / 2.0, 3)  # short decimals as in SDPLIB files
        return np.diag(np.diag(M)) if size < 0 else M

    F = [[symmetric(k) for k in sizes] for _ in range(m)]
    x0 = rng.standard_normal(m)
    F0 = [sum(F[i][b] * x0[i] for i in range(m)) - symmetric(k, True)
          for b, k in enumerate(sizes)]
    Y0 = [symmetric(k, True) for k in sizes]
    c = np.array([sum(np.trace(F[i][b] @ Y0[b]) for b in range(len(sizes)))
                  for i in range(m)])
    return c, sizes, [F0, *F]


def _direct_optimum(c, sizes, matrices):
    """The primal posed in cvxpy from the dense matrices, without the reader's operators."""
    x = cp.Variable(len(c))
    constraints = []
    for b, k in enumerate(sizes):
        X = sum(matrices[i + 1][b] * x[i] for i in range(len(c))) - matrices[0][b]
        constraints.append(cp.diag(X) >= 0 if k < 0 else (X + X.T) / 2 >> 0)
    problem = cp.Problem(cp.Minimize(c @ x), constraints)
    problem.solve(solver="CLARABEL")
    assert problem.status == "optimal"
    return problem.value


@pytest.mark.parametrize("seed", range(8))
def test_round_trip_of_random_sdps(tmp_path, seed):
    c, sizes, matrices = _random_sdp(seed)
    original = SdpaProblem.from_blocks(c, sizes, matrices)
    path = write_sdpa(original, tmp_path / f"random{seed}.dat-s", comment=f"seed {seed}")
    read = read_sdpa(path)
    assert read.same_data(original)
    for i in range(len(c) + 1):
        for b in range(len(sizes)):
            np.testing.assert_array_equal(read.dense_matrix(i, b), matrices[i][b])
    expected = _direct_optimum(c, sizes, matrices)
    primal, _x = sdpa_to_cvxpy(read)
    primal.solve(solver="CLARABEL")
    dual, _Y = sdpa_dual_to_cvxpy(read)
    dual.solve(solver="CLARABEL")
    scale = max(1.0, abs(expected))
    assert primal.status == dual.status == "optimal"
    assert abs(primal.value - expected) <= 1e-6 * scale
    assert abs(dual.value - expected) <= 1e-6 * scale


# The example of the SDPA format's description, with a diagonal third block added:
#   block 1: diag(x1 - 1, x1 + x2 - 2) >= 0
#   block 2: [[5 x2 - 3, 2 x2], [2 x2, 6 x2 - 4]] >= 0: determinant 2 (13 x2^2 - 19 x2 + 6)
#            with roots 6/13 and 1, diagonal >= 0 needs x2 >= 2/3, so x2 >= 1
#   block 3 (diagonal): x1 >= 0.5, x2 >= 1.5
# min 10 x1 + 20 x2: x2 = 1.5, x1 = max(1, 2 - x2, 0.5) = 1, optimum 40.
HAND_CHECKED = '''"a hand-checkable SDP, optimum 40 at x = (1, 1.5)
* a second comment line
2 =mdim
3 =nblocks
{2, 2, -2}
10.0 20.0
0 1 1 1 1.0
0 1 2 2 2.0
0 2 1 1 3.0
0 2 2 2 4.0
0 3 1 1 0.5
0 3 2 2 1.5
1 1 1 1 1.0
1 1 2 2 1.0
1 3 1 1 1
2 1 2 2 1.0
2 2 1 1 5.0
2 2 1 2 2.0
2 2 2 2 6.0
2 3 2 2 1
'''


@pytest.mark.parametrize("backend", ["clarabel", "ipm"])
def test_hand_checked_sdp_has_its_analytic_optimum(backend):
    data = parse_sdpa(HAND_CHECKED, "hand.dat-s")
    assert data.block_sizes == (2, 2, -2) and data.m == 2
    problem, x = sdpa_to_cvxpy(data)
    report = solve_with_backend(problem, backend)
    assert report.status.value == "optimal"
    assert abs(problem.value - 40.0) <= 1e-6 * 40.0
    np.testing.assert_allclose(x.value, [1.0, 1.5], atol=1e-5)
    assert data.min_eigenvalue([1.0, 1.5]) == 0.0  # x2 >= 1.5 and x1 >= 1 active
    assert data.min_eigenvalue([1.0, 1.4]) == pytest.approx(-0.1)
    assert parse_sdpa(format_sdpa(data)).same_data(data)


def test_lower_triangle_entry_is_mirrored():
    lower = HAND_CHECKED.replace("2 2 1 2 2.0", "2 2 2 1 2.0")
    assert parse_sdpa(lower).same_data(parse_sdpa(HAND_CHECKED))


def _replace_line(number, new):
    lines = HAND_CHECKED.splitlines()
    lines[number - 1] = new
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("text, line, fragment", [
    ("", 1, "file ends before the number of constraint matrices"),
    (_replace_line(3, "two =mdim"), 3, "m must be an integer, got 'two'"),
    (_replace_line(3, "0"), 3, "must be a positive integer"),
    (_replace_line(3, "2.5 =mdim"), 3, "m must be an integer, got '2.5'"),
    (_replace_line(5, "{2, 0, -2}"), 5, "block size 2 is 0"),
    (_replace_line(5, "{2, 2.5, -2}"), 5, "a block size must be an integer"),
    (_replace_line(5, "{2, 2, -2, 4}"), 5, "4 block sizes where 3 are declared"),
    (_replace_line(6, "10.0 20.0 30.0"), 6, "3 entries of the objective c where 2"),
    (_replace_line(6, "10.0 abc"), 6, "an entry of c must be a number"),
    (_replace_line(7, "0 1 1 1"), 7, "needs 5 fields"),
    (_replace_line(7, "3 1 1 1 1.0"), 7, "matno 3 outside 0..2"),
    (_replace_line(7, "0 4 1 1 1.0"), 7, "blkno 4 outside 1..3"),
    (_replace_line(7, "0 1 3 1 1.0"), 7, "position (3, 1) outside block 1 of size 2"),
    (_replace_line(7, "0 3 1 2 1.0"), 7, "off-diagonal position (1, 2) in diagonal block 3"),
    (_replace_line(7, "0 1 1 1 nan"), 7, "must be finite"),
    (_replace_line(7, "0 1 1 1 1.0x"), 7, "the value must be a number"),
    (_replace_line(7, "0 1.0 1 1 1.0"), 7, "blkno must be an integer"),
    (_replace_line(8, "0 1 1 1 2.0"), 8, "given again (first on line 7)"),
    (_replace_line(8, '"late comment'), 8, "a comment after the data begins"),
    ('"only a comment\n2\n3\n{2, 2,\n', 5, "file ends after 2 of the 3 block sizes"),
])
def test_malformed_files_are_rejected_naming_file_and_line(tmp_path, text, line, fragment):
    path = tmp_path / "bad.dat-s"
    path.write_text(text)
    with pytest.raises(SdpaFormatError) as caught:
        read_sdpa(path)
    message = str(caught.value)
    assert message.startswith(f"{path}:{line}: "), message
    assert fragment in message and "\n" not in message


def test_header_text_after_the_number_is_ignored():
    glued = _replace_line(3, "2=mdim").replace("3 =nblocks", "3 blocks follow")
    assert parse_sdpa(glued).same_data(parse_sdpa(HAND_CHECKED))


def test_objective_may_wrap_across_lines():
    wrapped = _replace_line(6, "10.0\n20.0")
    assert parse_sdpa(wrapped).same_data(parse_sdpa(HAND_CHECKED))


def test_writer_is_atomic_and_leaves_no_temporary(tmp_path):
    data = parse_sdpa(HAND_CHECKED)
    target = tmp_path / "out.dat-s"
    write_sdpa(data, target)
    write_sdpa(data, target)  # replaces
    assert [p.name for p in tmp_path.iterdir()] == ["out.dat-s"]
    assert read_sdpa(target).same_data(data)


def test_separators_are_ignored_in_sizes_and_objective():
    punctuated = _replace_line(5, "(2, 2, -2)").replace("10.0 20.0", "{10.0, 20.0}")
    assert parse_sdpa(punctuated).same_data(parse_sdpa(HAND_CHECKED))


@pytest.mark.parametrize("c, sizes, matrices, fragment", [
    ([1.0], (2,), [[np.eye(2)], [np.eye(2)], [np.eye(2)]], "3 matrices for m = 1"),
    ([1.0], (2,), [[np.eye(2)], [np.array([[0.0, 1.0], [0.0, 0.0]])]], "not a symmetric"),
    ([1.0], (-2,), [[np.eye(2)], [np.ones((2, 2))]], "declared diagonal"),
])
def test_from_blocks_refuses_inconsistent_data(c, sizes, matrices, fragment):
    with pytest.raises(ValueError, match=fragment):
        SdpaProblem.from_blocks(c, sizes, matrices)
