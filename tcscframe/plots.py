"""Figures that any plant's results can use (matplotlib, non-interactive Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np

from .types import LinearModel


def _eigenvalues(item) -> np.ndarray:
    if isinstance(item, LinearModel):
        return item.poles()
    return np.asarray(item, complex).ravel()


def eigenvalue_map(models_or_eigs_by_name: Mapping[str, object], min_damping_ratio: float,
                   path, title: str = "", real_range: tuple[float, float] | None = None,
                   imag_range: tuple[float, float] | None = None,
                   annotations: Mapping[str, complex] | None = None) -> Path:
    """Eigenvalues of several models on one complex-plane map, with the ``zeta = zeta_0`` line.

    Like Fig. 5 of Kuiava et al. (2007): real part (1/s) against imaginary part (rad/s), upper
    half plane only (conjugates carry no extra information), one marker per model.

    Parameters
    ----------
    models_or_eigs_by_name : mapping name -> LinearModel or array of eigenvalues
    min_damping_ratio : float
        zeta_0; the line ``Re s = -zeta_0 / sqrt(1 - zeta_0^2) Im s`` is drawn.
    path : str or Path
        PNG file to write (parent directories are created).
    title : str
    real_range, imag_range : (low, high), optional
        Axis limits; by default every eigenvalue with ``Im >= 0`` is shown.
    annotations : mapping label -> complex, optional
        Text labels placed next to points of the plane (e.g. ``{"inter-area mode": s}``, with
        ``s`` from :func:`tcscframe.modal.electromechanical_modes`).

    Returns
    -------
    Path
        The file written.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if not 0.0 <= min_damping_ratio < 1.0:
        raise ValueError("min_damping_ratio must lie in [0, 1)")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure, axes = plt.subplots(figsize=(7, 5))
    markers = "o^sDvP*Xh<>"
    top, left = 1.0, -1.0
    for k, (name, item) in enumerate(models_or_eigs_by_name.items()):
        eigs = _eigenvalues(item)
        eigs = eigs[eigs.imag >= 0]
        if imag_range is not None:
            eigs = eigs[(eigs.imag >= imag_range[0]) & (eigs.imag <= imag_range[1])]
        if real_range is not None:
            eigs = eigs[(eigs.real >= real_range[0]) & (eigs.real <= real_range[1])]
        axes.plot(eigs.real, eigs.imag, markers[k % len(markers)], fillstyle="none",
                  label=str(name))
        if eigs.size:
            top, left = max(top, eigs.imag.max()), min(left, eigs.real.min())
    top = imag_range[1] if imag_range is not None else top * 1.05
    slope = min_damping_ratio / np.sqrt(1.0 - min_damping_ratio ** 2)
    axes.plot([0.0, -slope * top], [0.0, top], "k--",
              label=f"damping ratio {min_damping_ratio:.0%}")
    axes.axvline(0.0, color="0.6", linewidth=0.8)
    for label, point in (annotations or {}).items():
        point = complex(point)
        axes.annotate(label, (point.real, point.imag), textcoords="offset points",
                      xytext=(8, 8), fontsize="small")
    if real_range is not None:
        axes.set_xlim(*real_range)
    if imag_range is not None:
        axes.set_ylim(*imag_range)
    axes.set_xlabel("real (1/s)")
    axes.set_ylabel("imaginary (rad/s)")
    axes.set_title(title)
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="small")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path


__all__ = ["eigenvalue_map"]
