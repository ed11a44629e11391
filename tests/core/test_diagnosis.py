"""The pre-flight diagnosis (tcscframe.analysis.diagnosis) on block-diagonal normal models.

For a normal 2 x 2 block ``[[sigma, omega], [-omega, sigma]]`` the right and left eigenvectors
are ``(1, +-j) / sqrt 2``, so with the input ``b`` and the output ``c`` on the block's first
state the normalised PBH measures are ``|b| / (sqrt 2 |B|)`` and ``|c| / (sqrt 2 |C|)`` and
the residue ``|c b| / 2`` (Hautus 1969; Pagola, Perez-Arriaga & Verghese 1989); a diagonal
model's measures are the entries of ``B`` and ``C`` over their norms. The stage-1 rule is the
module's documented one: ``zeta_1 = max(zeta_0, min(zeta_0 + boost, zeta_k + boost rho_k /
(1 - rho_k)))`` over the modes that must move, ``rho_k`` their controllability relative to the
best-controllable one.
"""

import time

import numpy as np
import pytest
import scipy.linalg

from tcscframe.analysis.diagnosis import (STRUCTURAL_TOLERANCE, ModeDiagnosis, PreflightReport,
                                          diagnose, modal_measures)
from tcscframe.types import LinearModel, Specification, damping_ratio

SQRT2 = np.sqrt(2.0)


def _block(zeta, omega):
    sigma, wd = -zeta * omega, omega * np.sqrt(1 - zeta ** 2)
    return np.array([[sigma, wd], [-wd, sigma]])


def _model(b, c, zetas=(0.02, 0.04), omegas=(2.0, 5.0), real_pole=-3.0, name="v"):
    """Two oscillators and a real pole; input ``b`` and output ``c`` (one entry per mode) on
    each oscillator's first state and on the real pole."""
    A = np.zeros((5, 5))
    A[:2, :2], A[2:4, 2:4] = _block(zetas[0], omegas[0]), _block(zetas[1], omegas[1])
    A[4, 4] = real_pole
    B = np.array([[b[0]], [0.0], [b[1]], [0.0], [b[2]]])
    C = np.array([[c[0], 0.0, c[1], 0.0, c[2]]])
    names = ("m1.a", "m1.b", "m2.a", "m2.b", "r")
    return LinearModel(A, B, C, name=name, state_names=names)


def test_modal_measures_of_a_diagonal_model_are_the_normalised_entries():
    A, B, C = np.diag([-1.0, -2.0, -3.0]), np.array([[1.0], [0.0], [2.0]]), \
        np.array([[0.0, 3.0, 4.0]])
    eigenvalues, ctrb, obsv, residue, participation = modal_measures(A, B, C)
    order = np.argsort(-eigenvalues.real)
    np.testing.assert_allclose(eigenvalues[order].real, [-1.0, -2.0, -3.0])
    np.testing.assert_allclose(ctrb[order], np.array([1.0, 0.0, 2.0]) / np.sqrt(5.0),
                               atol=1e-15)
    np.testing.assert_allclose(obsv[order], np.array([0.0, 3.0, 4.0]) / 5.0, atol=1e-15)
    np.testing.assert_allclose(residue[order], [0.0, 0.0, 8.0], atol=1e-14)
    np.testing.assert_allclose(participation[:, order], np.eye(3), atol=1e-15)
    # the residue is the largest over the input-output pairs, and independent of the scale
    # of the eigenvectors (divided by |w^H v|)
    B2 = np.array([[1.0, -5.0], [0.0, 0.0], [2.0, 0.5]])
    C2 = np.array([[0.0, 3.0, 4.0], [1.0, 0.0, -1.0]])
    _, ctrb2, obsv2, residue2, _ = modal_measures(A, B2, C2)
    np.testing.assert_allclose(residue2[order], [5.0, 0.0, 8.0], atol=1e-14)
    np.testing.assert_allclose(ctrb2[order], np.array([np.sqrt(26.0), 0.0, np.sqrt(4.25)])
                               / np.linalg.norm(B2), atol=1e-15)
    np.testing.assert_allclose(obsv2[order], np.array([1.0, 3.0, np.sqrt(17.0)])
                               / np.linalg.norm(C2), atol=1e-15)


def test_modal_measures_of_an_oscillator_block():
    b, c = 0.6, -1.5
    A = _block(0.1, 3.0)
    eigenvalues, ctrb, obsv, residue, participation = modal_measures(
        A, np.array([[b], [0.0]]), np.array([[c, 0.0]]))
    np.testing.assert_allclose(ctrb, 1 / SQRT2, rtol=1e-12)
    np.testing.assert_allclose(obsv, 1 / SQRT2, rtol=1e-12)
    np.testing.assert_allclose(residue, abs(b * c) / 2, rtol=1e-12)
    np.testing.assert_allclose(participation, 0.5, rtol=1e-12)
    # a zero input: no division by zero, every mode uncontrollable
    _, zero, _, zero_residue, _ = modal_measures(A, np.zeros((2, 1)), np.array([[c, 0.0]]))
    assert np.all(zero == 0) and np.all(zero_residue == 0)


def test_the_measures_and_the_modes_outside_each_stage():
    b, c = (1.0, 0.2, 1.0), (1.0, 0.5, 1.0)
    model = _model(b, c)
    report = diagnose([model], Specification(0.05), balance=False)
    # the two oscillators lie outside both regions, the real pole (damping 1) in both
    assert len(report.modes) == 2
    low, high = sorted(report.modes, key=lambda m: m.frequency_hz)
    np.testing.assert_allclose([low.damping_ratio, high.damping_ratio], [0.02, 0.04],
                               rtol=1e-12)
    assert low.frequency_hz == pytest.approx(2.0 * np.sqrt(1 - 0.02 ** 2) / (2 * np.pi))
    assert low.eigenvalue.imag > 0 and low.eigenvalue.real == pytest.approx(-0.04)
    norm_b, norm_c = np.linalg.norm(b), np.linalg.norm(c)
    assert low.controllability == pytest.approx(1.0 / (SQRT2 * norm_b), rel=1e-12)
    assert high.controllability == pytest.approx(0.2 / (SQRT2 * norm_b), rel=1e-12)
    assert high.observability == pytest.approx(0.5 / (SQRT2 * norm_c), rel=1e-12)
    assert high.residue == pytest.approx(0.2 * 0.5 / 2, rel=1e-12)
    assert low.relative_controllability == pytest.approx(1.0)
    assert high.relative_controllability == pytest.approx(0.2, rel=1e-12)
    assert low.outside == high.outside == ("stage-1", "specification")
    assert set(low.dominant_states[:2]) == {"m1.a", "m1.b"} and len(low.dominant_states) == 3
    assert not low.rigid_body and not low.structurally_fixed and report.feasible_in_principle
    assert report.blocking == ()
    # between the regions: a mode at 0.07 is outside stage 1 (0.10) only
    between = diagnose([_model(b, c, zetas=(0.07, 0.2))], Specification(0.05), balance=False)
    assert [m.outside for m in between.modes] == [("stage-1",)]
    assert between.hardest_modes("specification") == ()
    assert len(between.hardest_modes("stage-1")) == 1


def test_the_stage1_rule_caps_at_the_weakly_controllable_mode():
    zeta0, boost = 0.05, 0.05
    rho = 0.2
    report = diagnose([_model((1.0, rho, 1.0), (1.0, 1.0, 1.0))], Specification(zeta0),
                      balance=False)
    cap = 0.04 + boost * rho / (1 - rho)                     # 0.0525
    assert report.stage1_cap == pytest.approx(cap, rel=1e-12)
    assert report.stage1_damping_ratio == pytest.approx(max(zeta0, min(zeta0 + boost, cap)))
    assert report.automatic is True
    assert [m.damping_ratio for m in report.capping] == pytest.approx([0.04])
    assert any("weakly controllable modes allow stage 1 about 0.0525" in a
               for a in report.advice)
    assert "(automatic, capped by 1 weakly controllable mode(s))" in report.summary()
    assert "caps stage 1: v:" in report.summary()
    # a larger boost moves the cap with it; the default (zeta_0 + boost) caps from above
    wide = diagnose([_model((1.0, 0.8, 1.0), (1.0, 1.0, 1.0))], Specification(zeta0),
                    boost=0.02, balance=False)
    assert wide.stage1_cap is None and wide.capping == ()    # 0.04 + 0.02 * 4 >= 0.07
    assert wide.stage1_damping_ratio == pytest.approx(zeta0 + 0.02)
    assert "(automatic)" in wide.summary()
    # the cap never goes below zeta_0
    weak = diagnose([_model((1.0, 0.01, 1.0), (1.0, 1.0, 1.0))], Specification(zeta0),
                    balance=False)
    assert weak.stage1_cap == pytest.approx(0.04 + boost * 0.01 / 0.99, rel=1e-12)
    assert weak.stage1_damping_ratio == zeta0
    # a damping ratio given is used as is, whatever the cap
    given = diagnose([_model((1.0, rho, 1.0), (1.0, 1.0, 1.0))], Specification(zeta0),
                     stage1_damping_ratio=0.08, balance=False)
    assert given.stage1_damping_ratio == 0.08 and given.automatic is False
    assert "(as given)" in given.summary()
    # equally controllable modes cap nothing (rho = 1)
    equal = diagnose([_model((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))], Specification(zeta0),
                     balance=False)
    assert equal.stage1_cap is None and equal.stage1_damping_ratio == pytest.approx(0.10)


def test_an_uncontrollable_mode_below_the_specification_blocks_the_design():
    report = diagnose([_model((1.0, 0.0, 1.0), (1.0, 1.0, 1.0))], Specification(0.05),
                      balance=False)
    assert not report.feasible_in_principle
    (blocking,) = report.blocking
    assert blocking.damping_ratio == pytest.approx(0.04) and blocking.controllability == 0
    assert blocking.structurally_fixed
    assert any(a.startswith("1 mode(s) below zeta_0 = 0.05 cannot be moved") for a in
               report.advice)
    assert f"PBH measure < {STRUCTURAL_TOLERANCE:g}" in " ".join(report.advice)
    assert "blocking: v:" in report.summary()
    # unobservable likewise; below stage 1 but inside the specification it does not block
    assert diagnose([_model((1.0, 1.0, 1.0), (1.0, 0.0, 1.0))], Specification(0.05),
                    balance=False).blocking
    inside = diagnose([_model((1.0, 0.0, 1.0), (1.0, 1.0, 1.0), zetas=(0.02, 0.07))],
                      Specification(0.05), balance=False)
    assert inside.blocking == () and inside.feasible_in_principle
    # hardest modes: smallest controllability (stage 1), smallest min(c, o) (specification)
    mixed = diagnose([_model((1.0, 0.3, 1.0), (0.1, 1.0, 1.0))], Specification(0.05),
                     balance=False)
    assert mixed.hardest_modes("stage-1")[0].damping_ratio == pytest.approx(0.04)
    assert mixed.hardest_modes("specification")[0].damping_ratio == pytest.approx(0.02)
    assert len(mixed.hardest_modes("stage-1", count=1)) == 1


def test_a_mode_just_above_the_structural_tolerance_is_movable():
    def mode(c, o):
        return ModeDiagnosis("v", -0.1 + 1j, 0.16, 0.1, c, o, 0.0, 1.0, (), ("specification",))
    assert mode(0.5 * STRUCTURAL_TOLERANCE, 1.0).structurally_fixed
    assert mode(1.0, 0.5 * STRUCTURAL_TOLERANCE).structurally_fixed
    assert not mode(2 * STRUCTURAL_TOLERANCE, 1.0).structurally_fixed
    assert not mode(STRUCTURAL_TOLERANCE, STRUCTURAL_TOLERANCE).structurally_fixed
    record = mode(0.5, 0.25).as_dict()
    assert record["real"] == -0.1 and record["imag"] == 1.0
    assert record["controllability"] == 0.5 and record["observability"] == 0.25
    assert record["structurally_fixed"] is False and record["rigid_body"] is False
    assert record["outside"] == ["specification"]


def test_balanced_coordinates_keep_the_eigenvalues_of_the_model():
    """The measures are taken in balanced, time-scaled coordinates; the eigenvalues come back
    in the model's time scale."""
    rng = np.random.default_rng(2)
    model = _model((1.0, 0.2, 1.0), (1.0, 0.5, 1.0))
    S = np.diag([1.0, 10.0, 0.1, 3.0, 1.0]) @ (np.eye(5) + 0.1 * rng.standard_normal((5, 5)))
    Si = np.linalg.inv(S)
    skewed = LinearModel(S @ model.A @ Si, S @ model.B, model.C @ Si, name="v",
                         state_names=model.state_names)
    report = diagnose([skewed], Specification(0.05))
    expected = np.linalg.eigvals(model.A)
    expected = np.sort_complex(expected[(expected.imag > 0)])
    np.testing.assert_allclose(np.sort_complex([m.eigenvalue for m in report.modes]),
                               expected, rtol=1e-9)
    assert report.time_s > 0
    assert report.as_dict()["modes"][0]["vertex"] == "v"


def test_the_records_and_the_advice_in_full():
    report = diagnose([_model((1.0, 0.0, 1.0), (1.0, 1.0, 1.0)),
                       _model((1.0, 0.2, 1.0), (1.0, 1.0, 1.0), name="w")],
                      Specification(0.05), balance=False)
    record = report.as_dict()
    assert set(record) == {"stage1_damping_ratio", "stage1_cap", "automatic", "time_s",
                           "modes", "capping", "blocking", "advice"}
    assert record["stage1_damping_ratio"] == report.stage1_damping_ratio
    assert record["stage1_cap"] == report.stage1_cap and record["automatic"] is True
    assert record["time_s"] == report.time_s and record["advice"] == list(report.advice)
    assert len(record["blocking"]) == 1 and len(record["capping"]) == len(report.capping)
    mode = report.blocking[0]
    assert record["blocking"][0] == {
        "vertex": "v", "real": mode.eigenvalue.real, "imag": mode.eigenvalue.imag,
        "frequency_hz": mode.frequency_hz, "damping_ratio": mode.damping_ratio,
        "controllability": 0.0, "observability": mode.observability,
        "residue": mode.residue, "relative_controllability": 0.0,
        "dominant_states": list(mode.dominant_states), "outside": ["stage-1", "specification"],
        "rigid_body": False, "structurally_fixed": True}
    assert report.advice == (
        "1 mode(s) below zeta_0 = 0.05 cannot be moved from this input and output (PBH "
        "measure < 1e-06): change the input or the output signal, or lower zeta_0 below their "
        "damping",
        f"weakly controllable modes allow stage 1 about {report.stage1_damping_ratio:.3g} "
        "rather than zeta_0 + boost: dstab-lmi retries stage 1 there when zeta_0 + boost "
        "fails (stage1_min_damping_ratio sets it by hand)")
    lines = report.summary().split("\n")
    assert lines[0] == (f"pre-flight ({report.time_s * 1e3:.1f} ms): stage-1 damping allowed "
                        f"{report.stage1_damping_ratio:.3g} (automatic, capped by "
                        f"{len(report.capping)} weakly controllable mode(s))")
    assert lines[1] == f"  blocking: {mode.describe()}"
    assert mode.describe() == (
        f"v: {mode.eigenvalue.real:.4g}{mode.eigenvalue.imag:+.4g}j "
        f"({mode.frequency_hz:.3f} Hz, damping 4.00%; controllability 0, observability "
        f"{mode.observability:.2g}; states {', '.join(mode.dominant_states)})")
    given = diagnose([_model((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))], Specification(0.05),
                     stage1_damping_ratio=0.08, balance=False)
    assert given.summary().split("\n")[0].endswith(" (as given)")
    # the hardest modes: three by default
    many = diagnose([_model((1.0, 0.5, 1.0), (1.0, 1.0, 1.0), name=f"v{k}") for k in range(3)],
                    Specification(0.05), balance=False)
    assert len(many.hardest_modes("stage-1")) == 3


def _two_machines():
    """Two machines, one synchronising spring, damping of the speed difference only:
    ``delta_i' = omega_0 omega_i``. The angles moving together (``[1, 0, 1, 0]``, ``A v = 0``)
    and a common speed (``[0, 1, 0, 1]``, ``A v = omega_0 [1, 0, 1, 0]``) are the rigid-body
    directions; the one oscillation left is ``-D/2H +- j sqrt(omega_0 K / H - (D/2H)^2)``."""
    w0, K, H, D = 2 * np.pi * 60, 1.5, 4.0, 2.0
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = w0
    A[1, 0], A[1, 2], A[3, 0], A[3, 2] = -K / (2 * H), K / (2 * H), K / (2 * H), -K / (2 * H)
    A[1, 1], A[1, 3], A[3, 1], A[3, 3] = -D / (2 * H), D / (2 * H), D / (2 * H), -D / (2 * H)
    B = np.array([[0.0], [1.0], [0.0], [0.0]])
    C = np.array([[0.0, 1.0, 0.0, -1.0]])
    return LinearModel(A, B, C, np.zeros((1, 1)), name="pair",
                       state_names=("G1.delta", "G1.omega", "G2.delta", "G2.omega"),
                       input_names=("u",), output_names=("y",), metadata={"k": 1})


def test_the_reference_mode_removal_in_relative_angles():
    from tcscframe.analysis.diagnosis import remove_reference_mode

    model = _two_machines()
    removed = remove_reference_mode([model], reference_state="G2.delta")
    (reduced,) = removed.models
    assert removed.reference_states == ("G2.delta", "G1.omega")
    assert removed.reference_state == "G2.delta"
    assert removed.kinds == ("equal-angle", "speed-drift")
    assert reduced.state_names == ("G1.delta-G2.delta", "G2.omega-G1.omega")
    assert reduced.n_states == 2 and reduced.name == "pair"
    assert reduced.input_names == ("u",) and reduced.output_names == ("y",)
    np.testing.assert_array_equal(reduced.D, model.D)
    assert reduced.metadata["k"] == 1
    assert reduced.metadata["rigid_body_removed"] == ["equal-angle", "speed-drift"]
    assert removed.directions.shape == (4, 2)
    np.testing.assert_allclose(removed.direction[[1, 3]], 0.0, atol=1e-12)
    assert abs(removed.direction[0]) == pytest.approx(abs(removed.direction[2]))
    assert removed.residuals["pair"]["A"] < 1e-12 and removed.residuals["pair"]["C"] < 1e-12
    np.testing.assert_allclose(removed.P @ removed.R, np.eye(2), atol=1e-12)
    w0, K, H, D = 2 * np.pi * 60, 1.5, 4.0, 2.0
    sigma = -D / (2 * H)
    expected = sigma + 1j * np.sqrt(w0 * K / H - sigma ** 2) * np.array([-1, 1])
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(reduced.A)), expected,
                               rtol=1e-9)
    with pytest.raises(ValueError, match=r"^reference state 'G1\.omega' does not move in the "):
        remove_reference_mode([model], reference_state="G1.omega")


def test_modal_measures_of_a_non_normal_model_against_numpy_eigenvectors():
    """``A = [[-1, 5], [0, -2]]``: the left eigenvectors (numpy's, of ``A^T``) are not
    orthogonal to each other, so each measure is normalised by its own eigenvector's norm."""
    A = np.array([[-1.0, 5.0], [0.0, -2.0]])
    B, C = np.array([[1.0], [1.0]]), np.array([[1.0, 0.0]])
    eigenvalues, ctrb, obsv, residue, _ = modal_measures(A, B, C)
    right_values, right = np.linalg.eig(A)
    left_values, left = np.linalg.eig(A.T)
    for k, lam in enumerate(eigenvalues):
        v = right[:, np.argmin(np.abs(right_values - lam))]
        w = left[:, np.argmin(np.abs(left_values - lam))]
        assert ctrb[k] == pytest.approx(abs(w @ B[:, 0]) / (np.linalg.norm(w) * np.sqrt(2)))
        assert obsv[k] == pytest.approx(abs(C[0] @ v) / np.linalg.norm(v))
        assert residue[k] == pytest.approx(abs(C[0] @ v) * abs(w @ B[:, 0]) / abs(w @ v))


def test_a_model_inside_every_region_has_nothing_to_report():
    report = diagnose([_model((1.0, 1.0, 1.0), (1.0, 1.0, 1.0), zetas=(0.3, 0.4))],
                      Specification(0.05), balance=False)
    assert report.modes == () and report.blocking == () and report.capping == ()
    assert report.stage1_cap is None and report.stage1_damping_ratio == pytest.approx(0.10)
    assert report.advice == () and report.feasible_in_principle


def test_the_residue_is_in_the_model_units_whatever_the_balancing():
    """The residue of the pair ``(y_i, u_j)`` on a normal block is ``|c_i b_j| / 2`` in the
    model's units (Pagola et al. 1989). Two inputs and two outputs of very different sizes:
    the balancing scales each signal, and the largest pair in model units (``y_2``, ``u_1``:
    ``50 * 40 / 2``) is not the largest in the scaled signals, where every column of ``B``
    and row of ``C`` has unit norm."""
    A = np.zeros((5, 5))
    A[:2, :2], A[2:4, 2:4], A[4, 4] = _block(0.02, 2.0), _block(0.3, 5.0), -3.0
    B = np.zeros((5, 2))
    B[0], B[2], B[4] = (40.0, 0.01), (1.0, 0.02), (1.0, 0.01)
    C = np.zeros((2, 5))
    C[:, 0], C[:, 2], C[:, 4] = (0.1, 50.0), (1.0, 1.0), (1.0, 1.0)
    model = LinearModel(A, B, C, name="v")
    expected = np.max(np.abs(np.outer(C[:, 0], B[0]))) / 2           # 1000
    for balance in (False, True):
        (mode,) = diagnose([model], Specification(0.05), balance=balance).modes
        assert mode.damping_ratio == pytest.approx(0.02)
        assert mode.residue == pytest.approx(expected, rel=1e-9), balance
    # the scaled model (B_s = B Su, C_s = Sy^-1 C) and its scales give the original residue
    Su, Sy = np.array([2.0, 0.5]), np.array([4.0, 0.25])
    _, _, _, scaled, _ = modal_measures(A, B * Su, C / Sy[:, None], Su, Sy)
    _, _, _, original, _ = modal_measures(A, B, C)
    np.testing.assert_allclose(scaled, original, rtol=1e-12)


def test_the_rigid_body_mode_of_two_machines_is_reported_as_such():
    """The equal-angle / speed-drift Jordan pair of ``_two_machines`` (at the origin) lies
    outside every sector; the speed-difference output does not see it, so it blocks, and it
    is described and advised as a rigid-body mode, never as a hardest mode."""
    started = time.perf_counter()
    report = diagnose([_two_machines()], Specification(0.05), balance=False)
    elapsed = time.perf_counter() - started
    assert 0 < report.time_s <= elapsed
    rigid = [m for m in report.modes if m.rigid_body]
    swing = [m for m in report.modes if not m.rigid_body]
    assert len(rigid) == 1 and abs(rigid[0].eigenvalue) < 1e-6
    assert rigid[0].outside == ("stage-1", "specification")
    assert rigid[0].observability < STRUCTURAL_TOLERANCE and rigid[0] in report.blocking
    assert rigid[0].describe().startswith("rigid-body/reference-angle mode pair: ")
    assert not swing[0].describe().startswith("rigid")
    assert report.hardest_modes("specification") == tuple(swing)
    assert report.advice == (
        "a rigid-body / reference mode (equal-angle or speed-drift direction, recognised from "
        "the model's structure) lies outside every sector: the uncertainty sets remove it "
        "(remove_reference_mode: auto, the default, when no controller moves it; true "
        "always), or give the model in relative angles",)


def test_participation_of_a_non_normal_model_sums_to_one_per_mode():
    """Perez-Arriaga et al. (1982): ``p_ki = |w_ki v_ki| / sum_k |w_ki v_ki|``, computed here
    from numpy's eigenvectors; with unit eigenvectors of a non-normal ``A`` the unnormalised
    sums are below 1 (Cauchy-Schwarz), so the normalisation shows."""
    A = np.array([[-1.0, 5.0, 0.0], [0.5, -2.0, 3.0], [0.2, 0.0, -4.0]])
    B, C = np.ones((3, 1)), np.ones((1, 3))
    eigenvalues, *_, participation = modal_measures(A, B, C)
    right_values, right = np.linalg.eig(A)
    left_values, left = np.linalg.eig(A.T)
    for k, lam in enumerate(eigenvalues):
        v = right[:, np.argmin(np.abs(right_values - lam))]
        w = left[:, np.argmin(np.abs(left_values - lam))]
        products = np.abs(w * v)
        assert products.sum() < 0.99
        np.testing.assert_allclose(participation[:, k], products / products.sum(), rtol=1e-10)


def test_the_measures_are_taken_in_the_balanced_coordinates_by_default():
    """The default is the design's balanced coordinates (tcscframe.lti.scaling): on a model
    with states of very different scales the controllability is that of the balanced
    matrices, computed here with numpy, not that of the model's own."""
    from tcscframe.lti.scaling import scale_models

    S = np.diag([1.0, 100.0, 0.01, 1.0, 1.0])
    model = _model((1.0, 0.2, 1.0), (1.0, 0.5, 1.0))
    skewed = LinearModel(S @ model.A @ np.linalg.inv(S), S @ model.B,
                         model.C @ np.linalg.inv(S), name="v", state_names=model.state_names)
    _scaling, ((A, B, _C),) = scale_models([skewed])

    def controllability(A, B, lam):
        values, left = np.linalg.eig(A.T)
        w = left[:, np.argmin(np.abs(values - np.conj(lam)))]
        return abs(w.conj() @ B[:, 0]) / (np.linalg.norm(w) * np.linalg.norm(B))

    report = diagnose([skewed], Specification(0.05))
    low = min(report.modes, key=lambda m: m.frequency_hz)
    balanced = controllability(A, B, low.eigenvalue / _scaling.frequency)
    unbalanced = controllability(skewed.A, skewed.B, low.eigenvalue)
    assert abs(balanced - unbalanced) > 0.05
    assert low.controllability == pytest.approx(balanced, rel=1e-9)
    assert diagnose([skewed], Specification(0.05), balance=False).modes[0].controllability \
        == pytest.approx(unbalanced, rel=1e-9)


def test_the_stage1_rule_at_its_edges():
    # zeta_0 + boost above 0.99 is held at 0.99 (a sector needs zeta < 1)
    high = diagnose([_model((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))], Specification(0.95),
                    boost=0.1, balance=False)
    assert high.stage1_damping_ratio == pytest.approx(0.99)
    # an unstable real pole must move too: it is the best-controllable mode the others are
    # measured against (controllability 1 / |B| against 0.2 / (sqrt 2 |B|))
    model = _model((1.0, 0.2, 1.0), (1.0, 1.0, 1.0), real_pole=0.5)
    report = diagnose([model], Specification(0.05), balance=False)
    pole = next(m for m in report.modes if m.eigenvalue.imag == 0)
    assert pole.damping_ratio == pytest.approx(-1.0) and pole.relative_controllability == 1.0
    weak = max(report.modes, key=lambda m: m.frequency_hz)
    assert weak.relative_controllability == pytest.approx(0.2 / SQRT2, rel=1e-12)
    # a stage-1 ratio given below zeta_0: modes between the two only miss the specification,
    # so nothing caps stage 1 and, with no mode stage 1 must move, each mode is measured
    # against 1 (the measure's upper bound)
    given = diagnose([_model((1.0, 0.2, 1.0), (1.0, 1.0, 1.0))], Specification(0.05),
                     stage1_damping_ratio=0.01, balance=False)
    assert [m.outside for m in given.modes] == [("specification",)] * 2
    assert given.stage1_cap is None and given.capping == ()
    for mode in given.modes:
        assert mode.relative_controllability == mode.controllability
    # a mode exactly at the stage-1 level lies on the sector's edge: inside (zeta >= zeta_1)
    A = np.array([[-0.1, 1.0], [-1.0, -0.1]])
    edge = float(damping_ratio(scipy.linalg.eigvals(A))[0])
    edge_model = LinearModel(A, np.ones((2, 1)), np.ones((1, 2)), name="e")
    on_edge = diagnose([edge_model], Specification(0.05), stage1_damping_ratio=edge,
                       balance=False)
    assert on_edge.modes == ()
    below_spec = diagnose([edge_model], Specification(0.2), stage1_damping_ratio=edge,
                          balance=False)
    assert [m.outside for m in below_spec.modes] == [("specification",)]
    # at most five capping modes, the lowest caps first
    many = diagnose([_model((1.0, 0.1 + 0.01 * k, 1.0), (1.0, 1.0, 1.0), name=f"v{k}")
                     for k in range(7)], Specification(0.05), balance=False)
    assert [m.vertex for m in many.capping] == [f"v{k}" for k in range(5)]


def test_a_summary_quotes_its_time_in_milliseconds():
    report = PreflightReport((), 0.1, None, time_s=2.0)
    assert report.summary() == "pre-flight (2000.0 ms): stage-1 damping allowed 0.1 (automatic)"


def test_the_reference_rows_by_gaussian_elimination():
    """``V``'s second column, reduced by the first at the first's reference row (0), has its
    largest entry in row 1: the references 0 and 1 make ``V[refs]`` invertible, where the
    second column's own largest entry (row 0 again) would not."""
    from tcscframe.analysis.diagnosis import _reference_rows

    V = np.array([[2.0, 1.0], [0.0, 0.1], [1.0, 0.5], [0.0, 0.0]])
    assert _reference_rows(V, ["a", "b", "c", "d"], None) == [0, 1]
    assert _reference_rows(V, ["a", "b", "c", "d"], "c") == [2, 1]
    np.testing.assert_array_equal(V[:, 1], [1.0, 0.1, 0.5, 0.0])    # the input is kept
    # the reduced second column [0, 0.5, 0] has its pivot where the first is not zero
    assert _reference_rows(np.array([[2.0, 1.0], [1.0, 1.0], [0.0, 0.0]]), None, None) == \
        [0, 1]


def test_relative_state_names():
    from tcscframe.analysis.diagnosis import _relative_name

    assert _relative_name("x", [1.0, 0.0], ["a", "b"]) == "x-a"
    assert _relative_name("x", [0.5, 2.0], ["a", "b"]) == "x-0.5*a-2*b"
    assert _relative_name("x", [1.0 + 1e-7, 1e-10], ["a", "b"]) == "x-a"
    assert _relative_name("x", [1e-9], ["a"]) == "x-1e-09*a"       # 1e-9 is not below 1e-9


def test_the_reference_mode_of_a_model_without_machine_structure_is_its_null_vector():
    """No machine states: the direction removed is the null vector of ``A`` (``[1, 0]``), the
    state ``p`` is the reference, and ``q`` keeps its eigenvalue -1."""
    from tcscframe.analysis.diagnosis import remove_reference_mode

    model = LinearModel([[0.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[0.0, 1.0]], [[0.3]],
                        state_names=("p", "q"), name="m")
    removed = remove_reference_mode([model, model])
    assert removed.kinds == ("null-space",) and removed.reference_states == ("p",)
    np.testing.assert_allclose(np.abs(removed.directions[:, 0]), [1.0, 0.0], atol=1e-12)
    (reduced, _) = removed.models
    np.testing.assert_allclose(reduced.A, [[-1.0]], atol=1e-12)
    assert reduced.state_names == ("q",)
    np.testing.assert_array_equal(reduced.D, [[0.3]])
    assert removed.residuals["m"] == {"A": pytest.approx(0.0, abs=1e-15),
                                      "C": pytest.approx(0.0, abs=1e-15)}


def test_the_residuals_say_how_much_of_the_output_sees_the_directions():
    """An output on G1's angle, scaled by 0.1, sees the equal-angle direction: with ``Q`` the
    orthonormal basis of the two directions ``|C Q| / |C| = 1 / sqrt 2`` whatever the scale."""
    from tcscframe.analysis.diagnosis import remove_reference_mode

    model = _two_machines()
    seen = LinearModel(model.A, model.B, [[0.1, 0.0, 0.0, 0.0]], name="pair",
                       state_names=model.state_names)
    removed = remove_reference_mode([seen])
    assert removed.residuals["pair"]["C"] == pytest.approx(1 / SQRT2, rel=1e-9)
    with pytest.raises(ValueError, match=r"^reference state 'G1\.omega' does not move in the "
                                         r"equal-angle direction$"):
        remove_reference_mode([model], reference_state="G1.omega")


def test_the_residual_of_a_direction_not_invariant_at_a_vertex():
    """The mean of ``[[0, 0.1], [+-0.01, -0.1]]`` has the null vector ``[1, 0]``, which each
    vertex maps to ``[0, +-0.01]``: ``|A_i v - v (v^T A_i v)| / |A_i|_F = 0.01 / |A_i|_F``."""
    from tcscframe.analysis.diagnosis import remove_reference_mode

    vertices = [LinearModel([[0.0, 0.1], [s, -0.1]], [[0.0], [1.0]], [[0.0, 1.0]],
                            state_names=("p", "q"), name=f"v{k}")
                for k, s in enumerate((0.01, -0.01))]
    removed = remove_reference_mode(vertices)
    for vertex in vertices:
        expected = 0.01 / np.linalg.norm(vertex.A)                   # 0.0705
        assert removed.residuals[vertex.name]["A"] == pytest.approx(expected, rel=1e-9)


def test_without_a_structural_direction_the_smallest_singular_direction_is_removed():
    """``[[-1e-6, 1, 0], [0, -1, 0], [0, 0, -2]]``, no state names: no eigenvalue is
    numerically zero (1e-6 is far above round-off), so no rigid-body mode is recognised and
    the direction removed is the mean ``A``'s right singular vector of its smallest singular
    value: ``|A v|`` is that value, the square root of the smallest eigenvalue of ``A^T A``."""
    from tcscframe.analysis.diagnosis import remove_reference_mode
    from tcscframe.analysis.rigid_body import rigid_body_modes

    A = np.array([[-1e-6, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -2.0]])
    model = LinearModel(A, [[0.0], [1.0], [1.0]], [[0.0, 1.0, 1.0]])
    assert not rigid_body_modes(model)
    removed = remove_reference_mode([model])
    assert removed.kinds == ("null-space",)
    (v,) = removed.directions.T
    assert np.linalg.norm(v) == pytest.approx(1.0)
    assert np.linalg.norm(A @ v) == pytest.approx(np.sqrt(np.linalg.eigvalsh(A.T @ A)[0]),
                                                  rel=1e-6)
