"""Whether a controller could be installed as it is: the properties a utility checks before a
stabiliser goes on a unit (Kundur 1994, section 12.5; IEEE Std 421.5-2016, annex H).

- **washout / DC gain**: a steady offset of the measured speed or power (an off-nominal
  frequency, a new dispatch) must not move the actuator for ever: the gain at s = 0 is zero;
- **stability of the controller itself**: an unstable controller runs away as soon as the loop
  is opened (a limit reached, a signal lost);
- **peak gain over the electromechanical band**: the actuator effort per unit of measurement
  noise where the controller is meant to act.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..lti.leadlag import BAND_HZ, band_frequencies
from ..lti.norms import frequency_response
from ..types import LinearModel

#: A controller has a washout when ``||F(0)||`` is at most this fraction of its peak gain over
#: the band (a structural zero at the origin leaves only rounding, ~1e-12).
WASHOUT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class DeployabilityCheck:
    """The deployability properties of one controller.

    Parameters
    ----------
    order : int
        Number of states.
    dc_gain : float or None
        ``||F(0)||`` (spectral norm; output units per input unit); None when the controller has
        a pole at the origin (infinite DC gain).
    has_washout : bool
        ``dc_gain <= WASHOUT_TOLERANCE * peak_gain``.
    max_pole_real_part : float
        Largest real part of the controller's poles, 1/s (-inf for a static gain).
    stable : bool
        Every pole in the open left half-plane.
    peak_gain : float
        ``max ||F(j 2 pi f)||`` over ``band_hz``.
    peak_frequency_hz : float
        Where that peak is, Hz.
    band_hz : (float, float)
    """

    order: int
    dc_gain: float | None
    has_washout: bool
    max_pole_real_part: float
    stable: bool
    peak_gain: float
    peak_frequency_hz: float
    band_hz: tuple = BAND_HZ

    @property
    def problems(self) -> tuple[str, ...]:
        """What stands in the way of installing it, in words (empty: nothing)."""
        out = []
        if not self.has_washout:
            out.append("no washout: DC gain " + ("infinite (pole at the origin)"
                                                  if self.dc_gain is None
                                                  else f"{self.dc_gain:.3g}"))
        if not self.stable:
            out.append(f"the controller itself is unstable (pole real part "
                       f"{self.max_pole_real_part:+.3g} 1/s)")
        return tuple(out)

    def as_dict(self) -> dict:
        return {"order": self.order, "dc_gain": self.dc_gain, "has_washout": self.has_washout,
                "max_pole_real_part": self.max_pole_real_part, "stable": self.stable,
                "peak_gain_in_band": self.peak_gain,
                "peak_gain_frequency_hz": self.peak_frequency_hz,
                "band_hz": list(self.band_hz), "problems": list(self.problems)}


def check_deployability(controller: LinearModel, band_hz=BAND_HZ) -> DeployabilityCheck:
    """The :class:`DeployabilityCheck` of ``controller`` (any number of inputs and outputs)."""
    A, B, C, D = controller.A, controller.B, controller.C, controller.D
    poles = np.linalg.eigvals(A) if controller.n_states else np.zeros(0)
    max_real = float(np.max(poles.real)) if poles.size else -np.inf
    f = band_frequencies(band_hz)
    gains = np.linalg.norm(frequency_response(controller, f), 2, axis=(1, 2))
    k = int(np.argmax(gains))
    peak = float(gains[k])
    if poles.size and np.min(np.abs(poles)) < 1e-12 * max(1.0, float(np.max(np.abs(poles)))):
        dc_gain = None
    else:
        static = D - C @ np.linalg.solve(A, B) if controller.n_states else D
        dc_gain = float(np.linalg.norm(static, 2))
    has_washout = dc_gain is not None and dc_gain <= WASHOUT_TOLERANCE * max(peak, 1e-300)
    return DeployabilityCheck(controller.order, dc_gain, bool(has_washout), max_real,
                              bool(max_real < 0), peak, float(f[k]), tuple(band_hz))


__all__ = ["DeployabilityCheck", "WASHOUT_TOLERANCE", "check_deployability"]
