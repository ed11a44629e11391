"""Figures that any plant's results can use (matplotlib, non-interactive Agg backend): eigenvalue
maps, and the frequency responses of a full and a reduced controller side by side (the paper's
Fig. 6)."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..errors import ReductionError
from ..lti.norms import frequency_response
from ..types import LinearModel
from .plots import ELECTROMECHANICAL_BAND_HZ, plot_bode, plot_eigenvalues

#: Default frequency grid of the comparisons, Hz (covers washout, electromechanical modes and
#: the fast controller poles of an LMI design).
DEFAULT_FREQUENCIES_HZ = np.logspace(-3, 3, 600)


def map_window(modes: Sequence[complex], base=((-1.5, 0.3), (0.0, 10.0)), margin: float = 0.15
               ) -> tuple[tuple[float, float], tuple[float, float]]:
    """``(real_range, imag_range)`` of an eigenvalue map: the ``base`` window (the
    electromechanical band of the paper's Figs. 5 and 7; fast exciter and TCSC poles at -100
    1/s would squash it) grown to show every one of ``modes`` with a ``margin``."""
    (re_lo, re_hi), (im_lo, im_hi) = base
    modes = np.asarray(list(modes), complex)
    if modes.size:
        span_re = max(re_hi - re_lo, float(np.ptp(modes.real)))
        re_lo = min(re_lo, float(modes.real.min()) - margin * span_re)
        re_hi = max(re_hi, float(modes.real.max()) + margin * span_re)
        im_hi = max(im_hi, float(modes.imag.max()) * (1 + margin))
    return (re_lo, re_hi), (im_lo, im_hi)


def save(figure, path, dpi: int = 120):
    """Write ``figure`` (from :mod:`tcscframe.report.plots`) to ``path`` (format from the
    suffix; parent folders created), or as PNG into ``path`` when it is a binary file object
    (a figure drawn in a worker travels back as bytes); return ``path``."""
    if hasattr(path, "write"):
        figure.savefig(path, format="png", dpi=dpi)
        return path
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)
    return path


def map_figure(record: Mapping, path) -> Path:
    """:func:`tcscframe.report.plots.plot_damping_map` of one robustness map's record (an
    entry of ``result.json``'s ``maps``), saved at ``path``."""
    from .plots import plot_damping_map

    return save(plot_damping_map(record), path, dpi=110)


def eigenvalue_map(models_or_eigs_by_name: Mapping[str, object], min_damping_ratio: float,
                   path, title: str = "", real_range: tuple[float, float] | None = None,
                   imag_range: tuple[float, float] | None = None,
                   annotations: Mapping[str, complex] | None = None) -> Path:
    """:func:`tcscframe.report.plots.plot_eigenvalues` saved as a PNG file at ``path``;
    returns the path."""
    return save(plot_eigenvalues(models_or_eigs_by_name, min_damping_ratio, title,
                                 real_range, imag_range, annotations), path)


__all__ = ["bode_comparison_figure", "eigenvalue_map", "frequency_response_comparison",
           "map_window", "save"]


def _magnitude_phase(response):
    magnitude_db = 20.0 * np.log10(np.maximum(np.abs(response), 1e-300))
    phase_deg = np.degrees(np.unwrap(np.angle(response), axis=0))
    return magnitude_db, phase_deg


def frequency_response_comparison(full: LinearModel, reduced: LinearModel,
                                  frequencies_hz=None) -> dict[str, np.ndarray]:
    """The numbers behind a Bode comparison of a full and a reduced controller.

    Parameters
    ----------
    full, reduced : LinearModel
        Same inputs and outputs.
    frequencies_hz : array_like, optional
        Default :data:`DEFAULT_FREQUENCIES_HZ` (1 mHz to 1 kHz).

    Returns
    -------
    dict of ndarray
        ``frequency_hz`` (k,); ``magnitude_db_full``, ``phase_deg_full``,
        ``magnitude_db_reduced``, ``phase_deg_reduced`` (k, p, m) with phases unwrapped along
        frequency; ``absolute_error`` ``|G - Gr|`` and ``relative_error`` ``|G - Gr| / |G|``
        (k, p, m), per channel.
    """
    if (full.n_inputs, full.n_outputs) != (reduced.n_inputs, reduced.n_outputs):
        raise ReductionError("the full and reduced models have different numbers of inputs or "
                             "outputs")
    frequencies = np.asarray(DEFAULT_FREQUENCIES_HZ if frequencies_hz is None
                             else frequencies_hz, dtype=float)
    if frequencies.ndim != 1 or frequencies.size == 0 or np.any(frequencies < 0):
        raise ReductionError("frequencies_hz must be a non-empty 1-d array of frequencies >= 0")
    response_full = frequency_response(full, frequencies)
    response_reduced = frequency_response(reduced, frequencies)
    mag_full, phase_full = _magnitude_phase(response_full)
    mag_reduced, phase_reduced = _magnitude_phase(response_reduced)
    error = np.abs(response_full - response_reduced)
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = error / np.abs(response_full)
    return {"frequency_hz": frequencies, "magnitude_db_full": mag_full,
            "phase_deg_full": phase_full, "magnitude_db_reduced": mag_reduced,
            "phase_deg_reduced": phase_reduced, "absolute_error": error,
            "relative_error": relative}


def bode_comparison_figure(full: LinearModel, reduced_by_label: Mapping[str, LinearModel],
                           path, frequencies_hz=None, title: str = "",
                           band_hz=ELECTROMECHANICAL_BAND_HZ):
    """:func:`tcscframe.report.plots.plot_bode` of the full and reduced controllers saved at
    ``path`` (format from the suffix). Returns the numbers behind the figure:
    ``{label: frequency_response_comparison(...)}``."""
    save(plot_bode(full, reduced_by_label, frequencies_hz, title, band_hz), path, dpi=100)
    return {label: frequency_response_comparison(full, model, frequencies_hz)
            for label, model in reduced_by_label.items()}
