"""A discrete-time version of a controller for a digital implementation: Tustin's (bilinear)
transformation with prewarping at the mode of interest, so that the discrete controller's
gain and phase equal the continuous one's exactly at that frequency (Franklin, Powell &
Workman, *Digital Control of Dynamic Systems*, 3rd ed., section 6.3.2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..types import LinearModel
from .norms import transfer_function_at

#: Fraction of the Nyquist frequency up to which the discrete response is compared with the
#: continuous one (the band a digital controller is expected to reproduce).
NYQUIST_FRACTION = 0.2

#: Lowest frequency of the comparison, Hz (below the electromechanical band and a washout's
#: corner).
LOWEST_FREQUENCY_HZ = 0.01


@dataclass(frozen=True)
class DiscreteController:
    """``x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]`` sampled every ``dt`` seconds.

    ``max_relative_error`` is ``max_f ||F_d(e^{j 2 pi f dt}) - F(j 2 pi f)|| / max_f ||F||``
    (spectral norms) over ``LOWEST_FREQUENCY_HZ <= f <= band_hz[1]`` = ``NYQUIST_FRACTION`` of
    the Nyquist frequency."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    prewarp_hz: float
    method: str
    max_relative_error: float
    band_hz: tuple

    def response(self, frequencies_hz) -> np.ndarray:
        z = np.exp(2j * np.pi * np.asarray(frequencies_hz, float) * self.dt)
        return transfer_function_at((self.A, self.B, self.C, self.D), z)

    def summary(self) -> dict:
        return {"sample_rate_hz": 1.0 / self.dt, "dt_s": self.dt, "method": self.method,
                "prewarp_hz": self.prewarp_hz, "max_relative_error": self.max_relative_error,
                "band_hz": list(self.band_hz)}


def comparison_frequencies(sample_rate_hz: float) -> np.ndarray:
    top = NYQUIST_FRACTION * sample_rate_hz / 2
    return np.logspace(np.log10(LOWEST_FREQUENCY_HZ), np.log10(top), 400)


def tustin_prewarped(model: LinearModel, dt: float, prewarp_rad_s: float):
    """``(A, B, C, D)`` of Tustin's transformation of ``model`` with sample time ``dt`` (s)
    prewarped at ``prewarp_rad_s`` (rad/s): the bilinear map with the warped sample time
    ``2 tan(w dt / 2) / w`` (Franklin, Powell & Workman, section 6.3.2).

    The same operations as python-control's ``sample_system(..., method="bilinear",
    prewarp_frequency=w)`` and the ``gbt`` branch (``alpha = 1/2``) of
    ``scipy.signal.cont2discrete`` it calls, written out because importing those two packages
    took longer (about 1 s) than every other part of a run's deployment files together."""
    from scipy import linalg

    a, b, c, d = (np.asarray(m, float) for m in (model.A, model.B, model.C, model.D))
    warped = 2 * np.tan(prewarp_rad_s * dt / 2) / prewarp_rad_s
    alpha = 0.5
    eye = np.eye(a.shape[0])
    ima = eye - alpha * warped * a
    ad = linalg.solve(ima, eye + (1.0 - alpha) * warped * a)
    bd = linalg.solve(ima, warped * b)
    cd = linalg.solve(ima.transpose(), c.transpose()).transpose()
    dd = d + alpha * np.dot(c, bd)
    return ad, bd, cd, dd


def discretise(model: LinearModel, sample_rate_hz: float, prewarp_hz: float) -> \
        DiscreteController:
    """Tustin's transformation of ``model`` at ``sample_rate_hz`` prewarped at ``prewarp_hz``
    (:func:`tustin_prewarped`), with its measured error against the continuous model below
    :data:`NYQUIST_FRACTION` of the Nyquist frequency.

    Raises
    ------
    ValueError
        The prewarping frequency not below the Nyquist frequency.
    """
    nyquist = sample_rate_hz / 2
    if not 0 < prewarp_hz < nyquist:
        raise ValueError(f"prewarping frequency {prewarp_hz:g} Hz must be between 0 and the "
                         f"Nyquist frequency {nyquist:g} Hz of the sample rate "
                         f"{sample_rate_hz:g} Hz")
    dt = 1.0 / sample_rate_hz
    A, B, C, D = tustin_prewarped(model, dt, 2 * np.pi * prewarp_hz)
    f = comparison_frequencies(sample_rate_hz)
    reference = transfer_function_at(model, 2j * np.pi * f)
    z = np.exp(2j * np.pi * f * dt)
    error = np.linalg.norm(transfer_function_at((A, B, C, D), z) - reference, 2, axis=(1, 2))
    scale = max(float(np.max(np.linalg.norm(reference, 2, axis=(1, 2)))),
                np.finfo(float).tiny)
    return DiscreteController(A, B, C, D, dt, float(prewarp_hz), "tustin (bilinear), prewarped",
                              float(np.max(error) / scale), (LOWEST_FREQUENCY_HZ, float(f[-1])))


__all__ = ["DiscreteController", "LOWEST_FREQUENCY_HZ", "NYQUIST_FRACTION",
           "comparison_frequencies", "discretise", "tustin_prewarped"]
