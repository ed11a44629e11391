"""The engineer's specification, checked by exact eigenvalues: target modes and everything else.

A utility's damping specification is not one region for every closed-loop pole. It names the
*target* modes -- by frequency band, by kind (inter-area or local) or by the machines that take
part -- and their minimum damping (and optional decay rate) at every operating condition; every
*other* electromechanical mode must not be made worse than it was in open loop by more than
``delta`` damping points (or must meet a floor of its own); and nothing may be unstable. A mode
that no actuator reaches is then no reason to refuse a design: it is reported unchanged.

:func:`check_specification` takes the open and closed loops of every operating point:

1. the oscillatory modes of each open loop in the electromechanical band (with at least
   :data:`MECHANICAL_SHARE` of their participation in the machines' angle and speed states:
   the 68-bus model's 0.31 Hz exciter mode, 43 % damped, has 9 %) are classified from
   their **participation factors** (Perez-Arriaga, Verghese & Schweppe 1982): the share of
   each area in the mode's participation in the machines' angle and speed states. A mode in
   which two or more areas each hold at least ``area_share`` (10 %) is *inter-area*; otherwise
   it is *local* to the dominant area. (The speed-shape rule of
   :func:`tcscframe.analysis.modal.classify_mode` calls the 68-bus 0.39 Hz mode "local-NETS";
   its participation is spread over all five areas, 15-25 % each: inter-area.) A machine
   *takes part* in a mode when it holds at least ``machine_share`` of that participation;
2. each open-loop mode is matched to the closed-loop mode whose eigenvector, restricted to the
   plant's states, lies most along it in the open loop's modal coordinates
   (:func:`modal_shares`; an optimal assignment, Kuhn 1955, by
   :func:`scipy.optimize.linear_sum_assignment`), so a mode is followed as the controller moves
   it, not confused with a neighbour of similar frequency;
3. each matched mode is judged: a target against its minimum damping (and decay rate), any
   other against ``open-loop damping - delta`` or its floor; closed-loop modes in the band that
   match no open-loop mode (the controller's own) against the floor, or the lowest target
   damping when there is none; and every closed-loop eigenvalue must have a negative real
   part, rigid-body modes (:mod:`tcscframe.analysis.rigid_body`) excepted.

References
----------
I. J. Perez-Arriaga, G. C. Verghese, F. C. Schweppe, "Selective modal analysis with applications
to electric power systems", IEEE Trans. PAS 101 (1982) 3117-3134.
H. W. Kuhn, "The Hungarian method for the assignment problem", Naval Research Logistics
Quarterly 2 (1955) 83-97.
M. Klein, G. J. Rogers, P. Kundur, "A fundamental study of inter-area oscillations in power
systems", IEEE Trans. Power Systems 6 (1991) 914-921.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla

from ..types import LinearModel, damping_ratio
from .rigid_body import rigid_body_mask


#: Share of a mode's participation in the machines' angle and speed states below which it is not
#: electromechanical (an exciter or flux mode that happens to lie in the band) and is not judged
#: (the same default as :func:`tcscframe.analysis.modal.electromechanical_modes`).
MECHANICAL_SHARE = 0.1


@dataclass(frozen=True)
class ModeSelector:
    """Which open-loop modes a target is about; every condition given must hold.

    Parameters
    ----------
    band_hz : (float, float), optional
        Frequency band, Hz.
    kind : {"inter-area", "local"}, optional
        From the participation factors (module docstring).
    machines : tuple of str
        Machine labels (the prefix of their speed states, ``"G9"`` for ``G9.omega``): the mode
        is selected when any of them takes part (``machine_share``).
    """

    band_hz: tuple[float, float] | None = None
    kind: str | None = None
    machines: tuple[str, ...] = ()

    def __post_init__(self):
        if self.kind not in (None, "inter-area", "local"):
            raise ValueError(f"kind must be 'inter-area' or 'local', got {self.kind!r}")

    def selects(self, mode: "ModeInfo") -> bool:
        if self.band_hz is not None and not \
                self.band_hz[0] <= mode.frequency_hz <= self.band_hz[1]:
            return False
        if self.kind is not None and not mode.kind.startswith(self.kind):
            return False
        if self.machines and not set(self.machines) & set(mode.machines):
            return False
        return True


@dataclass(frozen=True)
class ModeTarget:
    """A target: the selected modes at ``min_damping_ratio`` (and ``min_decay_rate``, 1/s)."""

    selector: ModeSelector
    min_damping_ratio: float
    min_decay_rate: float | None = None


@dataclass(frozen=True)
class EngineerSpecification:
    """The engineer's specification (module docstring).

    Parameters
    ----------
    targets : tuple of ModeTarget
    others_max_loss : float
        ``delta``: another mode may lose at most this much damping ratio against open loop
        (0.005 = 0.5 points).
    others_floor : float, optional
        A floor of their own for the other modes whose open-loop damping is at or above it
        (``max(open loop - delta, floor)``); a mode already below it in open loop (one no
        actuator reaches) keeps ``open loop - delta``.
    band_hz : (float, float)
        The electromechanical band of the modes that are judged, Hz.
    area_share, machine_share : float
        Participation shares of the classification (module docstring).
    """

    targets: tuple[ModeTarget, ...]
    others_max_loss: float = 0.005
    others_floor: float | None = None
    band_hz: tuple[float, float] = (0.1, 2.5)
    area_share: float = 0.1
    machine_share: float = 0.1


@dataclass(frozen=True)
class ModeInfo:
    """One open-loop oscillatory mode, classified.

    ``area_shares`` and ``machine_shares``: shares of the mode's participation in the machines'
    angle and speed states (sum 1; empty without ``metadata["speed_states"]``)."""

    index: int
    eigenvalue: complex
    frequency_hz: float
    damping_ratio: float
    kind: str
    machines: tuple[str, ...] = ()
    area_shares: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ModeVerdict:
    """One mode at one operating point: its role, open- and closed-loop values, the bound."""

    point: str
    role: str                      # "target", "other", "controller", "unstable"
    kind: str
    frequency_hz: float
    open_loop_damping: float | None
    closed_loop: complex
    closed_loop_damping: float
    required: float
    passed: bool

    def as_dict(self) -> dict:
        return {"point": self.point, "role": self.role, "kind": self.kind,
                "frequency_hz": self.frequency_hz,
                "open_loop_damping_ratio": self.open_loop_damping,
                "closed_loop": [self.closed_loop.real, self.closed_loop.imag],
                "closed_loop_damping_ratio": self.closed_loop_damping,
                "required_damping_ratio": self.required, "passed": self.passed}


@dataclass(frozen=True)
class SpecificationCheck:
    """:func:`check_specification`'s result: one verdict per mode and operating point."""

    verdicts: tuple[ModeVerdict, ...]

    @property
    def passed(self) -> bool:
        return all(v.passed for v in self.verdicts)

    def by_role(self) -> dict:
        """``{role: (minimum closed-loop damping, all passed)}``."""
        out = {}
        for v in self.verdicts:
            worst, ok = out.get(v.role, (np.inf, True))
            out[v.role] = (min(worst, v.closed_loop_damping), ok and v.passed)
        return out

    def summary(self) -> str:
        lines = [f"engineer's specification: {'met' if self.passed else 'NOT met'} at "
                 f"{len({v.point for v in self.verdicts})} operating point(s)"]
        for v in self.verdicts:
            before = "" if v.open_loop_damping is None else f"{v.open_loop_damping:.2%} -> "
            lines.append(f"  {v.point}: {v.role} {v.kind} {v.frequency_hz:.3f} Hz "
                         f"{before}{v.closed_loop_damping:.2%} (required {v.required:.2%})"
                         + ("" if v.passed else "  FAILS"))
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {"passed": self.passed, "modes": [v.as_dict() for v in self.verdicts],
                "by_role": {k: {"min_damping_ratio": w, "passed": ok}
                            for k, (w, ok) in self.by_role().items()}}


def _machine_rows(model: LinearModel):
    """``{machine: (area, [angle/speed state rows])}`` from ``metadata["speed_states"]``."""
    speed_states = dict(model.metadata.get("speed_states", {}))
    names = model.state_names
    out = {}
    for state, area in speed_states.items():
        machine = state.rsplit(".", 1)[0]
        rows = [names.index(s) for s in (state, f"{machine}.delta", f"{machine}.angle")
                if s in names]
        out[machine] = (area, rows)
    return out


def classify_modes(model: LinearModel, band_hz=(0.1, 2.5), area_share=0.1,
                   machine_share=0.1) -> list[ModeInfo]:
    """The oscillatory modes of ``model`` in ``band_hz``, classified by participation
    (module docstring); ``kind="oscillatory"`` without ``metadata["speed_states"]``."""
    eigenvalues, left, right = sla.eig(model.A, left=True, right=True)
    products = np.abs(left.conj() * right)
    machines = _machine_rows(model)
    rigid = rigid_body_mask(model, eigenvalues)
    modes = []
    for k, lam in enumerate(eigenvalues):
        hz = lam.imag / (2 * np.pi)
        if lam.imag <= 0 or rigid[k] or not band_hz[0] <= hz <= band_hz[1]:
            continue
        kind, taking_part, areas = "oscillatory", (), {}
        if machines:
            per_machine = {m: float(products[rows, k].sum()) for m, (_a, rows) in
                           machines.items()}
            total = sum(per_machine.values()) or 1.0
            if total < MECHANICAL_SHARE * float(products[:, k].sum()):
                continue  # an exciter or flux mode in the band, not an electromechanical one
            for m, value in per_machine.items():
                areas[machines[m][0]] = areas.get(machines[m][0], 0.0) + value / total
            taking_part = tuple(m for m, v in per_machine.items() if v / total >= machine_share)
            involved = [a for a, share in areas.items() if share >= area_share]
            dominant = max(areas, key=areas.get)
            kind = "inter-area" if len(involved) >= 2 else f"local-{dominant}"
        modes.append(ModeInfo(k, complex(lam), float(hz), float(damping_ratio([lam])[0]), kind,
                              taking_part, areas))
    return modes


def modal_shares(inverse: np.ndarray, rows: Sequence[int], vectors: np.ndarray) -> np.ndarray:
    """How much of each column ``x`` of ``vectors`` (plant states) lies along the open-loop
    modes ``rows``: ``|z_r| / ||z||`` with ``z = V^-1 x`` the open-loop modal coordinates of
    ``x`` (``inverse = V^-1``, ``V`` the open loop's right eigenvectors as unit columns); one
    row per mode, one column per vector. A closed-loop mode that continues open-loop mode
    ``r`` has a share near 1 there. The plain angle between eigenvectors does not tell modes
    apart in a grid model, whose eigenvectors are far from orthogonal and dominated by the
    largest states (on the 68-bus model with three PSSs the 0.39 Hz mode's eigenvector makes
    a smaller angle with a 1.28 Hz closed-loop mode than with its own continuation)."""
    z = inverse @ vectors
    return np.abs(z[list(rows)]) / np.maximum(np.linalg.norm(z, axis=0), np.finfo(float).tiny)


def _match(open_loop: LinearModel, modes: Sequence[ModeInfo], closed: LinearModel):
    """Closed-loop eigenvalue index of every open-loop mode (the largest modal share on the
    plant's states, :func:`modal_shares`, by optimal assignment), and the closed-loop
    eigenvalues."""
    lam_cl, vec_cl = np.linalg.eig(closed.A)
    n = open_loop.n_states
    candidates = np.flatnonzero(lam_cl.imag > 0)
    if not modes or not candidates.size:
        return {}, lam_cl
    _, vec_ol = sla.eig(open_loop.A)  # the eigenvalue order of classify_modes' indices
    inverse = np.linalg.inv(vec_ol / np.linalg.norm(vec_ol, axis=0))
    similarity = modal_shares(inverse, [m.index for m in modes], vec_cl[:n, candidates])
    from scipy.optimize import linear_sum_assignment  # here: a slow import, seldom used

    rows, cols = linear_sum_assignment(-similarity)
    return {modes[r].index: int(candidates[c]) for r, c in zip(rows, cols)}, lam_cl


def mode_requirement(mode: ModeInfo, specification: EngineerSpecification
                     ) -> tuple[str, float, float]:
    """``(role, minimum damping ratio, minimum decay rate in 1/s)`` of one open-loop mode:
    a target's (the strictest of those that select it) or another mode's
    (``open loop - delta``, raised to the floor when it reaches the floor in open loop)."""
    s = specification
    targets = [t for t in s.targets if t.selector.selects(mode)]
    if targets:
        need = max(t.min_damping_ratio for t in targets)
        decay = max((t.min_decay_rate for t in targets if t.min_decay_rate), default=0.0)
        return "target", float(need), float(decay)
    need = mode.damping_ratio - s.others_max_loss
    if s.others_floor is not None and mode.damping_ratio >= s.others_floor:
        need = max(need, s.others_floor)
    return "other", float(need), 0.0


def check_specification(open_loops: Sequence[LinearModel], closed_loops: Sequence[LinearModel],
                        specification: EngineerSpecification) -> SpecificationCheck:
    """Judge every closed loop against ``specification`` (module docstring).

    Parameters
    ----------
    open_loops, closed_loops : sequences of LinearModel
        The plant and the closed loop (:func:`tcscframe.lti.loops.closed_loop`: plant states
        first) at each operating point, in the same order.

    Returns
    -------
    SpecificationCheck
    """
    s = specification
    lowest_target = min((t.min_damping_ratio for t in s.targets), default=0.0)
    verdicts = []
    for plant, loop in zip(open_loops, closed_loops):
        modes = classify_modes(plant, s.band_hz, s.area_share, s.machine_share)
        if any((t.selector.kind or t.selector.machines) for t in s.targets) and \
                modes and modes[0].kind == "oscillatory":
            raise ValueError(f"model {plant.name!r} names no speed states "
                             "(metadata['speed_states']): targets by kind or machine need them")
        matched, lam_cl = _match(plant, modes, loop)
        for mode in modes:
            j = matched.get(mode.index)
            if j is None:
                continue
            lam = complex(lam_cl[j])
            zeta = float(damping_ratio([lam])[0])
            role, need, decay = mode_requirement(mode, s)
            ok = zeta >= need and -lam.real >= decay
            verdicts.append(ModeVerdict(plant.name, role, mode.kind, mode.frequency_hz,
                                        mode.damping_ratio, lam, zeta, float(need), bool(ok)))
        taken = set(matched.values())
        rigid = rigid_body_mask(loop, lam_cl)
        floor = s.others_floor if s.others_floor is not None else lowest_target
        for j, lam in enumerate(lam_cl):
            hz = lam.imag / (2 * np.pi)
            zeta = float(damping_ratio([lam])[0])
            if rigid[j]:
                continue
            if lam.real >= 0 and (lam.imag >= 0):
                verdicts.append(ModeVerdict(plant.name, "unstable", "-", float(abs(hz)), None,
                                            complex(lam), zeta, 0.0, False))
            elif j not in taken and lam.imag > 0 and s.band_hz[0] <= hz <= s.band_hz[1]:
                verdicts.append(ModeVerdict(plant.name, "controller", "new", float(hz), None,
                                            complex(lam), zeta, float(floor), zeta >= floor))
    return SpecificationCheck(tuple(verdicts))


__all__ = ["MECHANICAL_SHARE", "EngineerSpecification", "ModeInfo", "ModeSelector", "ModeTarget",
           "ModeVerdict",
           "SpecificationCheck", "check_specification", "classify_modes", "modal_shares",
           "mode_requirement"]
