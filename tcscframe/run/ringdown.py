"""Part of the ``simulate`` stage: the damping identified from each nonlinear ring-down against
the linear prediction (``simulation.ring_downs``).

For each window of :class:`tcscframe.schema.RingDownSpec` and each simulated run:

1. **The prediction**: the linear model of the *simulated* plant (its ``plant_parameters``
   included) with the run's controller in the loop (:func:`tcscframe.lti.loops.closed_loop`),
   either at a named operating point (its equilibrium) or, with ``operating_point:
   trajectory``, on the simulated trajectory itself: the plant after the window's last event
   linearised at the simulated states and inputs averaged over the first
   ``trajectory_average_s`` of the window (:mod:`tcscframe.run.trajectory`). After a topology
   event without governors the system does not sit at the load flow of the new topology (same
   mechanical powers and exciter references: it drifts), so the plant's own Jacobian on the
   trajectory is what its small oscillations obey.
2. **Which modes the signal shows**: for each eigenvalue ``lambda_i`` (``omega > 0``) in the
   band, the free response of the linear model from the simulated state at the window's start
   predicts the amplitude ``a_i = 2 |c v_i| |w_i^H dx0|`` of that mode in the signal
   (``v_i``, ``w_i`` right and left eigenvectors normalised by ``|w_i^H v_i|``; ``dx0`` the
   simulated plant and controller states minus the model's point) and its RMS over the
   window, ``a_i sqrt((exp(2 sigma_i T) - 1) / (4 sigma_i T))``. A mode is *observed* when
   its RMS is at least ``min_relative_amplitude`` (10 %) of the largest in the band; the
   others are reported and not compared: a mode the signal does not carry over the window
   (a small residue, or so heavily damped that it is gone within a cycle) cannot be
   identified from it.
3. **Which identified mode is which**: every mode of the window is identified at once by the
   matrix pencil with its order chosen by the singular values (Hua & Sarkar 1990,
   :func:`tcscframe.analysis.identification.matrix_pencil`); the observed linear modes and the
   identified oscillatory modes are paired one to one by the smallest total distance in the
   complex plane (:func:`scipy.optimize.linear_sum_assignment`), and a pair farther apart than
   ``pairing_distance * |lambda_i|`` is refused (reported as not identified).

**Several signals** (``with_signals``, ``reference``): the window's signals, each minus the
mean of the ``reference`` signals, are fitted jointly by the multi-channel pencil
(:func:`tcscframe.analysis.identification.multichannel_matrix_pencil`; Trudnowski, Johnson &
Hauer 1999), and the prediction takes the same combinations of the loop's rows; a mode's
amplitude and RMS are then the root-sum-square over the signals, as the stacked fit weighs
every signal's samples alike. Two close modes that one signal cannot separate have shapes of
their own across several machines, and speeds relative to a group's mean carry no drift
common to the group.

Each pair's damping difference (identified minus linear) is compared with
``damping_tolerance``; the window agrees when every observed mode is paired and agrees. A
small-signal model is only a prediction of a nonlinear response near its operating point: the
comparison is what says that the designed damping is the damping the plant shows (Kundur
1994, sec. 12.9).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..errors import ModelError, at_operating_point
from ..types import LinearModel, OperatingPoint

TRAJECTORY = "trajectory"


def _point_models(context, spec) -> dict[str, tuple[LinearModel, np.ndarray]]:
    """The simulated plant's linear model and equilibrium states at every named operating
    point a window uses (one equilibrium and linearisation each, the experiment's
    lineariser)."""
    experiment = context.experiment
    plant = context.plant(spec.plant_parameters)
    lineariser = context.registry.create("lineariser", experiment.lineariser.name,
                                         experiment.lineariser.parameters)
    points = {op.name: op for op in experiment.operating_points}
    models = {}
    for name in dict.fromkeys(ring.operating_point for ring in spec.ring_downs):
        if name == TRAJECTORY:
            continue
        point = points[name]
        with at_operating_point(name):
            equilibrium = plant.equilibrium(OperatingPoint(name, point.parameters))
            models[name] = (lineariser.linearise(plant, equilibrium),
                            np.asarray(equilibrium.x, float))
    return models


def _loop(model: LinearModel, controller: LinearModel | None) -> LinearModel:
    from ..lti.loops import closed_loop

    return model if controller is None else closed_loop(model, controller)


def _mode(s: complex) -> dict:
    return {"eigenvalue": [float(s.real), float(s.imag)], "frequency_hz": s.imag / (2 * np.pi),
            "damping_ratio": float(-s.real / abs(s))}


def _signal_row(loop: LinearModel, name: str) -> np.ndarray:
    """The row ``c`` with ``signal = c x`` of the free linear response (an output or a
    state of the loop)."""
    if name in loop.output_names:
        return np.asarray(loop.C[loop.output_names.index(name)], float)
    if name in loop.state_names:
        return np.eye(loop.n_states)[loop.state_names.index(name)]
    raise KeyError(f"no signal {name!r} in the linear model")


def predicted_amplitudes(loop: LinearModel, signal, deviation: np.ndarray, band_hz):
    """The linear model's oscillatory eigenvalues in the band and the amplitude of each in
    the free response of ``signal`` from the state ``deviation``.

    Parameters
    ----------
    loop : LinearModel
        The (closed-loop) model.
    signal : str or ndarray (n,) or (m, n)
        An output or state of ``loop``, or the rows ``c`` of the signals (``signal = c x``).
    deviation : ndarray (n,)
        Initial state minus the model's point, in the loop's states.
    band_hz : (float, float)

    Returns
    -------
    eigenvalues : ndarray of complex
        ``omega > 0``, in the band.
    amplitudes : ndarray
        ``2 |c v_i| |w_i^H dx0|`` (signal units): the peak of that mode's cosine at the start;
        ``(K, m)`` for ``m`` rows.
    """
    import scipy.linalg as sla

    rows = _signal_row(loop, signal) if isinstance(signal, str) else np.asarray(signal, float)
    values, left, right = sla.eig(loop.A, left=True, right=True)
    low, high = (2 * np.pi * f for f in band_hz)
    keep = np.flatnonzero((values.imag > 0) & (values.imag >= low) & (values.imag <= high))
    out = []
    for i in keep:
        v, w = right[:, i], left[:, i]
        out.append(2 * np.abs(rows @ v) * abs(w.conj() @ deviation) / abs(w.conj() @ v))
    shape = (0,) + rows.shape[:-1]
    return values[keep], np.asarray(out, float).reshape((-1,) + rows.shape[:-1]) if out \
        else np.zeros(shape)


def _channels(ring, sim, loop: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """The window's fitted signals, ``(N, m)``: ``signal`` then ``with_signals``, each minus
    the mean of ``reference``; and their rows ``(m, n)`` in the loop's states."""
    names = [ring.signal, *ring.with_signals]
    data = np.column_stack([sim.signal(name) for name in names])
    rows = np.array([_signal_row(loop, name) for name in names])
    if ring.reference:
        data = data - np.mean([sim.signal(name) for name in ring.reference], axis=0)[:, None]
        rows = rows - np.mean([_signal_row(loop, name) for name in ring.reference], axis=0)
    return data, rows


def window_rms(eigenvalue: complex, amplitude: float, duration: float) -> float:
    """RMS over ``[0, duration]`` of ``amplitude exp(sigma t) cos(omega t)`` (the cosine
    averaged out): ``amplitude sqrt((exp(2 sigma T) - 1) / (4 sigma T))``."""
    rate = 2 * eigenvalue.real * duration
    factor = np.expm1(rate) / rate if abs(rate) > 1e-12 else 1.0
    return float(amplitude * np.sqrt(factor / 2))


def _pairs(identified: np.ndarray, linear: np.ndarray, observed: np.ndarray, ring) -> list:
    """Observed linear eigenvalues paired one to one with identified ones (the smallest total
    distance), a pair farther than ``pairing_distance |lambda|`` refused."""
    from scipy.optimize import linear_sum_assignment

    out = [None] * linear.size
    rows = np.flatnonzero(observed)
    if rows.size and identified.size:
        distance = np.abs(linear[rows, None] - identified[None, :])
        chosen_rows, chosen_cols = linear_sum_assignment(distance)
        for r, c in zip(chosen_rows, chosen_cols):
            if distance[r, c] <= ring.pairing_distance * abs(linear[rows[r]]):
                out[rows[r]] = identified[c]
    return out


def _window_record(ring) -> dict:
    """The fields of a window's comparison that come from its specification."""
    joint = {key: list(getattr(ring, key)) for key in ("with_signals", "reference")
             if getattr(ring, key)}
    return {"label": ring.label, "signal": ring.signal, **joint, "window_s": list(ring.window_s),
            "band_hz": list(ring.band_hz), "operating_point": ring.operating_point,
            "damping_tolerance": ring.damping_tolerance, "modes": []}


def compare_ring_down(sim, ring, loop: LinearModel, point: np.ndarray) -> dict:
    """One window of one run: every observed linear mode in the band with its identified
    counterpart and their damping difference (identified minus linear, a fraction).

    Parameters
    ----------
    sim : SimulationResult
    ring : RingDownSpec
    loop : LinearModel
        The prediction, the run's controller in the loop (states: plant then controller).
    point : ndarray
        The loop's point (plant and controller states) that ``sim``'s state at the window's
        start deviates from.
    """
    from ..analysis.identification import IdentificationError, multichannel_matrix_pencil

    out = _window_record(ring)
    try:
        data, rows = _channels(ring, sim, loop)
        fit = multichannel_matrix_pencil(
            sim.t, data, t_start=ring.window_s[0], t_end=ring.window_s[1],
            singular_value_tolerance=ring.singular_value_tolerance)
        start = int(np.searchsorted(sim.t, ring.window_s[0] - 1e-12))
        state = np.concatenate([sim.x[start], sim.xc[start]]) if sim.xc.size else sim.x[start]
        if state.size != point.size or point.size != loop.n_states:
            raise KeyError(f"{state.size} simulated states, {loop.n_states} in the linear "
                           "model")
        linear, per_signal = predicted_amplitudes(loop, rows, state - point, ring.band_hz)
    except (IdentificationError, KeyError) as exc:  # KeyError: a signal or state missing
        message = exc.args[0] if exc.args else str(exc)  # a KeyError's str() quotes it
        return {**out, "error": str(message), "agrees": False}
    out["fit_residual"] = fit.residual
    if linear.size == 0:
        return {**out, "error": "the linear model has no mode in the band", "agrees": False}
    # several signals: a mode's amplitude and RMS are the root-sum-square over them (the
    # stacked fit weighs every signal's samples alike)
    amplitude = (per_signal[:, 0] if per_signal.shape[1] == 1
                 else np.sqrt(np.sum(per_signal ** 2, axis=1)))
    duration = ring.window_s[1] - ring.window_s[0]
    rms = np.array([window_rms(complex(s), a, duration) for s, a in zip(linear, amplitude)])
    observed = rms >= ring.min_relative_amplitude * rms.max()
    candidates = fit.eigenvalues[fit.eigenvalues.imag > 0]
    paired = _pairs(candidates, linear, observed, ring)
    for i in np.argsort(linear.imag):
        entry = {"linear": _mode(complex(linear[i])), "predicted_amplitude": float(amplitude[i]),
                 "predicted_rms": float(rms[i]), "observed": bool(observed[i])}
        if observed[i] and paired[i] is not None:
            s = complex(paired[i])
            b = fit.residues[np.flatnonzero(fit.eigenvalues == s)[0]]
            entry["identified"] = {**_mode(s), "amplitude": 2 * float(np.linalg.norm(b))}
            entry["distance"] = float(abs(s - linear[i]) / abs(linear[i]))
            entry["damping_difference"] = (entry["identified"]["damping_ratio"]
                                           - entry["linear"]["damping_ratio"])
            entry["agrees"] = bool(abs(entry["damping_difference"]) <= ring.damping_tolerance)
        else:
            entry["agrees"] = not observed[i]
        out["modes"].append(entry)
    compared = [m for m in out["modes"] if m["observed"]]
    out["agrees"] = all(m["agrees"] for m in compared)
    if any("identified" not in m for m in compared):
        out["error"] = (f"an observed mode has no identified mode within "
                        f"{ring.pairing_distance:g} |s|")
    return out


def _prediction(context, spec, ring, sim, controller, point_models):
    """(closed loop, its point) of one window: at the named operating point, or on the
    trajectory (:func:`tcscframe.run.trajectory.trajectory_model`)."""
    if ring.operating_point != TRAJECTORY:
        model, x_eq = point_models[ring.operating_point]
        n_c = 0 if controller is None else controller.n_states
        return _loop(model, controller), np.concatenate([x_eq, np.zeros(n_c)])
    from .trajectory import trajectory_model

    model, x_mean, xc_mean = trajectory_model(context, spec, ring, sim)
    return _loop(model, controller), np.concatenate([x_mean, xc_mean])


def ring_down_comparisons(context, simulations: Mapping, controllers: Mapping) -> dict:
    """``{run label: [comparison per window]}`` for the simulations of the run (``controllers``:
    the controller of each run label, None for the open loop); empty without windows."""
    spec = context.experiment.simulation
    if not spec.ring_downs:
        return {}
    point_models = _point_models(context, spec)
    out = {}
    for label, sim in simulations.items():
        controller = controllers.get(label)
        out[label] = []
        for ring in spec.ring_downs:
            try:
                loop, point = _prediction(context, spec, ring, sim, controller, point_models)
            except ModelError as exc:  # no trajectory there (a truncated run): this window's
                out[label].append({**_window_record(ring), "error": str(exc), "agrees": False})
                continue
            out[label].append(compare_ring_down(sim, ring, loop, point))
    return out


__all__ = ["TRAJECTORY", "compare_ring_down", "predicted_amplitudes", "ring_down_comparisons"]
