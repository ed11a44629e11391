"""Part of the ``simulate`` stage: the damping identified from each nonlinear ring-down against
the linear prediction (``simulation.ring_downs``).

For each window of :class:`tcscframe.schema.RingDownSpec` and each simulated run, the dominant
oscillation of the signal in the band is identified by the matrix pencil method
(:func:`tcscframe.analysis.identification.dominant_mode`), and paired with the nearest
eigenvalue in the band of the linear model of the *simulated* plant (its
``plant_parameters`` included) at the window's operating point, with the run's controller in
the loop (:func:`tcscframe.lti.loops.closed_loop`). A small-signal model is only a
prediction of a nonlinear response near its equilibrium: the comparison is what says that the
designed damping is the damping the plant shows (Kundur 1994, sec. 12.9; Hua & Sarkar 1990
for the identification).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..errors import at_operating_point
from ..types import LinearModel, OperatingPoint


def _linear_models(context, spec) -> dict[str, LinearModel]:
    """The simulated plant's linear model at every operating point a window names (one
    equilibrium and linearisation each, with the experiment's lineariser)."""
    experiment = context.experiment
    plant = context.plant(spec.plant_parameters)
    lineariser = context.registry.create("lineariser", experiment.lineariser.name,
                                         experiment.lineariser.parameters)
    points = {op.name: op for op in experiment.operating_points}
    models = {}
    for name in dict.fromkeys(ring.operating_point for ring in spec.ring_downs):
        point = points[name]
        with at_operating_point(name):
            equilibrium = plant.equilibrium(OperatingPoint(name, point.parameters))
            models[name] = lineariser.linearise(plant, equilibrium)
    return models


def _loop_eigenvalues(model: LinearModel, controller: LinearModel | None) -> np.ndarray:
    from ..lti.loops import closed_loop

    loop = model if controller is None else closed_loop(model, controller)
    return np.linalg.eigvals(loop.A)


def _mode(s: complex) -> dict:
    return {"eigenvalue": [float(s.real), float(s.imag)], "frequency_hz": s.imag / (2 * np.pi),
            "damping_ratio": float(-s.real / abs(s))}


def compare_ring_down(sim, ring, eigenvalues: np.ndarray) -> dict:
    """One window of one run: the identified dominant mode, the nearest linear eigenvalue in
    the band, and their damping difference (identified minus linear, a fraction)."""
    from ..analysis.identification import IdentificationError, dominant_mode

    out = {"label": ring.label, "signal": ring.signal, "window_s": list(ring.window_s),
           "band_hz": list(ring.band_hz), "operating_point": ring.operating_point,
           "damping_tolerance": ring.damping_tolerance}
    low, high = (2 * np.pi * f for f in ring.band_hz)
    in_band = eigenvalues[(eigenvalues.imag >= low) & (eigenvalues.imag <= high)]
    try:
        mode = dominant_mode(sim.t, sim.signal(ring.signal), t_start=ring.window_s[0],
                             t_end=ring.window_s[1], min_frequency_hz=ring.band_hz[0],
                             max_frequency_hz=ring.band_hz[1])
    except (IdentificationError, KeyError) as exc:  # KeyError: a signal the run did not record
        return {**out, "error": str(exc).strip('"'), "agrees": False}
    out["identified"] = {**_mode(mode.eigenvalue), "amplitude": mode.amplitude,
                         "fit_residual": mode.residual}
    if in_band.size == 0:
        return {**out, "error": "the linear model has no mode in the band", "agrees": False}
    nearest = complex(in_band[np.argmin(np.abs(in_band - mode.eigenvalue))])
    out["linear"] = _mode(nearest)
    difference = mode.damping_ratio - out["linear"]["damping_ratio"]
    out["damping_difference"] = difference
    out["agrees"] = bool(abs(difference) <= ring.damping_tolerance)
    return out


def ring_down_comparisons(context, simulations: Mapping, controllers: Mapping) -> dict:
    """``{run label: [comparison per window]}`` for the simulations of the run (``controllers``:
    the controller of each run label, None for the open loop); empty without windows."""
    spec = context.experiment.simulation
    if not spec.ring_downs:
        return {}
    models = _linear_models(context, spec)
    out = {}
    for label, sim in simulations.items():
        eigenvalues = {name: _loop_eigenvalues(model, controllers.get(label))
                       for name, model in models.items()}
        out[label] = [compare_ring_down(sim, ring, eigenvalues[ring.operating_point])
                      for ring in spec.ring_downs]
    return out


__all__ = ["compare_ring_down", "ring_down_comparisons"]
