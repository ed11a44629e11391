"""Siting (tcscframe.analysis.siting) on analytic modal-form models: known best sites, the
greedy cover, invariances that must hold."""

from __future__ import annotations

import numpy as np
import pytest

from tcscframe.analysis.siting import modal_site_measures, propose_sites, rank_sites
from tcscframe.analysis.targets import ModeSelector
from tcscframe.types import LinearModel

MODES_HZ = (0.5, 1.2)
ZETA = 0.02


def _block(hz, zeta=ZETA):
    omega = 2 * np.pi * hz
    sigma = -zeta * omega / np.sqrt(1 - zeta ** 2)
    return np.array([[sigma, omega], [-omega, sigma]])


def modal_plant(B, C, name="base", scale=1.0, T=None):
    """Two oscillatory modes in real modal form (states x1, x2: mode 1; x3, x4: mode 2) and
    a fast real mode (x5); ``T``: a change of state coordinates ``x = T z``."""
    A = np.zeros((5, 5))
    A[:2, :2] = _block(MODES_HZ[0] * scale)
    A[2:4, 2:4] = _block(MODES_HZ[1] * scale)
    A[4, 4] = -20.0
    B, C = np.asarray(B, float), np.asarray(C, float)
    if T is not None:
        Ti = np.linalg.inv(T)
        A, B, C = Ti @ A @ T, Ti @ B, C @ T
    return LinearModel(A, B, C, np.zeros((C.shape[0], B.shape[1])), name=name,
                       state_names=tuple(f"x{k}" for k in range(1, 6)),
                       input_names=tuple(f"dev{k}.u" for k in range(1, B.shape[1] + 1)),
                       output_names=tuple(f"dev{k}.y" for k in range(1, C.shape[0] + 1)))


# columns: dev1 acts on mode 1, dev2 on mode 2, dev3 a little on both; every device senses
# the same modes it acts on (C = B^T), and all act on the fast state alike
B = np.array([[1.0, 0.0, 0.2],
              [0.2, 0.01, 0.1],
              [0.01, 1.0, 0.2],
              [0.0, 0.3, 0.1],
              [0.5, 0.5, 0.5]])
C = B.T.copy()


def _analytic_controllability(b, block):
    """Modal form: ``w^H = [1, -i] / sqrt 2`` on the mode's block, so ``|w^H b| / (|w| |b|)
    = |b_block| / (sqrt 2 |b|)``."""
    return np.linalg.norm(b[block]) / (np.sqrt(2) * np.linalg.norm(b))


def test_the_measures_match_the_modal_form_formulas():
    model = modal_plant(B, C)
    lam = np.linalg.eigvals(model.A)
    modes = sorted((l for l in lam if l.imag > 0), key=lambda l: l.imag)
    ctrb, obsv, residues, found = modal_site_measures(model, modes)
    np.testing.assert_allclose(found, modes)
    for k, block in enumerate((slice(0, 2), slice(2, 4))):
        for i in range(3):
            assert ctrb[k, i] == pytest.approx(_analytic_controllability(B[:, i], block))
            assert obsv[k, i] == pytest.approx(_analytic_controllability(C[i], block))
            # residue c v w^H b / (w^H v) with v = [1, i] / sqrt 2, w^H = [1, -i] / sqrt 2
            b, c = B[block, i], C[i, block]
            expected = (c[0] + 1j * c[1]) * (b[0] - 1j * b[1]) / 2
            for j in range(3):
                cj = C[j, block]
                assert residues[k, j, i] == pytest.approx(
                    (cj[0] + 1j * cj[1]) * (b[0] - 1j * b[1]) / 2)
            assert residues[k, i, i] == pytest.approx(expected)


def test_the_best_actuator_by_construction_ranks_first_and_the_cover_reaches_every_mode():
    models = [modal_plant(B, C, "base"), modal_plant(B, C, "stressed", scale=0.9)]
    result = rank_sites(models, max_damping=0.05)
    assert [round(m.frequency_hz, 2) for m in result.modes] == [0.5, 1.2]
    first, second = (result.ranking(m.label) for m in result.modes)
    assert first[0].site == ("dev1.u", "dev1.y")
    assert second[0].site == ("dev2.u", "dev2.y")
    assert len(first) == 3                 # local pairing: one site per device
    # a strict reach needs both specialists; a lax one lets dev3 reach both modes alone
    assert set(result.proposed) == {("dev1.u", "dev1.y"), ("dev2.u", "dev2.y")}
    lax = propose_sites(result.measures, [m.label for m in result.modes], reach_fraction=0.1)
    assert lax == ((("dev3.u", "dev3.y"),), ())
    assert not result.unreachable


def test_several_sites_per_mode_cover_each_mode_by_as_many_sites_as_reach_it():
    """With a lax reach dev3 alone reaches both modes; asked for two sites per mode the cover
    adds the two specialists (each mode then has both sites that reach it), and asked for
    three it cannot do more than the two that reach each mode."""
    result = rank_sites([modal_plant(B, C)], max_damping=0.05)
    labels = [m.label for m in result.modes]
    for k in (2, 3):
        proposed, unreachable = propose_sites(result.measures, labels, reach_fraction=0.1,
                                              sites_per_mode=k)
        assert proposed[0] == ("dev3.u", "dev3.y") and unreachable == ()
        assert set(proposed) == {("dev1.u", "dev1.y"), ("dev2.u", "dev2.y"),
                                 ("dev3.u", "dev3.y")} and len(proposed) == 3
    assert propose_sites(result.measures, labels, reach_fraction=0.1, sites_per_mode=1) == \
        ((("dev3.u", "dev3.y"),), ())
    wide = rank_sites([modal_plant(B, C)], reach_fraction=0.1, sites_per_mode=2)
    assert wide.sites_per_mode == 2 and len(wide.proposed) == 3
    assert "up to 2 per mode" in wide.table()
    with pytest.raises(ValueError, match="sites_per_mode"):
        propose_sites(result.measures, labels, sites_per_mode=0)


def test_a_mode_no_candidate_reaches_is_reported_and_the_rest_is_covered():
    blind = B.copy()
    blind[2:4, :] = 0.0                    # nothing acts on mode 2
    result = rank_sites([modal_plant(blind, C)])
    assert result.unreachable == (result.modes[1].label,)
    assert result.proposed == (("dev1.u", "dev1.y"),)
    assert "reached by no candidate" in result.table()


def test_the_ranking_is_invariant_to_scaling_an_input_and_the_residue_scales_with_it():
    base = rank_sites([modal_plant(B, C)], pairing="all")
    scaled_B = B.copy()
    scaled_B[:, 0] *= 1e3
    scaled = rank_sites([modal_plant(scaled_B, C)], pairing="all")
    for mode in base.modes:
        a, b = base.ranking(mode.label), scaled.ranking(mode.label)
        assert [m.site for m in a] == [m.site for m in b]
        for x, y in zip(a, b):
            assert y.joint == pytest.approx(x.joint)
            factor = 1e3 if x.input == "dev1.u" else 1.0
            assert y.residue == pytest.approx(factor * x.residue)


def test_the_residue_does_not_depend_on_the_state_coordinates():
    rng = np.random.default_rng(1)
    T = np.eye(5) + 0.5 * rng.standard_normal((5, 5))
    modal = rank_sites([modal_plant(B, C)], pairing="all")
    other = rank_sites([modal_plant(B, C, T=T)], pairing="all")
    for x, y in zip(modal.measures, other.measures):
        assert (x.mode, x.site) == (y.mode, y.site)
        assert y.residue == pytest.approx(x.residue, rel=1e-8)


def test_the_worst_case_is_over_every_operating_point():
    """At the second point dev1 loses its hold on mode 1: the worst case is that point's."""
    weak = B.copy()
    weak[:2, 0] *= 1e-2
    models = [modal_plant(B, C, "base"), modal_plant(weak, C, "weak")]
    result = rank_sites(models)
    mode1 = result.ranking(result.modes[0].label)
    dev1 = next(m for m in mode1 if m.input == "dev1.u")
    assert dev1.worst_point == "weak"
    alone = rank_sites([models[1]]).ranking(result.modes[0].label)
    assert dev1.joint == pytest.approx(next(m for m in alone if m.input == "dev1.u").joint)


def test_selectors_choose_the_targets_and_bad_pairings_are_refused():
    result = rank_sites([modal_plant(B, C)], [ModeSelector(band_hz=(1.0, 2.0))])
    assert [round(m.frequency_hz, 2) for m in result.modes] == [1.2]
    nothing = rank_sites([modal_plant(B, C)], max_damping=0.01)
    assert nothing.modes == () and nothing.proposed == ()
    lonely = modal_plant(B, C).replace(output_names=("a.y", "b.y", "c.y"))
    with pytest.raises(ValueError, match="pairing 'local'"):
        rank_sites([lonely])
