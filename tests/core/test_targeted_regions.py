"""The regions and the projection of the engineer's specification's LMI route
(tcscframe.reduction.targeted) on block-diagonal plants whose modes are known in closed form:
each region, floor, reason and kept mode is the analytic one."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import block_diag

from tcscframe.analysis.targets import EngineerSpecification, ModeSelector, ModeTarget
from tcscframe.errors import ModelError
from tcscframe.reduction.targeted import _mean_model, target_projection, targeted_regions
from tcscframe.types import LinearModel

from test_targets import oscillator_block


def plant(blocks, b=None, c=None, name="plant"):
    """Decoupled oscillators ``(f_hz, zeta)`` (and real poles given as a float, 1/s)."""
    parts = [oscillator_block(*blk) if isinstance(blk, tuple) else np.array([[blk]])
             for blk in blocks]
    A = block_diag(*parts)
    n = A.shape[0]
    B = np.ones((n, 1)) if b is None else np.asarray(b, float).reshape(n, 1)
    C = np.ones((1, n)) if c is None else np.asarray(c, float).reshape(1, n)
    return LinearModel(A, B, C, input_names=("u",), output_names=("y",), name=name)


def spec(*targets, others_max_loss=0.005, others_floor=None, band_hz=(0.1, 2.5)):
    return EngineerSpecification(
        targets=tuple(ModeTarget(ModeSelector(band_hz=band), zeta, decay)
                      for band, zeta, decay in targets),
        others_max_loss=others_max_loss, others_floor=others_floor, band_hz=band_hz)


def test_the_mean_vertex_is_the_average_of_every_matrix():
    rng = np.random.default_rng(3)
    models = [LinearModel(rng.normal(size=(3, 3)), rng.normal(size=(3, 2)),
                          rng.normal(size=(1, 3)), np.full((1, 2), k), name=f"v{k}")
              for k in range(3)]
    mean = _mean_model(models)
    for key in ("A", "B", "C"):
        expected = (getattr(models[0], key) + getattr(models[1], key)
                    + getattr(models[2], key)) / 3
        np.testing.assert_allclose(getattr(mean, key), expected, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(mean.D, models[0].D)
    assert mean.name == "mean vertex"


def test_the_design_region_is_the_strictest_target_and_the_largest_decay():
    model = plant([(0.5, 0.02), (1.0, 0.2)])
    regions = targeted_regions([model], spec(((0.4, 0.6), 0.05, None),
                                             ((0.3, 0.7), 0.08, 0.2),
                                             ((0.45, 0.55), 0.06, 0.5)))
    assert regions.target.min_damping_ratio == 0.08
    assert regions.target.min_decay_rate == 0.5
    # no target has a decay rate: none in the design region
    regions = targeted_regions([model], spec(((0.4, 0.6), 0.05, None)))
    assert regions.target.min_decay_rate is None


def test_the_floor_is_the_least_requirement_and_says_whose():
    # the 1.0 Hz mode at 3 % is another mode: it may fall to 3 - 0.5 = 2.5 %
    model = plant([(0.5, 0.02), (1.0, 0.03)], name="vertex-1")
    regions = targeted_regions([model], spec(((0.4, 0.6), 0.05, None)))
    assert regions.floor.min_damping_ratio == pytest.approx(0.025, abs=1e-12)
    assert regions.floor_reason == "other mode 1.000 Hz (3.00% open loop) at vertex-1"
    # without any other mode the floor is the least target's damping, the controller's own
    # modes' requirement
    regions = targeted_regions([plant([(0.5, 0.02)])], spec(((0.4, 0.6), 0.07, None),
                                                           ((0.3, 0.7), 0.06, None)))
    assert regions.floor.min_damping_ratio == pytest.approx(0.06, abs=1e-12)
    assert regions.floor_reason == "the controller's own modes"
    # a floor of the others' own is the controller's modes' requirement too
    regions = targeted_regions([plant([(0.5, 0.02)])], spec(((0.4, 0.6), 0.07, None),
                                                           others_floor=0.04))
    assert regions.floor.min_damping_ratio == pytest.approx(0.04, abs=1e-12)


def test_poles_outside_the_band_count_and_the_floor_is_never_negative():
    # a 3 Hz pair at 1 % outside the band (0.1, 2.5) Hz: its requirement is 1 - 0.5 points
    model = plant([(0.5, 0.02), (3.0, 0.01), -4.0], name="wide")
    regions = targeted_regions([model], spec(((0.4, 0.6), 0.05, None)))
    assert regions.floor.min_damping_ratio == pytest.approx(0.005, abs=1e-12)
    lam = np.linalg.eigvals(oscillator_block(3.0, 0.01))
    lam = lam[lam.imag > 0][0]
    assert regions.floor_reason == (f"open-loop pole {lam.real:.4g}{lam.imag:+.4g}j (1.00%) "
                              "at wide")
    # an open-loop mode below delta: its requirement is negative, the cone is the half-plane
    model = plant([(0.5, 0.02), (1.0, 0.002)])
    regions = targeted_regions([model], spec(((0.4, 0.6), 0.05, None)))
    assert regions.floor.min_damping_ratio == 0.0


def test_the_least_requirement_over_every_vertex_and_the_mean_vertex_s_targets():
    low = plant([(0.5, 0.02), (1.0, 0.04)], name="low")
    high = plant([(0.5, 0.02), (1.0, 0.03)], name="high")
    regions = targeted_regions([low, high], spec(((0.4, 0.6), 0.05, None)))
    assert regions.floor.min_damping_ratio == pytest.approx(0.025, abs=1e-12)
    assert regions.floor_reason.endswith("at high")
    slow = plant([(0.45, 0.02), (1.0, 0.04)])
    fast = plant([(0.55, 0.02), (1.0, 0.04)])
    regions = targeted_regions([slow, fast], spec(((0.4, 0.6), 0.05, None)))
    (target,) = regions.target_modes
    # the mean of the two companion blocks: omega^2 and 2 zeta omega averaged
    w1, w2 = 2 * np.pi * 0.45, 2 * np.pi * 0.55
    mean = np.linalg.eigvals(np.array([[0.0, 1.0], [-(w1 ** 2 + w2 ** 2) / 2,
                                                    -0.02 * (w1 + w2)]]))
    assert np.min(np.abs(mean - target.eigenvalue)) < 1e-12


def test_rigid_body_modes_are_refused_with_the_model_named():
    A = np.zeros((2, 2))
    A[0, 1] = 1.0
    model = LinearModel(A, np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]),
                        state_names=("G1.delta", "G1.omega"), name="drifting")
    with pytest.raises(ModelError, match="model 'drifting' has rigid-body modes"):
        targeted_regions([model], spec(((0.4, 0.6), 0.05, None)))


def test_the_projection_keeps_the_targets_then_the_most_dominant_damped_modes():
    # target 0.5 Hz; others: 1.0 Hz at 20 % barely driven and seen (0.1), 1.5 Hz at 30 %
    # strongly (10: by far the most dominant, |residue| / |Re lambda|), 2 Hz at 1 % (below
    # the design damping: never kept unless that is 0)
    b = c = [1, 1, 0.1, 0.1, 10, 10, 1, 1]
    model = plant([(0.5, 0.02), (1.0, 0.2), (1.5, 0.3), (2.0, 0.01)], b=b, c=c)
    s = spec(((0.4, 0.6), 0.05, None))
    target_poles = np.linalg.eigvals(oscillator_block(0.5, 0.02))

    def kept_frequencies(reduction):
        return [round(abs(e) / (2 * np.pi), 6) for e, _ in reduction.kept]

    only = target_projection([model], s)
    assert [role for _, role in only.kept] == ["target"]
    assert only.models[0].A.shape == (2, 2)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(only.models[0].A)),
                               np.sort_complex(target_poles), atol=1e-12)
    one = target_projection([model], s, keep_dominant=1, design_damping=0.05)
    assert [role for _, role in one.kept] == ["target", "dominant"]
    assert kept_frequencies(one) == [0.5, 1.5]
    two = target_projection([model], s, keep_dominant=3, design_damping=0.05)
    assert kept_frequencies(two) == [0.5, 1.5, 1.0]     # never the 1 % mode
    assert two.models[0].A.shape == (6, 6)
    # the 1 % mode is kept when the design damping allows it
    every = target_projection([model], s, keep_dominant=3, design_damping=0.0)
    assert sorted(kept_frequencies(every)) == [0.5, 1.0, 1.5, 2.0]


def test_a_mode_selected_by_two_targets_is_kept_once():
    model = plant([(0.5, 0.02), (1.0, 0.2)])
    reduction = target_projection([model], spec(((0.4, 0.6), 0.05, None),
                                                ((0.45, 0.55), 0.06, None)))
    assert len(reduction.kept) == 1 and reduction.models[0].A.shape == (2, 2)
    with pytest.raises(ModelError, match="no open-loop mode of the mean vertex is a target"):
        target_projection([model], spec(((1.5, 2.0), 0.05, None)))
