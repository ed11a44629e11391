"""Siting and signals: which actuators and which measured signals reach the target modes.

Given linear models of one plant at several operating points, each with many named candidate
inputs (exciter references, TCSC susceptances, SVC references...) and outputs (speeds, line
flows, bus angles...), :func:`rank_sites` measures, for every target mode and every candidate
*site* (an input driven from an output), at every operating point:

- the **geometric modal controllability** of input ``i``, ``c = |w^H b_i| / (|w| |b_i|)``, the
  cosine of the angle between the mode's left eigenvector ``w`` and the input's column, and
  the **geometric modal observability** of output ``j``, ``o = |c_j v| / (|c_j| |v|)``, with
  ``v`` the right eigenvector (Hamdan & Elabdalla 1988); both lie in [0, 1], are unchanged
  when an input or output is scaled, and their product ``c o`` is the *joint* measure;
- the **residue** ``R = c_j v w^H b_i / (w^H v)`` of the transfer function from ``u_i`` to
  ``y_j`` at the mode (Pagola, Perez-Arriaga & Verghese 1989): a gain ``K`` from ``y_j`` to
  ``u_i`` moves the eigenvalue by ``R K`` to first order, so ``|R|`` (in the signals' units,
  per second) says how far a unit gain moves it and ``arg R`` what phase the controller must
  supply to move it to the left.

The geometric measures depend on the state coordinates (a flux state in pu and an exciter
state in hundreds of pu see the same eigenvector very differently), so they are taken in one
common diagonal balancing of the models' state matrices (Parlett & Reinsch 1969:
:func:`tcscframe.lti.scaling.balance_polytope`, the coordinates of the pre-flight diagnosis
and of the LMIs); residues do not depend on the state coordinates at all. On the 68-bus model
the speeds' observabilities of the 0.39 Hz mode are 2e-3 unbalanced and 0.04-0.2 balanced.

A site must reach the mode at *every* condition, so each measure is its **worst case** (the
minimum) over the operating points. The sites are ranked per mode by the worst-case joint
measure (invariant to the scaling of each signal, which the residue is not: a TCSC
susceptance in pu and an exciter reference in pu are not commensurate); the residue is reported
beside it.

The target modes are taken from the first operating point (the reference) by
:func:`tcscframe.analysis.targets.classify_modes` -- electromechanical modes of the band,
classified by participation, rigid-body modes excluded (:mod:`tcscframe.analysis.rigid_body`)
-- and followed to every other point by eigenvector similarity (the matching of
:func:`tcscframe.analysis.targets.check_specification`). A mode is a target when the
engineer's specification selects it (:class:`tcscframe.analysis.targets.ModeSelector`) or,
without one, when its damping is below ``max_damping`` at some operating point.

:func:`propose_sites` then picks a small set of sites that reaches every target mode, greedily
(the classic approximation of set cover, Chvatal 1979): a site *reaches* a mode when its
worst-case joint measure is at least ``reach_fraction`` of the best candidate's for that mode
(and its controllability and observability are both above
:data:`tcscframe.analysis.diagnosis.STRUCTURAL_TOLERANCE`, the PBH rank test of the
diagnosis); each step takes the site reaching the most modes not yet reached (ties: the larger
sum of relative measures). With ``sites_per_mode`` k > 1 each mode is covered by up to k
distinct sites (as many of those that reach it as there are, at most k): the greedy rule of
set multicover, for modes that one device cannot move far enough (on the 39-bus system one
PSS on G9 reaches both modes below 1 Hz but cannot bring the inter-area mode from -2.8 % to
5 % with line 1-39 out; docs/pst-cases.md section 9). A mode that no candidate reaches is
reported as such, with every candidate's measures in the ranking. The reach is relative: the
best site available may still be a poor one (the 68-bus 0.79 Hz mode, docs/pst-cases.md),
which the residues tell.

References
----------
A. M. A. Hamdan, A. M. Elabdalla, "Geometric measures of modal controllability and
observability of power system models", Electric Power Systems Research 15 (1988) 147-155.
F. L. Pagola, I. J. Perez-Arriaga, G. C. Verghese, "On sensitivities, residues and
participations: applications to oscillatory stability analysis and control", IEEE Trans. Power
Systems 4 (1989) 278-285.
V. Chvatal, "A greedy heuristic for the set-covering problem", Mathematics of Operations
Research 4 (1979) 233-235.
B. N. Parlett, C. Reinsch, "Balancing a matrix for calculation of eigenvalues and
eigenvectors", Numerische Mathematik 13 (1969) 293-304.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ..lti.scaling import balance_polytope
from ..types import LinearModel, damping_ratio
from .diagnosis import STRUCTURAL_TOLERANCE
from .targets import ModeSelector, _match, classify_modes


@dataclass(frozen=True)
class TargetMode:
    """A target mode followed over the operating points.

    Parameters
    ----------
    label : str
        ``"<frequency> Hz <kind>"`` at the reference point.
    kind : str
        From the participation factors at the reference point.
    eigenvalues : tuple of complex
        The mode at each operating point (1/s), in the models' order.
    """

    label: str
    kind: str
    eigenvalues: tuple[complex, ...]

    @property
    def frequency_hz(self) -> float:
        return float(self.eigenvalues[0].imag / (2 * np.pi))

    @property
    def worst_damping(self) -> float:
        return float(np.min(damping_ratio(np.array(self.eigenvalues))))

    def as_dict(self) -> dict:
        return {"label": self.label, "kind": self.kind, "frequency_hz": self.frequency_hz,
                "worst_damping_ratio": self.worst_damping,
                "eigenvalues": [[lam.real, lam.imag] for lam in self.eigenvalues]}


@dataclass(frozen=True)
class SiteMeasure:
    """One site (input driven from output) for one target mode, worst case over the points.

    Parameters
    ----------
    mode : str
        The target mode's label.
    input, output : str
    controllability, observability, joint : float
        Geometric measures in [0, 1]: minimum over the operating points (``joint``: of the
        product at each point).
    residue : float
        Smallest ``|R|`` over the points (output units per input unit, per second).
    residue_angle_deg : float
        ``arg R`` at the point of the smallest ``|R|``, degrees.
    worst_point : str
        The operating point of the smallest joint measure.
    """

    mode: str
    input: str
    output: str
    controllability: float
    observability: float
    joint: float
    residue: float
    residue_angle_deg: float
    worst_point: str

    @property
    def site(self) -> tuple[str, str]:
        return (self.input, self.output)

    def as_dict(self) -> dict:
        return {"mode": self.mode, "input": self.input, "output": self.output,
                "controllability": self.controllability, "observability": self.observability,
                "joint": self.joint, "residue": self.residue,
                "residue_angle_deg": self.residue_angle_deg, "worst_point": self.worst_point}


@dataclass(frozen=True)
class SitingResult:
    """:func:`rank_sites` and :func:`propose_sites` together: every measure, the proposal."""

    modes: tuple[TargetMode, ...]
    measures: tuple[SiteMeasure, ...]
    proposed: tuple[tuple[str, str], ...]
    unreachable: tuple[str, ...]
    reach_fraction: float
    points: tuple[str, ...]
    sites_per_mode: int = 1

    def ranking(self, mode: str) -> list[SiteMeasure]:
        """The sites for ``mode`` (a label), best first."""
        return sorted((m for m in self.measures if m.mode == mode),
                      key=lambda m: (-m.joint, -m.residue))

    def table(self, top: int = 5) -> str:
        """Plain-text ranking: the ``top`` sites of every target mode, then the proposal."""
        lines = [f"siting over {len(self.points)} operating point(s) "
                 f"({', '.join(self.points)}); worst case over the points"]
        for mode in self.modes:
            lines.append(f"mode {mode.label} (worst damping {mode.worst_damping:.2%})")
            lines.append(f"  {'rank':>4}  {'input':<12} {'output':<14} {'ctrb':>8} {'obsv':>8} "
                         f"{'joint':>9} {'|residue|':>10} {'angle':>7}  worst at")
            for k, m in enumerate(self.ranking(mode.label)[:top], 1):
                lines.append(f"  {k:>4}  {m.input:<12} {m.output:<14} {m.controllability:8.3g} "
                             f"{m.observability:8.3g} {m.joint:9.3g} {m.residue:10.3g} "
                             f"{m.residue_angle_deg:6.0f}°  {m.worst_point}")
        sites = ", ".join(f"{i} <- {o}" for i, o in self.proposed) or "none"
        cover = f", up to {self.sites_per_mode} per mode" if self.sites_per_mode > 1 else ""
        lines.append(f"proposed sites (reach >= {self.reach_fraction:g} of the best{cover}): "
                     f"{sites}")
        if self.unreachable:
            lines.append(f"reached by no candidate: {', '.join(self.unreachable)}")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {"points": list(self.points), "reach_fraction": self.reach_fraction,
                "sites_per_mode": self.sites_per_mode,
                "modes": [m.as_dict() for m in self.modes],
                "proposed": [{"input": i, "output": o} for i, o in self.proposed],
                "unreachable": list(self.unreachable),
                "measures": [m.as_dict() for m in self.measures]}


def modal_site_measures(model: LinearModel, modes: Sequence[complex]):
    """Geometric controllability ``(k, m)``, observability ``(k, p)`` and residues
    ``(k, p, m)`` of the eigenvalues of ``model.A`` nearest to ``modes`` (1/s) for every input
    and output of ``model`` (module docstring), and those eigenvalues."""
    eigenvalues, left, right = sla.eig(np.asarray(model.A, float), left=True, right=True)
    modes = [int(np.argmin(np.abs(eigenvalues - lam))) for lam in modes]
    B, C = np.asarray(model.B, float), np.asarray(model.C, float)
    w = left[:, list(modes)].conj().T            # rows w^H
    v = right[:, list(modes)]
    wB, Cv = w @ B, C @ v
    tiny = np.finfo(float).tiny
    b_norm = np.maximum(np.linalg.norm(B, axis=0), tiny)
    c_norm = np.maximum(np.linalg.norm(C, axis=1), tiny)
    w_norm, v_norm = np.linalg.norm(w, axis=1), np.linalg.norm(v, axis=0)
    controllability = np.abs(wB) / (w_norm[:, None] * b_norm[None, :])
    observability = (np.abs(Cv) / (c_norm[:, None] * v_norm[None, :])).T
    wv = np.einsum("ki,ik->k", w, v)
    residues = Cv.T[:, :, None] * wB[:, None, :] / wv[:, None, None]
    return controllability, observability, residues, eigenvalues[list(modes)]


def target_modes(models: Sequence[LinearModel], selectors: Sequence[ModeSelector] = (), *,
                 max_damping: float = 0.05, band_hz=(0.1, 2.5), area_share: float = 0.1,
                 machine_share: float = 0.1):
    """The target modes (module docstring) and their eigenvalue index at every model.

    Returns
    -------
    list of (ModeInfo, list of complex)
        The reference point's mode and its eigenvalue at each model (1/s), slowest first.
    """
    reference = models[0]
    modes = sorted(classify_modes(reference, band_hz, area_share, machine_share),
                   key=lambda m: m.frequency_hz)
    tracked = {m.index: [m.eigenvalue] for m in modes}
    for model in models[1:]:
        matched, lam = _match(reference, modes, model)
        for mode in modes:
            j = matched.get(mode.index)
            tracked[mode.index].append(None if j is None else complex(lam[j]))
    chosen = []
    for mode in modes:
        values = tracked[mode.index]
        if None in values:
            continue
        worst = float(np.min(damping_ratio(np.array(values))))
        if selectors:
            wanted = any(s.selects(mode) for s in selectors)
        else:
            wanted = worst < max_damping
        if wanted:
            chosen.append((mode, values))
    return chosen


def _balanced(models):
    """The models in one common diagonal balancing of their state matrices (``x = T x_b``:
    ``T^-1 A T``, ``T^-1 B``, ``C T``; inputs and outputs as they are, so that scaling a signal
    scales its column or row only)."""
    T = balance_polytope([np.asarray(m.A, float) for m in models]).state
    return [m.replace(A=(np.asarray(m.A, float) / T[:, None]) * T[None, :],
                      B=np.asarray(m.B, float) / T[:, None], C=np.asarray(m.C, float) * T[None, :])
            for m in models]


def _pairs(inputs, outputs, pairing):
    if pairing == "all":
        return [(i, o) for i in range(len(inputs)) for o in range(len(outputs))]
    device = [name.split(".", 1)[0] for name in outputs]
    pairs = [(i, device.index(name.split(".", 1)[0])) for i, name in enumerate(inputs)
             if name.split(".", 1)[0] in device]
    if not pairs:
        raise ValueError("pairing 'local': no input shares its device with an output "
                         f"(inputs {', '.join(inputs)}; outputs {', '.join(outputs)})")
    return pairs


def rank_sites(models: Sequence[LinearModel], selectors: Sequence[ModeSelector] = (), *,
               max_damping: float = 0.05, pairing: str = "local",
               reach_fraction: float = 0.5, sites_per_mode: int = 1, band_hz=(0.1, 2.5),
               balance: bool = True) -> SitingResult:
    """Rank every candidate site for every target mode, worst case over ``models``, and
    propose a set that reaches them all (module docstring).

    Parameters
    ----------
    models : sequence of LinearModel
        One per operating point, same states, inputs (the candidate actuators) and outputs
        (the candidate signals); the first is the reference for the target modes.
    selectors : sequence of ModeSelector, optional
        The engineer's target modes; without them, the modes below ``max_damping``.
    pairing : {"local", "all"}
        ``"local"``: each input with the output of the same device (the name before the first
        dot: ``G9.Vref`` with ``G9.omega``, the classic PSS installation); ``"all"``: every
        input with every output.
    reach_fraction : float
        A site reaches a mode at this fraction of the best candidate's joint measure.
    sites_per_mode : int
        Each mode is covered by up to this many proposed sites (module docstring).
    balance : bool
        Geometric measures in the models' common balanced coordinates (module docstring);
        ``False``: in the models' own.

    Returns
    -------
    SitingResult
    """
    if not models:
        raise ValueError("siting needs at least one linear model")
    first = models[0]
    for model in models[1:]:
        if (model.state_names, model.input_names, model.output_names) != \
                (first.state_names, first.input_names, first.output_names):
            raise ValueError(f"model {model.name!r} has other states or signals than "
                             f"{first.name!r}: siting compares one plant at several points")
    chosen = target_modes(models, selectors, max_damping=max_damping, band_hz=band_hz)
    pairs = _pairs(first.input_names, first.output_names, pairing)
    targets, measures = [], []
    balanced = _balanced(models) if balance else list(models)
    per_point = [modal_site_measures(model, [values[p] for _m, values in chosen])
                 if chosen else None for p, model in enumerate(balanced)]
    for k, (mode, _values) in enumerate(chosen):
        label = f"{mode.frequency_hz:.3f} Hz {mode.kind}"
        targets.append(TargetMode(label, mode.kind,
                                  tuple(complex(pp[3][k]) for pp in per_point)))
        for i, o in pairs:
            ctrb = np.array([pp[0][k, i] for pp in per_point])
            obsv = np.array([pp[1][k, o] for pp in per_point])
            residue = np.array([pp[2][k, o, i] for pp in per_point])
            worst = int(np.argmin(ctrb * obsv))
            smallest = int(np.argmin(np.abs(residue)))
            measures.append(SiteMeasure(
                label, first.input_names[i], first.output_names[o], float(ctrb.min()),
                float(obsv.min()), float((ctrb * obsv).min()), float(np.abs(residue).min()),
                float(np.degrees(np.angle(residue[smallest]))), models[worst].name))
    proposed, unreachable = propose_sites(measures, [t.label for t in targets], reach_fraction,
                                          sites_per_mode)
    return SitingResult(tuple(targets), tuple(measures), proposed, unreachable,
                        reach_fraction, tuple(m.name for m in models), sites_per_mode)


def propose_sites(measures: Sequence[SiteMeasure], modes: Sequence[str],
                  reach_fraction: float = 0.5, sites_per_mode: int = 1):
    """Greedy set (multi)cover of ``modes`` by sites (module docstring): ``(sites,
    unreachable)``; each mode is covered by ``min(sites_per_mode, sites reaching it)`` sites."""
    if sites_per_mode < 1:
        raise ValueError(f"sites_per_mode must be at least 1, got {sites_per_mode}")
    best = {mode: max((m.joint for m in measures if m.mode == mode), default=0.0)
            for mode in modes}
    reach = {}
    for m in measures:
        if m.joint >= reach_fraction * best[m.mode] and \
                min(m.controllability, m.observability) >= STRUCTURAL_TOLERANCE:
            reach.setdefault(m.site, {})[m.mode] = m.joint / best[m.mode]
    # how many more sites each mode still needs
    demand = {mode: min(sites_per_mode, sum(mode in r for r in reach.values()))
              for mode in modes}
    unreachable = tuple(mode for mode in modes if demand[mode] == 0)
    proposed = []
    while any(demand.values()):
        free = [s for s in reach if s not in proposed]
        site = max(free, key=lambda s: (sum(demand[md] > 0 for md in reach[s]),
                                        sum(r for md, r in reach[s].items() if demand[md])))
        proposed.append(site)
        for md in reach[site]:
            demand[md] = max(demand[md] - 1, 0)
    return tuple(proposed), unreachable


__all__ = ["SiteMeasure", "SitingResult", "TargetMode", "modal_site_measures",
           "propose_sites", "rank_sites", "target_modes"]
