"""The mode tables of tcscframe.analysis.modal on systems whose modes are known in closed form.

A block-diagonal ``A`` of 2 x 2 oscillators ``[[0, 1], [-w^2, -2 zeta w]]`` has the poles
``-zeta w +- j w sqrt(1 - zeta^2)`` and participation confined to its own block (each state
half of its mode, Perez-Arriaga et al. 1982: ``p_ki = w_ik v_ki`` sums to 1 over the block and
the two entries of an oscillator's mode are complex conjugates of equal modulus).
The classification thresholds are checked on hand-made speed shapes at their boundaries
(Klein, Rogers & Kundur 1991: coherence and area share).
"""

import numpy as np
import pytest

from tcscframe.analysis.modal import (ModeRecord, classify_mode, electromechanical_modes,
                                      modal_analysis, mode_records, oscillatory_modes)
from tcscframe.types import LinearModel

TWO_PI = 2 * np.pi


def _oscillator_block(natural, zeta):
    return np.array([[0.0, 1.0], [-natural ** 2, -2 * zeta * natural]])


def _chain(blocks, names, metadata=None):
    """Block-diagonal model of 2 x 2 oscillators ``blocks = [(natural rad/s, zeta), ...]``."""
    n = 2 * len(blocks)
    A = np.zeros((n, n))
    for k, (natural, zeta) in enumerate(blocks):
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = _oscillator_block(natural, zeta)
    return LinearModel(A, np.zeros((n, 1)), np.zeros((1, n)), state_names=tuple(names),
                       metadata=metadata or {}, name="chain")


def _damped_hz(natural, zeta):
    return natural * np.sqrt(1 - zeta ** 2) / TWO_PI


def test_an_empty_model_has_an_empty_analysis():
    modal = modal_analysis(LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))))
    assert modal.eigenvalues.shape == (0,) and modal.participation.shape == (0, 0)
    assert modal.right_eigenvectors.shape == (0, 0) and modal.state_names == ()
    assert modal.eigenvalues.dtype == complex


def test_participation_of_an_oscillator_is_half_each_state():
    modal = modal_analysis(_chain([(3.0, 0.1)], ["a", "b"]))
    np.testing.assert_allclose(modal.participation, 0.5, atol=1e-12)
    np.testing.assert_allclose(modal.left_eigenvectors @ modal.right_eigenvectors, np.eye(2),
                               atol=1e-12)
    # a diagonal model: participation is the identity (up to the order of the eigenvalues),
    # and the left eigenvectors are scaled to w_i v_i = 1 (not only orthogonal)
    diagonal = modal_analysis(LinearModel(np.diag([-1.0, -5.0]), np.zeros((2, 1)),
                                          np.zeros((1, 2))))
    order = np.argsort(-diagonal.eigenvalues.real)
    np.testing.assert_allclose(diagonal.participation[:, order], np.eye(2), atol=1e-14)
    np.testing.assert_allclose(np.diag(diagonal.left_eigenvectors
                                       @ diagonal.right_eigenvectors), 1.0, atol=1e-14)


def test_mode_shape_is_scaled_to_its_largest_entry_and_dominant_states_are_ordered():
    """An oscillator's right eigenvector is ``[1, lambda]`` up to scale: on (speed, angle) the
    shape is ``[1, 1/lambda]`` when ``|lambda| > 1``."""
    natural, zeta = 4.0, 0.2
    modal = modal_analysis(_chain([(natural, zeta), (1.0, 0.5)], ["d1", "w1", "d2", "w2"]))
    upper = [i for i, lam in enumerate(modal.eigenvalues)
             if lam.imag > 0 and abs(abs(lam) - natural) < 1e-9][0]
    lam = modal.eigenvalues[upper]
    shape = modal.mode_shape(upper, ["w1", "d1"])
    np.testing.assert_allclose(shape, [1.0, 1.0 / lam], atol=1e-12)
    assert shape[0] == 1.0 + 0j
    # on states the mode does not reach the shape is zero and left unscaled
    np.testing.assert_allclose(modal.mode_shape(upper, ["d2", "w2"]), 0.0, atol=1e-14)
    assert modal.mode_shape(upper, []).size == 0
    dominant = modal.dominant_states(upper, count=3)
    assert len(dominant) == 3
    assert {name for name, _ in dominant[:2]} == {"d1", "w1"}
    assert dominant[0][1] == pytest.approx(0.5, abs=1e-12)
    assert dominant[2][1] == pytest.approx(0.0, abs=1e-12)
    assert len(modal.dominant_states(upper)) == 4   # default five, only four states


def test_classification_thresholds_at_their_boundaries():
    areas = {"a": "A", "b": "A", "c": "B"}
    # coherence |S_A| / M_A: 1 - 0.5 = 0.5 over 1.5 -> 1/3 < 0.5: A's machines swing apart
    assert classify_mode({"a": 1.0, "b": -0.5, "c": -0.4}, areas) == "local-A"
    # exactly at min_coherence (|S| = 0.5 M): still swinging as one
    assert classify_mode({"a": 0.75, "b": -0.25, "c": -0.5}, areas) == "inter-area"
    assert classify_mode({"a": 0.75, "b": -0.25, "c": -0.5}, areas,
                         min_coherence=0.51) == "local-A"
    # area share at min_area_share: B's magnitude exactly 0.2 M_A counts, below does not
    assert classify_mode({"a": 1.0, "b": 1.0, "c": -0.4}, areas) == "inter-area"
    assert classify_mode({"a": 1.0, "b": 1.0, "c": -0.39}, areas) == "local-A"
    assert classify_mode({"a": 1.0, "b": 1.0, "c": -0.39}, areas,
                         min_area_share=0.19) == "inter-area"
    # in phase (Re(S_B conj S_A) > 0) or in quadrature (= 0) is no opposition
    assert classify_mode({"a": 1.0, "b": 1.0, "c": 1.0}, areas) == "local-A"
    assert classify_mode({"a": 1.0, "b": 1.0, "c": 1.0j}, areas) == "local-A"
    assert classify_mode({"a": 1.0, "b": 1.0, "c": -0.1 + 1.0j}, areas) == "inter-area"
    # the dominant area is the one of the largest magnitude sum, not of one large entry
    assert classify_mode({"a": 0.6, "b": 0.6, "c": -1.0}, areas) == "inter-area"
    assert classify_mode({"a": 0.3, "b": 0.3, "c": 1.0}, areas) == "local-B"
    # with a reference area: the dominant swinging as one against it, unless it is the
    # reference itself; incoherent dominant stays local
    assert classify_mode({"a": 1.0, "b": 0.9, "c": 0.0}, areas, reference_area="B") == \
        "inter-area"
    assert classify_mode({"a": 1.0, "b": -0.9, "c": 0.0}, areas, reference_area="B") == \
        "local-A"
    assert classify_mode({"a": 0.1, "b": 0.0, "c": 1.0}, areas, reference_area="B") == \
        "local-B"


def _speed_chain(metadata_extra=None):
    """Three oscillators, speeds named: 0.3 Hz (zeta 0.05), 1.2 Hz (0.1), 5 Hz (0.02,
    outside the default band)."""
    blocks = [(TWO_PI * 0.3 / np.sqrt(1 - 0.05 ** 2), 0.05),
              (TWO_PI * 1.2 / np.sqrt(1 - 0.1 ** 2), 0.1),
              (TWO_PI * 5.0 / np.sqrt(1 - 0.02 ** 2), 0.02)]
    names = ["G1.delta", "G1.omega", "G2.delta", "G2.omega", "G3.delta", "G3.omega"]
    speeds = {"G1.omega": "area-1", "G2.omega": "area-2", "G3.omega": "area-2"}
    metadata = {"speed_states": speeds, **(metadata_extra or {})}
    return _chain(blocks, names, metadata), blocks


def test_electromechanical_modes_are_the_in_band_speed_modes_with_analytic_values():
    model, blocks = _speed_chain()
    modes = electromechanical_modes(model)
    assert [m.frequency_hz for m in modes] == pytest.approx([0.3, 1.2], rel=1e-10)
    assert [m.damping_ratio for m in modes] == pytest.approx([0.05, 0.1], rel=1e-10)
    for mode, (natural, zeta) in zip(modes, blocks):
        assert mode.imag > 0
        assert mode.real == pytest.approx(-zeta * natural, rel=1e-10)
        assert mode.imag == pytest.approx(natural * np.sqrt(1 - zeta ** 2), rel=1e-10)
        assert mode.eigenvalue == complex(mode.real, mode.imag)
        # the speed state holds half the participation of its oscillator's mode
        assert mode.speed_participation == pytest.approx(0.5, abs=1e-12)
    # each mode is one machine's: local to its area; its speed shape is 1 at 0 degrees there
    assert [m.kind for m in modes] == ["local-area-1", "local-area-2"]
    assert modes[0].speed_shape["G1.omega"] == pytest.approx((1.0, 0.0), abs=1e-12)
    assert modes[0].speed_shape["G2.omega"][0] == pytest.approx(0.0, abs=1e-12)
    assert len(modes[0].dominant) == 5 and {s for s, _ in modes[0].dominant[:2]} == \
        {"G1.delta", "G1.omega"}
    assert len(electromechanical_modes(model, dominant_count=2)[0].dominant) == 2
    # the band selects: a wider one takes the 5 Hz mode
    assert len(electromechanical_modes(model, frequency_band_hz=(0.3 - 1e-9, 1.2 + 1e-9))) \
        == 2
    assert len(electromechanical_modes(model, frequency_band_hz=(0.3 - 1e-9, 1.2 - 1e-9))) \
        == 1
    assert len(electromechanical_modes(model, frequency_band_hz=(0.31, 6.0))) == 2
    assert [m.frequency_hz for m in electromechanical_modes(
        model, frequency_band_hz=(0.0, 6.0))] == pytest.approx([0.3, 1.2, 5.0])
    # a mode the speeds barely take part in is no electromechanical mode
    assert electromechanical_modes(model, min_speed_participation=0.51) == []
    assert len(electromechanical_modes(model, min_speed_participation=0.5 - 1e-9)) == 2
    # explicit speed states override the metadata
    only_g2 = electromechanical_modes(model, speed_states={"G2.omega": "x"})
    assert [m.frequency_hz for m in only_g2] == pytest.approx([1.2])
    assert only_g2[0].kind == "local-x"


def test_the_reference_area_comes_from_the_metadata():
    """With an infinite bus in area 2, machine G1's own mode is area 1 swinging against it:
    inter-area; G2's stays local to the reference area."""
    model, _ = _speed_chain({"reference_area": "area-2"})
    assert [m.kind for m in electromechanical_modes(model)] == ["inter-area", "local-area-2"]
    assert [m.kind for m in electromechanical_modes(model, reference_area="area-1")] == \
        ["local-area-1", "inter-area"]


def test_an_analysis_passed_in_is_the_one_used():
    model, _ = _speed_chain()
    other, _ = _speed_chain()
    shifted = LinearModel(other.A - 0.5 * np.eye(6), other.B, other.C,
                          state_names=other.state_names, metadata=dict(other.metadata))
    analysis = modal_analysis(shifted)
    modes = electromechanical_modes(model, analysis=analysis)
    assert modes[0].real == pytest.approx(shifted_real(0.3, 0.05) - 0.5, rel=1e-10)
    generic = oscillatory_modes(model, analysis=analysis)
    assert generic[0].real == pytest.approx(shifted_real(0.3, 0.05) - 0.5, rel=1e-10)


def shifted_real(hz, zeta):
    return -zeta * TWO_PI * hz / np.sqrt(1 - zeta ** 2)


def test_oscillatory_modes_and_the_record_table():
    model, _ = _speed_chain()
    generic = oscillatory_modes(model)
    assert [m.frequency_hz for m in generic] == pytest.approx([0.3, 1.2])
    assert [m.damping_ratio for m in generic] == pytest.approx([0.05, 0.1])
    assert all(m.kind == "oscillatory" and np.isnan(m.speed_participation)
               and m.speed_shape == {} and m.imag > 0 for m in generic)
    assert len(generic[0].dominant) == 5
    assert len(oscillatory_modes(model, dominant_count=1)[1].dominant) == 1
    assert [m.frequency_hz for m in oscillatory_modes(model, (1.1, 5.1))] == \
        pytest.approx([1.2, 5.0])
    assert oscillatory_modes(model, (0.31, 1.19)) == []
    # the table: classified when the model names its speed states, generic otherwise
    records = mode_records(model)
    assert [r["kind"] for r in records] == ["local-area-1", "local-area-2"]
    assert records[0] == electromechanical_modes(model)[0].as_dict()
    bare = LinearModel(model.A, model.B, model.C, state_names=model.state_names)
    assert [r["kind"] for r in mode_records(bare)] == ["oscillatory", "oscillatory"]


def test_a_mode_record_as_a_dictionary():
    record = ModeRecord(-0.1, 2.0, 0.318, 0.05, "inter-area", 0.4,
                        dominant=(("G1.omega", 0.3),), speed_shape={"G1.omega": (1.0, 0.0)})
    assert record.as_dict() == {"real": -0.1, "imag": 2.0, "frequency_hz": 0.318,
                                "damping_ratio": 0.05, "kind": "inter-area",
                                "speed_participation": 0.4, "dominant": [["G1.omega", 0.3]],
                                "speed_shape": {"G1.omega": [1.0, 0.0]}}


def test_the_edges_that_the_first_run_left_unchecked():
    """Inclusive band ends and participation threshold (the boundary values taken from the
    analysis itself), real modes with a band from 0, a slow mode below 1 rad/s, a one-state
    model, the largest entry of a shape anywhere, the default count."""
    model, _ = _speed_chain()
    modal = modal_analysis(model)
    upper = [i for i in range(6) if modal.eigenvalues[i].imag > 0]
    frequencies = sorted(modal.frequency_hz[upper])
    low, mid = frequencies[0], frequencies[1]
    assert [m.frequency_hz for m in electromechanical_modes(model, frequency_band_hz=(low, mid))
            ] == pytest.approx([0.3, 1.2])
    assert [m.frequency_hz for m in oscillatory_modes(model, (low, mid))] == \
        pytest.approx([0.3, 1.2])
    g1 = upper[int(np.argmin(modal.frequency_hz[upper]))]
    share = float(modal.participation[[1, 3, 5], g1].sum())
    assert 0.3 in [round(m.frequency_hz, 9) for m in
                   electromechanical_modes(model, min_speed_participation=share)]
    # a real pole is no oscillation, even with a band that starts at 0
    A = np.zeros((3, 3))
    A[:2, :2], A[2, 2] = _oscillator_block(TWO_PI * 0.12 / np.sqrt(1 - 0.1 ** 2), 0.1), -0.5
    # (the real pole is G2's speed: all its participation is a speed's)
    slow = LinearModel(A, np.zeros((3, 1)), np.zeros((1, 3)),
                       state_names=("G1.delta", "G1.omega", "G2.omega"),
                       metadata={"speed_states": {"G1.omega": "a", "G2.omega": "b"}})
    assert [m.frequency_hz for m in electromechanical_modes(slow, frequency_band_hz=(0.0, 1.0))] == \
        pytest.approx([0.12])
    assert [m.frequency_hz for m in oscillatory_modes(slow, (0.0, 1.0))] == \
        pytest.approx([0.12])
    # one state: analysed, not taken for empty
    single = modal_analysis(LinearModel([[-2.0]], [[0.0]], [[0.0]]))
    np.testing.assert_allclose(single.eigenvalues, [-2.0])
    np.testing.assert_allclose(single.participation, [[1.0]])
    empty = modal_analysis(LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))))
    assert empty.left_eigenvectors.shape == (0, 0)
    assert empty.right_eigenvectors.dtype == empty.left_eigenvectors.dtype == complex
    # the largest entry is found wherever it is (here the second)
    osc = modal_analysis(_chain([(4.0, 0.2)], ["d1", "w1"]))
    k = int(np.argmax(osc.eigenvalues.imag))
    lam = osc.eigenvalues[k]
    np.testing.assert_allclose(osc.mode_shape(k, ["d1", "w1"]), [1.0 / lam, 1.0], atol=1e-12)
    assert len(modal.dominant_states(g1)) == 5


def test_opposition_is_judged_against_the_conjugate_of_the_dominant_sum():
    """``Re(S_B conj(S_A)) < 0`` with complex coherent sums: A at +90 degrees (2j), B at
    -90 degrees (-1j) swing in opposition, B at 0 degrees (in quadrature) does not."""
    areas = {"a": "A", "b": "A", "c": "B"}
    assert classify_mode({"a": 1j, "b": 1j, "c": -1j}, areas) == "inter-area"
    assert classify_mode({"a": 1j, "b": 1j, "c": 1.0}, areas) == "local-A"


def test_missing_speed_states_say_how_to_give_them():
    model = _chain([(3.0, 0.1)], ["a", "b"])
    with pytest.raises(ValueError, match=r"^no speed states: pass speed_states or set "
                                         r"model\.metadata\['speed_states'\] = "
                                         r"\{state: area\}$"):
        electromechanical_modes(model)
