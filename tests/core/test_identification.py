"""Modal identification on synthetic signals whose modes are known exactly."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from tcscframe.errors import TcscframeError
from tcscframe.analysis.identification import (IdentificationError, dominant_mode, matrix_pencil,
                                               multichannel_matrix_pencil,
                                               oscillation_envelope_decay, settling_time)


def damped_cosine(t, frequency_hz, damping_ratio, amplitude=1.0, phase=0.0):
    """``amplitude exp(sigma t) cos(omega t + phase)`` with the eigenvalue that has the given
    damping ratio and damped frequency."""
    omega = 2 * np.pi * frequency_hz
    sigma = -damping_ratio * omega / np.sqrt(1 - damping_ratio ** 2)
    return amplitude * np.exp(sigma * t) * np.cos(omega * t + phase), complex(sigma, omega)


T = np.arange(0.0, 15.0, 0.01)


def test_exact_sum_of_modes_recovered_to_machine_precision():
    inter_area, s1 = damped_cosine(T, 0.55, 0.04, 1.0, 0.3)
    local, s2 = damped_cosine(T, 1.2, 0.12, 0.4, -1.0)
    signal = 400.0 + inter_area + local + 0.2 * np.exp(-2.0 * T)
    fit = matrix_pencil(T, signal, order=6)
    expected = np.sort_complex(np.array([s1, s1.conjugate(), s2, s2.conjugate(), -2.0, 0.0]))
    assert np.allclose(np.sort_complex(fit.eigenvalues), expected, atol=1e-7)
    assert fit.residual < 1e-8
    assert np.allclose(fit.evaluate(T), signal, atol=1e-8)


def test_dominant_mode_parameters_and_phase():
    signal, s = damped_cosine(T, 0.55, 0.04, 2.5, 0.7)
    local, _ = damped_cosine(T, 1.2, 0.12, 1.0, 0.0)
    mode = dominant_mode(T, 1.0 + signal + local)
    assert mode.frequency_hz == pytest.approx(0.55, rel=1e-8)
    assert mode.damping_ratio == pytest.approx(0.04, rel=1e-6)
    assert mode.amplitude == pytest.approx(2.5, rel=1e-6)
    assert mode.phase == pytest.approx(0.7, abs=1e-6)
    assert mode.eigenvalue == pytest.approx(s, rel=1e-8)


def test_energy_not_initial_amplitude_picks_the_dominant_mode():
    # A large but fast-decaying 2 Hz transient and a smaller, slowly decaying 0.4 Hz mode.
    slow, _ = damped_cosine(T, 0.4, 0.03, 1.0)
    fast, _ = damped_cosine(T, 2.0, 0.4, 3.0)
    mode = dominant_mode(T, slow + fast)
    assert mode.frequency_hz == pytest.approx(0.4, rel=1e-6)


def test_frequency_band_selects_the_mode():
    slow, _ = damped_cosine(T, 0.4, 0.03, 1.0)
    local, _ = damped_cosine(T, 1.3, 0.08, 1.0)
    mode = dominant_mode(T, slow + local, min_frequency_hz=1.0, max_frequency_hz=2.0)
    assert mode.frequency_hz == pytest.approx(1.3, rel=1e-6)
    assert mode.damping_ratio == pytest.approx(0.08, rel=1e-5)


def test_unstable_mode_has_negative_damping():
    signal, _ = damped_cosine(T, 0.5, -0.01)
    mode = dominant_mode(T, signal)
    assert mode.damping_ratio == pytest.approx(-0.01, rel=1e-5)


def test_window_excludes_the_forced_part():
    # A ramp before t = 2.5 s, a free ring-down afterwards: fit only the ring-down.
    ring, _ = damped_cosine(T - 2.5, 0.6, 0.05)
    signal = np.where(T < 2.5, T, 2.5 + ring)
    mode = dominant_mode(T, signal, t_start=2.5)
    assert mode.frequency_hz == pytest.approx(0.6, rel=1e-6)
    assert mode.damping_ratio == pytest.approx(0.05, rel=1e-5)
    assert mode.t0 == pytest.approx(2.5)


@settings(max_examples=15, deadline=None)
@given(frequency_hz=st.floats(0.15, 2.0), damping=st.floats(0.01, 0.3),
       seed=st.integers(0, 10_000))
def test_noisy_damped_sinusoid(frequency_hz, damping, seed):
    """1 % white noise on a unit-amplitude mode: the error of a least-squares-like estimator
    scales with the noise, so a few per cent on the damping ratio and much less on the
    frequency is the property that must hold."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 12.0, 0.02)
    signal, _ = damped_cosine(t, frequency_hz, damping, 1.0, rng.uniform(-np.pi, np.pi))
    noisy = 0.3 + signal + 0.01 * rng.standard_normal(t.size)
    mode = dominant_mode(t, noisy, order=8)
    assert mode.frequency_hz == pytest.approx(frequency_hz, rel=1.5e-2)
    assert mode.damping_ratio == pytest.approx(damping, rel=0.1, abs=3e-3)


def _two_close_modes(t, shapes, drift=0.0):
    """Signals ``j``: ``shapes[j][0]`` of a 0.50 Hz mode at 1.5 % plus ``shapes[j][1]`` of a
    0.54 Hz mode at 2.2 % (phases by channel), plus ``drift`` times a ramp and a slow real
    pole common to every channel; the two eigenvalues."""
    columns = []
    for j, (a, b) in enumerate(shapes):
        first, s1 = damped_cosine(t, 0.50, 0.015, a, 0.4 * j)
        second, s2 = damped_cosine(t, 0.54, 0.022, b, -0.9 * j + 0.3)
        columns.append(first + second + drift * (t - 4.0 * np.exp(-t / 6.0)))
    return np.column_stack(columns), s1, s2


def test_multichannel_pencil_recovers_the_modes_shared_by_the_signals():
    """Four signals of two close modes (0.50 and 0.54 Hz) in different proportions and a
    common drift (a ramp and a slow real pole, twice the swing): noise-free, one joint fit
    gives both eigenvalues to 1e-7 and each signal's residues; the single-signal pencil of the
    first signal is the special case of one column."""
    t = np.arange(0.0, 20.0, 0.02)
    shapes = [(1.0, 0.2), (0.3, 1.0), (-0.8, 0.6), (0.5, -0.5)]
    signals, s1, s2 = _two_close_modes(t, shapes, drift=0.1)
    fit = multichannel_matrix_pencil(t, signals, order=7)
    assert fit.residues.shape == (7, 4) and fit.offset.shape == (4,)
    for s, column in ((s1, 0), (s2, 1)):
        found = fit.eigenvalues[np.argmin(np.abs(fit.eigenvalues - s))]
        assert abs(found - s) < 1e-7
        residues = fit.residues[np.argmin(np.abs(fit.eigenvalues - s))]
        assert np.allclose(2 * np.abs(residues), np.abs([row[column] for row in shapes]),
                           atol=1e-6)
    assert fit.residual < 1e-8
    assert np.allclose(fit.evaluate(t), signals, atol=1e-8)
    one = multichannel_matrix_pencil(t, signals[:, :1], order=7)
    single = matrix_pencil(t, signals[:, 0], order=7)
    assert np.allclose(np.sort_complex(one.eigenvalues), np.sort_complex(single.eigenvalues))


def test_multichannel_pencil_with_drift_and_noise_recovers_the_damping():
    """The same signals with white noise of 1 % of the larger mode's amplitude (seeded) and
    the automatic order: the joint fit finds both damping ratios within 0.05 points at every
    window start from 0 to 6 s. From the signal that carries the 0.50 Hz mode at a fifth of
    the other's amplitude alone, the single-signal pencil misses that mode by several times
    the joint fit's error: the other signals are what the joint fit gains from."""
    rng = np.random.default_rng(21)
    t = np.arange(0.0, 26.0, 0.02)
    shapes = [(0.2, 1.0), (1.0, 0.3), (-0.8, 0.6), (0.5, -0.5)]
    clean, s1, s2 = _two_close_modes(t, shapes, drift=0.05)
    signals = clean + 1e-2 * rng.standard_normal(clean.shape)
    joint_errors, single_errors = [], []
    for start in (0.0, 2.0, 4.0, 6.0):
        fit = multichannel_matrix_pencil(t, signals, t_start=start,
                                         singular_value_tolerance=2e-2)
        for s in (s1, s2):
            found = fit.eigenvalues[np.argmin(np.abs(fit.eigenvalues - s))]
            assert abs(found - s) < 0.02 * abs(s), (start, found, s)
            joint_errors.append(abs(-found.real / abs(found) - (-s.real / abs(s))))
        alone = matrix_pencil(t, signals[:, 0], t_start=start, singular_value_tolerance=2e-2)
        found = alone.eigenvalues[np.argmin(np.abs(alone.eigenvalues - s1))]
        single_errors.append(abs(-found.real / abs(found) - (-s1.real / abs(s1))))
    assert max(joint_errors) < 5e-4, joint_errors
    assert max(single_errors) > 3 * max(joint_errors), (single_errors, joint_errors)


def test_envelope_decay_agrees_with_the_exponent():
    signal, s = damped_cosine(T, 0.5, 0.05, 1.0, 0.4)
    envelope = oscillation_envelope_decay(T, 3.0 + signal, final_value=3.0)
    assert envelope.decay_rate == pytest.approx(-s.real, rel=1e-3)
    assert envelope.frequency_hz == pytest.approx(0.5, rel=1e-3)
    assert envelope.damping_ratio == pytest.approx(0.05, rel=2e-3)


def test_envelope_ignores_noise_wiggles():
    rng = np.random.default_rng(3)
    signal, s = damped_cosine(T, 0.5, 0.05, 1.0, 0.4)
    envelope = oscillation_envelope_decay(T, signal + 0.005 * rng.standard_normal(T.size),
                                          t_end=10.0, final_value=0.0)
    assert envelope.frequency_hz == pytest.approx(0.5, rel=2e-2)
    assert envelope.decay_rate == pytest.approx(-s.real, rel=0.1)


def test_settling_time_of_an_exponential_is_analytic():
    # |exp(-t/tau)| falls below 2 % of its peak at t = tau ln 50.
    tau = 0.8
    t = np.arange(0.0, 10.0, 1e-3)
    settled = settling_time(t, 5.0 + np.exp(-t / tau), band=0.02, final_value=5.0)
    assert settled == pytest.approx(tau * np.log(50.0), abs=2e-3)
    assert settling_time(t, np.ones_like(t), final_value=1.0) == 0.0
    assert settling_time(t, np.sin(t), final_value=0.0) == np.inf


def test_settling_time_orders_damping():
    light, _ = damped_cosine(T, 0.5, 0.05)
    heavy, _ = damped_cosine(T, 0.5, 0.2)
    assert settling_time(T, heavy, final_value=0) < settling_time(T, light, final_value=0)


@pytest.mark.parametrize("bad", [
    lambda: dominant_mode(T, np.ones(T.size + 1)),
    lambda: dominant_mode(np.r_[0.0, 0.1, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9], np.ones(9)),
    lambda: dominant_mode(T, np.full(T.size, 2.0)),
    lambda: dominant_mode(T[:5], np.sin(T[:5])),
    lambda: dominant_mode(T, np.exp(-T)),  # no oscillation at all
    lambda: dominant_mode(T, np.where(T > 1, np.nan, 0.0)),
    lambda: matrix_pencil(T, np.sin(T), order=10_000),
    lambda: multichannel_matrix_pencil(T, np.sin(T)),  # one signal, not an (N, m) array
    lambda: multichannel_matrix_pencil(T, np.ones((T.size, 2))),
    lambda: oscillation_envelope_decay(T, np.exp(-T)),
    lambda: settling_time(T, np.sin(T), band=-1),
])
def test_bad_input_gets_a_clear_error(bad):
    with pytest.raises(IdentificationError) as info:
        bad()
    assert isinstance(info.value, TcscframeError)
    assert str(info.value)
