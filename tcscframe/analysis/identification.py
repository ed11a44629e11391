"""Modal identification from time responses: which oscillation a signal shows, and how fast it
dies out.

A nonlinear simulation after a small disturbance should show the dominant mode of the linear
model (same frequency, same damping ratio). These functions measure it on a sampled signal so
that the two can be compared:

- :func:`matrix_pencil` fits a sum of complex exponentials ``sum_k b_k exp(s_k t)`` by the
  matrix pencil method (Hua & Sarkar 1990), a noise-robust relative of Prony's method and of
  the eigensystem realisation algorithm (ERA, Juang & Pappa 1985) that power-system engineers
  use for ring-down analysis (Trudnowski, Johnson & Hauer 1999);
- :func:`multichannel_matrix_pencil` fits several signals that share their modes at once
  (one set of eigenvalues, residues per signal: the multiple-signal analysis of Trudnowski,
  Johnson & Hauer 1999);
- :func:`dominant_mode` picks the oscillatory mode that carries most of the signal's energy
  (optionally inside a frequency band, e.g. 0.1-1 Hz for inter-area modes);
- :func:`oscillation_envelope_decay` is an independent second method: a straight-line fit of
  the logarithm of the successive peaks (the logarithmic decrement);
- :func:`settling_time` is the time after which a signal stays within a band around its final
  value.

Why by hand: scipy has no Prony/matrix-pencil routine and python-control identifies nothing
from data; the method is a few lines of linear algebra on top of :func:`numpy.linalg.svd`.

References
----------
Y. Hua and T. K. Sarkar, "Matrix pencil method for estimating parameters of exponentially
damped/undamped sinusoids in noise", IEEE Trans. ASSP 38(5), 1990.
T. K. Sarkar and O. Pereira, "Using the matrix pencil method to estimate the parameters of a
sum of complex exponentials", IEEE Antennas and Propagation Magazine 37(1), 1995.
D. J. Trudnowski, J. M. Johnson and J. F. Hauer, "Making Prony analysis more accurate using
multiple signals", IEEE Trans. Power Systems 14(1), 1999.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import IdentificationError
from ..types import damping_ratio as _damping_ratio


@dataclass(frozen=True)
class ModalFit:
    """A sum of damped exponentials fitted to a sampled signal (or to several signals that
    share their modes, :func:`multichannel_matrix_pencil`).

    Parameters
    ----------
    eigenvalues : ndarray of complex (1/s)
        One per identified component; oscillatory modes appear as conjugate pairs, a constant
        offset as ``s = 0`` and monotone transients as real values.
    residues : ndarray of complex
        ``b_k`` in ``signal(t) ~ sum_k b_k exp(s_k (t - t0))``, ``t0`` the first fitted sample;
        ``(K, m)`` for ``m`` signals fitted jointly (a column per signal).
    t0 : float
        Time origin of the residues (s).
    residual : float
        Relative RMS fit error ``||signal - fit|| / ||signal - mean(signal)||`` (0 = exact).
    offset : float or ndarray (m,)
        The mean of the signal (of each signal), subtracted before the fit and added back by
        :meth:`evaluate` (the constant that remains is fitted as a mode at ``s = 0``).
    """

    eigenvalues: np.ndarray
    residues: np.ndarray
    t0: float
    residual: float
    offset: float = 0.0

    def evaluate(self, t) -> np.ndarray:
        """The fitted signal at times ``t`` (real part; ``(len(t), m)`` for ``m`` signals)."""
        tau = np.asarray(t, dtype=float) - self.t0
        return self.offset + np.real(np.exp(np.outer(tau, self.eigenvalues)) @ self.residues)


@dataclass(frozen=True)
class DominantMode:
    """The oscillatory mode that dominates a signal.

    Parameters
    ----------
    eigenvalue : complex
        ``sigma + j omega`` with ``omega > 0`` (1/s).
    frequency_hz : float
        ``omega / 2 pi``.
    damping_ratio : float
        ``-sigma / |s|``.
    amplitude : float
        Peak amplitude of the mode at ``t0`` (``2 |b|``), signal units.
    phase : float
        Radians, of ``amplitude cos(omega (t - t0) + phase)``.
    t0 : float
        Time origin of amplitude and phase (s).
    residual : float
        Relative RMS error of the whole fit (see :class:`ModalFit`).
    fit : ModalFit
        Every identified component, for inspection.
    """

    eigenvalue: complex
    frequency_hz: float
    damping_ratio: float
    amplitude: float
    phase: float
    t0: float
    residual: float
    fit: ModalFit


@dataclass(frozen=True)
class EnvelopeDecay:
    """Exponential decay of an oscillation's peaks, ``|peak| ~ c exp(-decay_rate t)``.

    Parameters
    ----------
    decay_rate : float
        ``-sigma`` in 1/s (positive when the oscillation dies out).
    frequency_hz : float
        From the mean spacing of the peaks (half a period between extrema of either sign).
    damping_ratio : float
        ``decay_rate / sqrt(decay_rate**2 + omega**2)``.
    peak_times, peak_values : ndarray
        The extrema used (absolute values of the deviation from the final value).
    """

    decay_rate: float
    frequency_hz: float
    damping_ratio: float
    peak_times: np.ndarray
    peak_values: np.ndarray


# --------------------------------------------------------------------------------------------
# Input checks
# --------------------------------------------------------------------------------------------
def _window(t, signal, t_start=None, t_end=None, min_samples=8):
    """Validated, windowed copies of ``t`` and ``signal`` and the uniform sample step."""
    t = np.asarray(t, dtype=float)
    signal = np.asarray(signal, dtype=float)
    if t.ndim != 1 or signal.shape != t.shape:
        raise IdentificationError(f"t and signal must be 1-d arrays of one length, got shapes "
                                  f"{t.shape} and {signal.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(signal))):
        raise IdentificationError("t and signal must be finite (is the simulation unstable?)")
    keep = np.ones(t.shape, bool)
    if t_start is not None:
        keep &= t >= t_start - 1e-12
    if t_end is not None:
        keep &= t <= t_end + 1e-12
    t, signal = t[keep], signal[keep]
    if t.size < min_samples:
        raise IdentificationError(f"{t.size} samples in the window; at least {min_samples} are "
                                  "needed")
    steps = np.diff(t)
    step = float(np.median(steps))
    if step <= 0 or np.max(np.abs(steps - step)) > 1e-6 * max(step, 1e-300) + 1e-12:
        raise IdentificationError("samples must be uniformly spaced in time (resample first, "
                                  "e.g. with numpy.interp)")
    return t, signal, step


# --------------------------------------------------------------------------------------------
# Matrix pencil
# --------------------------------------------------------------------------------------------
def matrix_pencil(t, signal, order=None, *, t_start=None, t_end=None,
                  singular_value_tolerance=1e-3, max_order=30,
                  pencil_fraction=1 / 3, max_samples=600) -> ModalFit:
    """Fit ``signal(t) ~ sum_k b_k exp(s_k (t - t0))`` by the matrix pencil method.

    Parameters
    ----------
    t, signal : array_like (N,)
        Uniformly sampled times (s) and values.
    order : int, optional
        Number of exponential components of the signal *minus its mean* (which is what is
        fitted): a real oscillation counts 2, a real exponential 1, and the constant left
        after removing the mean 1 (it is there unless the signal's asymptote is its mean).
        By default, the number of singular values of the Hankel data matrix above
        ``singular_value_tolerance`` times the largest, capped at ``max_order``.
    t_start, t_end : float, optional
        Only samples in ``[t_start, t_end]`` are fitted (e.g. after the disturbance is
        removed, so that the response is a free ring-down).
    singular_value_tolerance : float
        Relative threshold for the automatic order; raise it for noisy data.
    max_order : int
    pencil_fraction : float
        Pencil parameter ``L = pencil_fraction * N``; Hua & Sarkar recommend ``N/3 .. N/2``
        for the least noise sensitivity.
    max_samples : int or None
        Longer records are decimated by the smallest integer stride that leaves at most this
        many samples (the SVD costs ``O(N^3)``: 1 500 samples took seconds on a busy machine,
        600 a fraction of that). Decimation without a filter folds components above the new
        Nyquist frequency: with a 10 ms record and 15 s, the stride 3 keeps everything below
        16 Hz, far above electromechanical modes. ``None`` keeps every sample.

    Returns
    -------
    ModalFit

    Raises
    ------
    IdentificationError
        Non-uniform sampling, too few samples, an order that the data cannot support or an
        identically constant signal.

    Notes
    -----
    With ``Y`` the ``(N-L) x (L+1)`` Hankel matrix of the samples and ``V`` its first ``M``
    right singular vectors, the signal poles ``z_k = exp(s_k dt)`` are the eigenvalues of
    ``pinv(V[:-1]) V[1:]`` (the SVD-filtered pencil of Sarkar & Pereira 1995); the
    residues then solve a Vandermonde least-squares problem. Several signals sharing their
    modes are fitted jointly by :func:`multichannel_matrix_pencil`.

    Examples
    --------
    >>> t = np.arange(0, 10, 0.01)
    >>> fit = matrix_pencil(t, np.exp(-0.2 * t) * np.cos(3 * t), order=3)
    >>> mode = fit.eigenvalues[np.argmax(fit.eigenvalues.imag)]
    >>> float(round(mode.real, 6)), float(round(mode.imag, 6))
    (-0.2, 3.0)
    """
    t, signal, step = _window(t, signal, t_start, t_end)
    eigenvalues, residues, t0, residual, offset = _pencil(
        t, signal[:, None], step, order, singular_value_tolerance, max_order, pencil_fraction,
        max_samples)
    return ModalFit(eigenvalues, residues[:, 0], t0, residual, float(offset[0]))


def multichannel_matrix_pencil(t, signals, order=None, *, t_start=None, t_end=None,
                               singular_value_tolerance=1e-3, max_order=30,
                               pencil_fraction=1 / 3, max_samples=600) -> ModalFit:
    """Fit several signals that share their modes, ``signals[:, j] ~ sum_k b_kj exp(s_k
    (t - t0))``: one set of eigenvalues, residues per signal (multi-channel matrix pencil).

    Parameters
    ----------
    t : array_like (N,)
        Uniformly sampled times (s).
    signals : array_like (N, m)
        One column per signal, in the same units: the fit weighs every sample of every
        column alike (scale the columns first to weigh them otherwise).
    order, t_start, t_end, singular_value_tolerance, max_order, pencil_fraction, max_samples
        As in :func:`matrix_pencil`; the automatic order counts the singular values of the
        stacked Hankel matrices, so a mode that one signal carries strongly is counted once.

    Returns
    -------
    ModalFit
        ``residues`` of shape ``(K, m)``, ``offset`` the ``(m,)`` means; ``evaluate``
        returns ``(len(t), m)``.

    Raises
    ------
    IdentificationError
        As :func:`matrix_pencil`; also a ``signals`` array that is not ``(N, m)``.

    Notes
    -----
    Every signal of a linear system's free response is a combination of the same modes with
    its own residues. Stacking the Hankel matrices of the ``m`` signals row-wise,
    ``Y = [Y_1; ...; Y_m]``, keeps that shift structure: the right singular vectors of
    ``Y`` span the common signal subspace, and the poles are the eigenvalues of its shifted
    pencil as for one signal (the multi-channel form of Hua & Sarkar's pencil; the
    multiple-signal Prony analysis of Trudnowski, Johnson & Hauer 1999 fits the same model
    by linear prediction). A mode weakly seen in one signal is estimated from all, and two
    close modes with different shapes across the signals are separated by more than their
    frequency difference in one signal.
    """
    signals = np.asarray(signals, dtype=float)
    if signals.ndim != 2:
        raise IdentificationError(f"signals must be an (N, m) array, got shape "
                                  f"{signals.shape}")
    columns = [_window(t, signals[:, j], t_start, t_end) for j in range(signals.shape[1])]
    if not columns:
        raise IdentificationError("signals has no column")
    t_window, _, step = columns[0]
    stacked = np.column_stack([c[1] for c in columns])
    eigenvalues, residues, t0, residual, offset = _pencil(
        t_window, stacked, step, order, singular_value_tolerance, max_order, pencil_fraction,
        max_samples)
    return ModalFit(eigenvalues, residues, t0, residual, offset)


def _pencil(t, signals, step, order, singular_value_tolerance, max_order, pencil_fraction,
            max_samples):
    """The pencil of the ``(N, m)`` windowed signals (:func:`multichannel_matrix_pencil`):
    eigenvalues, residues ``(K, m)``, ``t0``, residual and offsets ``(m,)``."""
    if max_samples is not None and t.size > max_samples:
        stride = int(np.ceil(t.size / max_samples))
        t, signals, step = t[::stride], signals[::stride], step * stride
    n_samples = t.size
    # Without the mean, the automatic order sees the oscillation rather than a large constant
    # (a tie-line power of 400 MW swinging by 1 MW would otherwise look constant).
    offset = np.mean(signals, axis=0)
    signals = signals - offset
    if not np.any(np.abs(signals) > 1e-13 * max(float(np.max(np.abs(offset))), 1e-300)):
        raise IdentificationError("the signal is constant: there is no mode to identify")
    pencil = int(np.clip(round(pencil_fraction * n_samples), 2, n_samples - 2))
    rows = n_samples - pencil
    hankel = np.vstack([np.lib.stride_tricks.sliding_window_view(signals[:, j],
                                                                 pencil + 1)[:rows]
                        for j in range(signals.shape[1])])
    _, singular_values, vh = np.linalg.svd(hankel, full_matrices=False)
    if order is None:
        order = int(np.sum(singular_values > singular_value_tolerance * singular_values[0]))
        order = max(1, min(order, max_order))
    order = int(order)
    if not 1 <= order <= min(pencil, hankel.shape[0]):
        raise IdentificationError(f"order {order} cannot be identified from {n_samples} "
                                  f"samples (at most {min(pencil, hankel.shape[0])})")
    basis = vh[:order].conj().T  # (L+1, M)
    z = np.linalg.eigvals(np.linalg.pinv(basis[:-1]) @ basis[1:])
    z = z[np.abs(z) > 1e-12]  # a pole at z = 0 is no exponential (s = -inf)
    eigenvalues = np.log(z.astype(complex)) / step
    vandermonde = np.exp(np.outer(t - t[0], eigenvalues))
    residues = np.linalg.lstsq(vandermonde, signals.astype(complex), rcond=None)[0]
    fitted = np.real(vandermonde @ residues)
    residual = float(np.linalg.norm(signals - fitted) / np.linalg.norm(signals))
    return eigenvalues, residues, float(t[0]), residual, offset


def dominant_mode(t, signal, order=None, *, t_start=None, t_end=None,
                  min_frequency_hz=0.0, max_frequency_hz=None, **pencil_options
                  ) -> DominantMode:
    """The oscillatory mode carrying most of a signal's energy, by the matrix pencil method.

    Parameters
    ----------
    t, signal : array_like (N,)
        Uniformly sampled times (s) and values (e.g. the simulated tie-line power). A constant
        offset (a new steady state) is fitted as a mode at ``s = 0`` and ignored here, so no
        detrending is needed.
    order : int, optional
        Model order of the fit (see :func:`matrix_pencil`).
    t_start, t_end : float, optional
        Fitting window.
    min_frequency_hz, max_frequency_hz : float, optional
        Only modes in this band are candidates (e.g. 0.1-1.0 Hz for inter-area modes).
    **pencil_options
        Passed on to :func:`matrix_pencil`.

    Returns
    -------
    DominantMode

    Raises
    ------
    IdentificationError
        When no oscillatory mode lies in the band (or see :func:`matrix_pencil`).

    Notes
    -----
    The energy of a conjugate pair over the window ``[0, T]`` is
    ``2 |b|^2 (exp(2 sigma T) - 1) / (2 sigma)``; ranking by energy rather than by initial
    amplitude keeps a fast, heavily damped transient from being taken for the dominant mode.
    """
    fit = matrix_pencil(t, signal, order, t_start=t_start, t_end=t_end, **pencil_options)
    t_window = _window(t, signal, t_start, t_end)[0]
    duration = float(t_window[-1] - t_window[0])
    frequency_hz = fit.eigenvalues.imag / (2 * np.pi)
    upper = np.inf if max_frequency_hz is None else max_frequency_hz
    candidates = np.flatnonzero((fit.eigenvalues.imag > 0) & (frequency_hz >= min_frequency_hz)
                                & (frequency_hz <= upper))
    if candidates.size == 0:
        band = f"[{min_frequency_hz}, {upper}] Hz"
        raise IdentificationError(f"no oscillatory mode in {band} was identified; found "
                                  f"eigenvalues {np.round(fit.eigenvalues, 4).tolist()}")
    sigma = fit.eigenvalues.real[candidates]
    magnitude2 = np.abs(fit.residues[candidates]) ** 2
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        growth = np.where(np.abs(sigma) * duration > 1e-9,
                          np.expm1(2 * sigma * duration) / np.where(sigma == 0, 1, 2 * sigma),
                          duration)
    best = candidates[int(np.argmax(2 * magnitude2 * growth))]
    s = complex(fit.eigenvalues[best])
    b = complex(fit.residues[best])
    return DominantMode(eigenvalue=s, frequency_hz=s.imag / (2 * np.pi),
                        damping_ratio=float(_damping_ratio(s)), amplitude=2 * abs(b),
                        phase=float(np.angle(b)), t0=fit.t0, residual=fit.residual, fit=fit)


# --------------------------------------------------------------------------------------------
# Envelope and settling
# --------------------------------------------------------------------------------------------
def _final_value(signal, final_value, tail_fraction=0.1):
    if final_value is not None:
        return float(final_value)
    tail = max(1, int(round(tail_fraction * signal.size)))
    return float(np.mean(signal[-tail:]))


def _half_cycle_extrema(deviation, hysteresis):
    """Index of the largest ``|deviation|`` in each half-cycle, half-cycles delimited by zero
    crossings with hysteresis; extrema on the window's edges are dropped (incomplete cycles)."""
    label = np.where(deviation > hysteresis, 1, np.where(deviation < -hysteresis, -1, 0))
    marked = np.flatnonzero(label)
    if marked.size == 0:
        return np.zeros(0, int)
    # Forward-fill the last crossed level so each sample belongs to one half-cycle.
    state = label[marked][np.searchsorted(marked, np.arange(deviation.size), side="right") - 1]
    state[:marked[0]] = 0
    starts = np.flatnonzero(np.diff(state) != 0) + 1
    bounds = np.concatenate([starts, [deviation.size]])
    extrema = []
    for start, stop in zip(bounds[:-1], bounds[1:]):
        if state[start] == 0:
            continue
        segment = state[start] * deviation[start:stop]
        extrema.append(start + int(np.argmax(segment)))
    index = np.asarray(extrema, int)
    return index[(index > 0) & (index < deviation.size - 1)]


def oscillation_envelope_decay(t, signal, *, t_start=None, t_end=None, final_value=None,
                               min_peaks=3, min_relative_peak=1e-3,
                               relative_hysteresis=0.05) -> EnvelopeDecay:
    """Decay rate of an oscillation from its successive extrema (logarithmic decrement).

    Parameters
    ----------
    t, signal : array_like (N,)
        Uniformly sampled.
    t_start, t_end : float, optional
        Window.
    final_value : float, optional
        The value the signal settles to; by default the mean of the last 10 % of the window.
    min_peaks : int
        Fewest extrema to fit.
    min_relative_peak : float
        Extrema smaller than this fraction of the largest are ignored (numerical floor).
    relative_hysteresis : float
        Hysteresis of the zero crossings as a fraction of the largest deviation: a half-cycle
        starts only when the deviation crosses this level with the opposite sign, which
        rejects noise wiggles around zero.

    Returns
    -------
    EnvelopeDecay

    Raises
    ------
    IdentificationError
        Fewer than ``min_peaks`` extrema.

    Notes
    -----
    A single lightly damped mode ``a exp(sigma t) cos(omega t)`` has extrema of ``|.|`` spaced
    by ``pi/omega`` whose logarithm falls on a line of slope ``sigma`` (to first order in the
    damping ratio). Several modes of similar size bias it: prefer :func:`dominant_mode` and use
    this as an independent check. Each extremum is refined by a parabola through three samples.
    """
    t, signal, step = _window(t, signal, t_start, t_end)
    deviation = signal - _final_value(signal, final_value)
    magnitude = np.abs(deviation)
    index = _half_cycle_extrema(deviation, relative_hysteresis * magnitude.max())
    if index.size and magnitude.max() > 0:
        index = index[magnitude[index] >= min_relative_peak * magnitude.max()]
    if index.size < min_peaks:
        raise IdentificationError(f"{index.size} extrema found; at least {min_peaks} are needed "
                                  "(is the signal oscillatory over this window?)")
    left, centre, right = magnitude[index - 1], magnitude[index], magnitude[index + 1]
    curvature = left - 2 * centre + right
    offset = np.where(curvature != 0, 0.5 * (left - right) / np.where(curvature == 0, 1,
                                                                     curvature), 0.0)
    peak_times = t[index] + offset * step
    peak_values = centre - 0.25 * (left - right) * offset
    slope, _ = np.polyfit(peak_times, np.log(peak_values), 1)
    half_period = float(np.mean(np.diff(peak_times)))
    omega = np.pi / half_period
    decay_rate = float(-slope)
    return EnvelopeDecay(decay_rate=decay_rate, frequency_hz=omega / (2 * np.pi),
                         damping_ratio=decay_rate / float(np.hypot(decay_rate, omega)),
                         peak_times=peak_times, peak_values=peak_values)


def settling_time(t, signal, band=0.02, *, t_start=None, final_value=None,
                  relative=True) -> float:
    """Time after which ``signal`` stays within ``band`` of its final value.

    Parameters
    ----------
    t, signal : array_like (N,)
    band : float
        Half-width of the band: a fraction of the largest deviation from the final value after
        ``t_start`` when ``relative`` (2 % by default, the usual control-engineering figure),
        else in signal units.
    t_start : float, optional
        Ignore samples before this time (e.g. the end of the disturbance).
    final_value : float, optional
        By default the mean of the last 10 % of the samples.
    relative : bool

    Returns
    -------
    float
        Absolute time (s) of the first sample from which the signal never leaves the band;
        ``t_start`` (or the first time) when it never leaves it, ``inf`` when the last sample
        is outside it (not settled within the record).
    """
    t = np.asarray(t, dtype=float)
    signal = np.asarray(signal, dtype=float)
    if t.ndim != 1 or signal.shape != t.shape or t.size < 2:
        raise IdentificationError("t and signal must be 1-d arrays of one length (>= 2)")
    if band <= 0:
        raise IdentificationError("band must be positive")
    if t_start is not None:
        keep = t >= t_start - 1e-12
        t, signal = t[keep], signal[keep]
        if t.size < 2:
            raise IdentificationError("fewer than 2 samples after t_start")
    deviation = np.abs(signal - _final_value(signal, final_value))
    width = band * deviation.max() if relative else band
    outside = np.flatnonzero(deviation > width)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == t.size - 1:
        return float("inf")
    return float(t[outside[-1] + 1])


__all__ = ["DominantMode", "EnvelopeDecay", "IdentificationError", "ModalFit",
           "dominant_mode", "matrix_pencil", "multichannel_matrix_pencil", "oscillation_envelope_decay", "settling_time"]
