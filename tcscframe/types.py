"""Small immutable types that cross the boundaries between pipeline stages.

Conventions used throughout tcscframe
-------------------------------------
- Time in seconds, angular frequency in rad/s, frequency in Hz (always said in the name:
  ``frequency_hz``).
- Eigenvalues are complex numbers in 1/s (rad/s on the imaginary part).
- Damping ratio ``zeta = -Re(s)/|s|`` (dimensionless; 1 for a real stable pole, -1 for a real
  unstable one).
- Per-unit bases are a plant's business and are stated in each plant's docstring and in the
  ``metadata`` of the models it produces.

Arrays held by these types are private copies marked read-only, so a result cannot be changed
behind the back of whoever produced it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np


def frozen_array(value, dtype=float, ndim=None) -> np.ndarray:
    """Return a read-only private copy of ``value`` as an array of ``dtype``."""
    array = np.array(value, dtype=dtype, copy=True)
    if ndim is not None and array.ndim != ndim:
        raise ValueError(f"expected a {ndim}-d array, got shape {array.shape}")
    array.setflags(write=False)
    return array


class FrozenMapping(Mapping):
    """A read-only mapping that pickles (unlike ``types.MappingProxyType``), so that the
    types holding one cross process boundaries: the concurrent stages of a run
    (:mod:`tcscframe.run.concurrent`), studies on a process pool or a Dask cluster."""

    __slots__ = ("_data",)

    def __init__(self, value: Mapping | None = None):
        self._data = dict(value or {})

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self):
        return len(self._data)

    def __repr__(self):
        return f"FrozenMapping({self._data!r})"

    def __reduce__(self):
        return FrozenMapping, (self._data,)


def frozen_mapping(value: Mapping | None) -> Mapping:
    """Return a read-only shallow copy of a mapping (a :class:`FrozenMapping`)."""
    return FrozenMapping(value)


def damping_ratio(eigenvalues) -> np.ndarray:
    """Damping ratio ``-Re(s)/|s|`` of each eigenvalue (1 for ``s = 0`` by convention: a pole at
    the origin is not an oscillation, but it is reported by ``decay`` checks elsewhere)."""
    s = np.asarray(eigenvalues, dtype=complex)
    magnitude = np.abs(s)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(magnitude > 0, -s.real / np.where(magnitude > 0, magnitude, 1.0), 1.0)
    return zeta


class NonFiniteError(ValueError, ArithmeticError):
    """Numbers that are not finite (inf, NaN) where a type needs finite ones: a ``ValueError``
    for callers checking their arguments, and an ``ArithmeticError`` because inside a run it
    is a numerical failure on the data (an overflow upstream), which
    :func:`tcscframe.pipeline.numerical_guard` reports as such (exit 4)."""


# --------------------------------------------------------------------------------------------
# Operating points and equilibria
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class OperatingPoint:
    """A named operating condition of a plant.

    Parameters
    ----------
    name : str
        Label used in tables and result files (``"base"``, ``"case-2"``).
    parameters : mapping
        Plant-specific description (for the Kundur plant: load scalings per load), validated
        by the plant that receives it.
    """

    name: str
    parameters: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "parameters", frozen_mapping(self.parameters))


@dataclass(frozen=True)
class Equilibrium:
    """An equilibrium ``f(x, z, u) = 0, g(x, z, u) = 0`` of a plant at an operating point.

    Parameters
    ----------
    operating_point : OperatingPoint
    x, z, u, y : ndarray
        States, algebraic variables, inputs and outputs at the equilibrium, in the plant's
        units and in the order of its ``state_names`` etc.
    diagnostics : mapping
        Plant-specific extras (power-flow iterations and mismatch, dispatch...), JSON-able.
    """

    operating_point: OperatingPoint
    x: np.ndarray
    z: np.ndarray
    u: np.ndarray
    y: np.ndarray
    diagnostics: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        for name in ("x", "z", "u", "y"):
            object.__setattr__(self, name, frozen_array(getattr(self, name), ndim=1))
        object.__setattr__(self, "diagnostics", frozen_mapping(self.diagnostics))


# --------------------------------------------------------------------------------------------
# Linear models
# --------------------------------------------------------------------------------------------
def _names(names, count, prefix):
    names = tuple(str(n) for n in names) if names is not None else tuple(
        f"{prefix}{k}" for k in range(count))
    if len(names) != count:
        raise ValueError(f"{len(names)} names given for {count} {prefix} signals")
    return names


@dataclass(frozen=True)
class LinearModel:
    """A continuous-time linear state-space model ``x' = A x + B u, y = C x + D u``.

    Used both for plants (one per operating point) and for controllers.

    Parameters
    ----------
    A, B, C, D : ndarray
        Shapes (n, n), (n, m), (p, n), (p, m). Units follow the signals: time in seconds.
    state_names, input_names, output_names : tuple of str
        One name per state, input and output; defaults ``x0..``, ``u0..``, ``y0..``.
    name : str
        Label (usually the operating point's name).
    metadata : mapping
        Extras that travel with the model, e.g. ``{"speed_states": {...}}`` for modal
        classification, or the per-unit bases of inputs and outputs.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray = None
    state_names: tuple[str, ...] = None
    input_names: tuple[str, ...] = None
    output_names: tuple[str, ...] = None
    name: str = ""
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        A = frozen_array(np.atleast_2d(self.A) if np.size(self.A) else np.zeros((0, 0)))
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"A must be square, got shape {A.shape}")
        B = frozen_array(np.reshape(self.B, (n, -1)) if n else np.atleast_2d(self.B))
        C = frozen_array(np.reshape(self.C, (-1, n)) if n else np.atleast_2d(self.C))
        m, p = B.shape[1], C.shape[0]
        D = frozen_array(np.zeros((p, m)) if self.D is None else np.reshape(self.D, (p, m)))
        for label, array in (("A", A), ("B", B), ("C", C), ("D", D)):
            if not np.all(np.isfinite(array)):
                raise NonFiniteError(f"{label} of linear model {self.name!r} has non-finite "
                                     "entries")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "state_names", _names(self.state_names, n, "x"))
        object.__setattr__(self, "input_names", _names(self.input_names, m, "u"))
        object.__setattr__(self, "output_names", _names(self.output_names, p, "y"))
        object.__setattr__(self, "metadata", frozen_mapping(self.metadata))

    def __repr__(self) -> str:  # one line, not the arrays (tcscframe.display)
        from .display import model_repr

        return model_repr(self)

    def _repr_html_(self) -> str:
        from .display import model_rows, html_table

        return html_table(f"LinearModel {self.name!r}", model_rows(self))

    # -- sizes ------------------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        return self.C.shape[0]

    @property
    def order(self) -> int:
        """Number of states (the order of a controller)."""
        return self.n_states

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A`` (1/s)."""
        return np.linalg.eigvals(self.A) if self.n_states else np.zeros(0, complex)

    # -- python-control interoperability ----------------------------------------------------
    def to_statespace(self):
        """Return a :class:`control.StateSpace` with the same matrices and signal names."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, name=self.name or None,
                          states=list(self.state_names), inputs=list(self.input_names),
                          outputs=list(self.output_names))

    def to_control(self):
        """The python-control :class:`control.StateSpace` of this model (the same as
        :meth:`to_statespace`). A controller of tcscframe is *positive* feedback ``u = +K y``:
        close the loop with ``control.feedback(G, K, sign=+1)`` or
        :func:`tcscframe.api.closed_loop`, never with ``feedback``'s default ``sign=-1``."""
        return self.to_statespace()

    @classmethod
    def from_statespace(cls, system, name: str | None = None, metadata=None) -> "LinearModel":
        """Build from a :class:`control.StateSpace` (continuous time), keeping its names."""
        if getattr(system, "dt", 0) not in (0, None):
            raise ValueError("only continuous-time systems are supported")
        return cls(np.asarray(system.A), np.asarray(system.B), np.asarray(system.C),
                   np.asarray(system.D),
                   state_names=getattr(system, "state_labels", None) or None,
                   input_names=getattr(system, "input_labels", None) or None,
                   output_names=getattr(system, "output_labels", None) or None,
                   name=name if name is not None else (getattr(system, "name", "") or ""),
                   metadata=metadata)

    def replace(self, **changes) -> "LinearModel":
        """Return a copy with some fields replaced (``dataclasses.replace``)."""
        from dataclasses import replace

        return replace(self, **changes)

    def same_signals(self, other: "LinearModel") -> bool:
        """True when ``other`` has the same state, input and output names."""
        return (self.state_names, self.input_names, self.output_names) == (
            other.state_names, other.input_names, other.output_names)


# --------------------------------------------------------------------------------------------
# Specifications, solver reports, certificates
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Specification:
    """An LMI region D of the complex plane where closed-loop poles must lie.

    The region is the intersection of the conic sector ``zeta >= min_damping_ratio``
    (half-angle ``theta = arccos(min_damping_ratio)``, Chilali & Gahinet 1996), an optional
    half-plane ``Re(s) <= -min_decay_rate`` and an optional disk ``|s| <= max_pole_magnitude``.

    Parameters
    ----------
    min_damping_ratio : float
        zeta_0 in [0, 1).
    min_decay_rate : float, optional
        alpha >= 0 in 1/s; ``None`` for no strip constraint.
    max_pole_magnitude : float, optional
        Disk radius in rad/s (bounds the fastest closed-loop pole); ``None`` for no disk.
    """

    min_damping_ratio: float = 0.05
    min_decay_rate: float | None = None
    max_pole_magnitude: float | None = None

    def __post_init__(self):
        if not 0.0 <= self.min_damping_ratio < 1.0:
            raise ValueError("min_damping_ratio must lie in [0, 1)")
        if self.min_decay_rate is not None and self.min_decay_rate < 0:
            raise ValueError("min_decay_rate must be >= 0 (1/s)")
        if self.max_pole_magnitude is not None and self.max_pole_magnitude <= 0:
            raise ValueError("max_pole_magnitude must be > 0 (rad/s)")

    @property
    def sector_half_angle(self) -> float:
        """theta = arccos(zeta_0) in radians."""
        return float(np.arccos(self.min_damping_ratio))

    def region_margin(self, eigenvalues) -> float:
        """Smallest signed distance-like margin of ``eigenvalues`` to the region boundary.

        Positive when every eigenvalue lies strictly inside D. The sector part is
        ``min(zeta) - zeta_0``; the strip part ``min(-Re s) - alpha``; the disk part
        ``(r - max|s|)/r``.
        """
        s = np.asarray(eigenvalues, dtype=complex)
        if s.size == 0:
            return np.inf
        margins = [float(np.min(damping_ratio(s)) - self.min_damping_ratio)]
        if self.min_decay_rate is not None:
            margins.append(float(np.min(-s.real) - self.min_decay_rate))
        if self.max_pole_magnitude is not None:
            margins.append(float((self.max_pole_magnitude - np.max(np.abs(s)))
                                 / self.max_pole_magnitude))
        return min(margins)

    def contains(self, eigenvalues, tol: float = 0.0) -> bool:
        """True when every eigenvalue lies in D (with tolerance ``tol`` on the margin)."""
        return self.region_margin(eigenvalues) >= -tol


class SolverStatus(str, enum.Enum):
    """The one status vocabulary: every backend maps its native statuses onto these."""

    OPTIMAL = "optimal"
    #: stopped before optimality because the current point passed the caller's acceptance
    #: test (:meth:`tcscframe.lmi.problem.LmiProblem.accept_when`): a checked feasible point of
    #: a problem with an objective, not its optimum (without an objective it is ``optimal``)
    ACCEPTED = "accepted"
    OPTIMAL_INACCURATE = "optimal_inaccurate"
    INFEASIBLE = "infeasible"
    INFEASIBLE_INACCURATE = "infeasible_inaccurate"
    UNBOUNDED = "unbounded"
    UNBOUNDED_INACCURATE = "unbounded_inaccurate"
    ITERATION_LIMIT = "iteration_limit"
    SOLVER_ERROR = "solver_error"

    @property
    def solved(self) -> bool:
        """True when the solver returned a point (maybe inaccurate) to be checked."""
        return self in (SolverStatus.OPTIMAL, SolverStatus.ACCEPTED,
                        SolverStatus.OPTIMAL_INACCURATE)

    @property
    def proves_emptiness(self) -> bool:
        """True for the infeasible and unbounded statuses: the solver returned a certificate
        of that (a Farkas vector, a ray), not a point."""
        return self in (SolverStatus.INFEASIBLE, SolverStatus.INFEASIBLE_INACCURATE,
                        SolverStatus.UNBOUNDED, SolverStatus.UNBOUNDED_INACCURATE)


@dataclass(frozen=True)
class SolveReport:
    """What one call of a solver backend did.

    Parameters
    ----------
    backend : str
        Registered name of the backend that solved (``"clarabel"``...).
    status : SolverStatus
    setup_time_s, solve_time_s : float
        Problem construction/canonicalisation time and solver time, seconds (wall).
    iterations : int or None
    objective : float or None
    message : str
        The solver's own status text, for humans only (never branched on).
    """

    backend: str
    status: SolverStatus
    setup_time_s: float = 0.0
    solve_time_s: float = 0.0
    iterations: int | None = None
    objective: float | None = None
    message: str = ""


#: Key of :attr:`Certificate.lyapunov` for a closed-loop Lyapunov matrix (see there).
CLOSED_LOOP_LYAPUNOV = "P_cl"


@dataclass(frozen=True)
class Certificate:
    """The outcome of an LMI feasibility problem that certifies a region property.

    Parameters
    ----------
    feasible : bool
        True only when the solver returned a point *and* every LMI block was checked by
        eigenvalues after unscaling to hold with a negative largest eigenvalue
        (:func:`tcscframe.lmi.regions.certificate_check`), whatever the solver's status.
    condition : str
        Which test (``"quadratic-d-stability"``, ``"vertex-dependent"``...).
    specification : Specification
    margins : mapping str -> float
        Largest eigenvalue of each LMI block that must be negative definite, and minus the
        smallest eigenvalue of each that must be positive definite, after unscaling. All
        negative means certified.
    condition_numbers : mapping str -> float
        Of the Lyapunov-type matrices (Y, P, X, U ...).
    lyapunov : mapping str -> ndarray
        The certificate's matrices in the original coordinates. A synthesiser whose
        certificate covers the closed loop stores that Lyapunov matrix under
        :data:`CLOSED_LOOP_LYAPUNOV`: ``P`` with every region block of ``P A_cl,i`` negative
        definite, for the closed loop of the returned controller with every vertex, states
        ordered as :func:`tcscframe.lti.loops.closed_loop` orders them (plant, then
        controller). The verification then checks it before solving an LMI of its own.
    solve : SolveReport or None
    message : str
    checked_by : str
        How the verdict was reached, for the record (the eigenvalue check of
        :func:`tcscframe.lmi.regions.certificate_check`, which ignores the solver's status, or
        the exact eigenvalue test of one model).
    """

    feasible: bool
    condition: str
    specification: Specification
    margins: Mapping[str, float] = field(default_factory=dict)
    condition_numbers: Mapping[str, float] = field(default_factory=dict)
    lyapunov: Mapping[str, np.ndarray] = field(default_factory=dict)
    solve: SolveReport | None = None
    message: str = ""
    checked_by: str = ""

    def __post_init__(self):
        object.__setattr__(self, "margins", frozen_mapping(self.margins))
        object.__setattr__(self, "condition_numbers", frozen_mapping(self.condition_numbers))
        object.__setattr__(self, "lyapunov", frozen_mapping(
            {k: frozen_array(v) for k, v in (self.lyapunov or {}).items()}))

    def __repr__(self) -> str:  # the matrices stay out of it
        from .display import certificate_repr

        return certificate_repr(self)

    @property
    def worst_margin(self) -> float:
        """Largest (least negative) of the margins; negative when certified."""
        return max(self.margins.values()) if self.margins else np.nan


@dataclass(frozen=True)
class StageReport:
    """One stage of a multi-stage synthesis (``"stage-1"``, ``"stage-2"``...).

    Parameters
    ----------
    name : str
    solve : SolveReport
    certificate : Certificate or None
        The stage's own LMI certificate, checked after unscaling.
    wall_time_s : float
        Construction plus solve, seconds.
    diagnostics : mapping
    """

    name: str
    solve: SolveReport
    certificate: Certificate | None = None
    wall_time_s: float = 0.0
    diagnostics: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "diagnostics", frozen_mapping(self.diagnostics))


class DesignStatus(enum.StrEnum):
    """How a design ended. Only ``FEASIBLE`` carries a controller."""

    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"
    #: the solver stopped short of an accurate optimum: never a controller
    INACCURATE = "inaccurate"
    ERROR = "error"


@dataclass(frozen=True)
class DesignResult:
    """What a synthesiser returns.

    ``controller`` is ``None`` whenever the design failed: a failed or inaccurate LMI never
    yields a controller. ``status`` and ``message`` say why, ``stages`` say where.

    Parameters
    ----------
    synthesiser : str
    specification : Specification
    controller : LinearModel or None
        ``xc' = Ac xc + Bc y, u = Cc xc (+ Dc y)``; inputs are the plant's outputs and outputs
        the plant's inputs.
    certificate : Certificate or None
        The certificate of the whole design (the last stage's).
    stages : tuple of StageReport
    status : DesignStatus
        A :class:`DesignStatus` (its string value is accepted and converted).
    message : str
    diagnostics : mapping
    """

    synthesiser: str
    specification: Specification
    controller: LinearModel | None
    certificate: Certificate | None
    stages: tuple[StageReport, ...] = ()
    status: DesignStatus = DesignStatus.FEASIBLE
    message: str = ""
    diagnostics: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "stages", tuple(self.stages))
        object.__setattr__(self, "diagnostics", frozen_mapping(self.diagnostics))
        object.__setattr__(self, "status", DesignStatus(self.status))
        if self.controller is not None and self.status is not DesignStatus.FEASIBLE:
            raise ValueError("a design that is not feasible must not carry a controller")

    @property
    def feasible(self) -> bool:
        return self.status is DesignStatus.FEASIBLE and self.controller is not None

    def __repr__(self) -> str:  # one line, not the arrays (tcscframe.display)
        from .display import design_repr

        return design_repr(self)

    def _repr_html_(self) -> str:
        from .display import design_rows, html_table

        return html_table("Design", design_rows(self))


@dataclass(frozen=True)
class ReductionResult:
    """What a reducer returns.

    Parameters
    ----------
    method : str
        Registered name of the reducer.
    controller : LinearModel
        The reduced model, same inputs and outputs as the original.
    original_order, order : int
    hankel_singular_values : ndarray
        Of the part that was reduced (the stable part when an unstable part was split off),
        in decreasing order.
    error_bound : float or None
        A priori bound on ``||G - Gr||_inf`` (``2 * sum`` of the discarded Hankel singular
        values for balanced truncation and residualisation); ``None`` when the method has none.
    hinf_error : float
        Measured H-infinity norm of ``G - Gr`` (on a frequency grid refined near its peak).
    unstable_order : int
        Number of states of the unstable (or imaginary-axis-adjacent) part kept unchanged.
    notes : str
    """

    method: str
    controller: LinearModel
    original_order: int
    order: int
    hankel_singular_values: np.ndarray
    error_bound: float | None
    hinf_error: float
    unstable_order: int = 0
    notes: str = ""

    def __post_init__(self):
        object.__setattr__(self, "hankel_singular_values",
                           frozen_array(self.hankel_singular_values, ndim=1))

    def __repr__(self) -> str:  # one line, not the arrays (tcscframe.display)
        from .display import reduction_repr

        return reduction_repr(self)

    def _repr_html_(self) -> str:
        from .display import reduction_rows, html_table

        return html_table("Reduction", reduction_rows(self))


@dataclass(frozen=True)
class PointCheck:
    """Closed-loop eigenvalues at one model of an uncertainty set.

    Parameters
    ----------
    name : str
    kind : str
        ``"vertex"``, ``"interior"`` or ``"operating-point"``.
    eigenvalues : ndarray of complex (1/s)
    min_damping_ratio : float
    in_region : bool
        Whether every eigenvalue lies in the specification's region (``rigid_body`` excluded).
    rigid_body : tuple of complex
        Rigid-body / reference modes recognised from the model's structure
        (:func:`tcscframe.analysis.rigid_body.rigid_body_modes`), left out of
        ``min_damping_ratio`` and ``in_region``.
    """

    name: str
    kind: str
    eigenvalues: np.ndarray
    min_damping_ratio: float
    in_region: bool
    rigid_body: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "eigenvalues", frozen_array(self.eigenvalues, dtype=complex))

    def __repr__(self) -> str:  # one line, not the eigenvalues
        from .display import point_repr

        return point_repr(self)


@dataclass(frozen=True)
class VerificationResult:
    """A posteriori check of a fixed controller on an uncertainty set.

    Parameters
    ----------
    certificate : Certificate or None
        The LMI test (``None`` when it was not run).
    points : tuple of PointCheck
        Vertices, sampled interior points and any extra operating points.
    specification : Specification
    """

    certificate: Certificate | None
    points: tuple[PointCheck, ...]
    specification: Specification

    def __post_init__(self):
        object.__setattr__(self, "points", tuple(self.points))

    def __repr__(self) -> str:  # one line, not the arrays (tcscframe.display)
        from .display import verification_repr

        return verification_repr(self)

    def _repr_html_(self) -> str:
        from .display import verification_rows, html_table

        return html_table("Verification", verification_rows(self))

    @property
    def min_damping_ratio(self) -> float:
        """Smallest damping ratio over every checked point."""
        return min((p.min_damping_ratio for p in self.points), default=np.nan)

    @property
    def all_points_in_region(self) -> bool:
        return all(p.in_region for p in self.points)

    @property
    def meets_specification(self) -> bool:
        """Certified by the LMI (when run) and every sampled point in the region."""
        certified = self.certificate is None or self.certificate.feasible
        return certified and self.all_points_in_region


# --------------------------------------------------------------------------------------------
# Time simulation
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Event:
    """A change of a plant's parameters at a given time.

    Parameters
    ----------
    time : float
        Seconds from the start of the simulation.
    changes : mapping
        Plant-specific (for the Kundur plant: load scalings), applied with
        :meth:`tcscframe.interfaces.Plant.perturbed`.
    label : str
    """

    time: float
    changes: Mapping[str, Any]
    label: str = ""

    def __post_init__(self):
        object.__setattr__(self, "changes", frozen_mapping(self.changes))


@dataclass(frozen=True)
class SimulationResult:
    """A nonlinear time response.

    Parameters
    ----------
    t : ndarray (k,)
        Seconds.
    x : ndarray (k, n)
        Plant states.
    y : ndarray (k, p)
        Plant outputs (named by ``output_names``).
    u : ndarray (k, m)
        Plant inputs as applied (after limits).
    xc : ndarray (k, nc)
        Controller states (empty when open loop).
    state_names, output_names, input_names : tuple of str
    events : tuple of Event
    diagnostics : mapping
        Integrator statistics and the flat-start residual.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    xc: np.ndarray
    state_names: tuple[str, ...]
    output_names: tuple[str, ...]
    input_names: tuple[str, ...]
    events: tuple[Event, ...] = ()
    diagnostics: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        for name in ("t", "x", "y", "u", "xc"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))
        object.__setattr__(self, "events", tuple(self.events))
        object.__setattr__(self, "diagnostics", frozen_mapping(self.diagnostics))

    def __repr__(self) -> str:  # one line, not the arrays (tcscframe.display)
        from .display import simulation_repr

        return simulation_repr(self)

    def _repr_html_(self) -> str:
        from .display import simulation_rows, html_table

        return html_table("Simulation", simulation_rows(self))

    def signal(self, name: str) -> np.ndarray:
        """Time series of a named state, output or input."""
        for names, data in ((self.output_names, self.y), (self.state_names, self.x),
                            (self.input_names, self.u)):
            if name in names:
                return data[:, names.index(name)]
        raise KeyError(f"no signal {name!r}; outputs are {list(self.output_names)}")


__all__ = [
    "Certificate", "DesignResult", "Equilibrium", "Event", "LinearModel", "OperatingPoint",
    "PointCheck", "ReductionResult", "SimulationResult", "SolveReport", "SolverStatus",
    "Specification", "StageReport", "VerificationResult", "damping_ratio", "frozen_array",
    "CLOSED_LOOP_LYAPUNOV", "FrozenMapping", "frozen_mapping", "NonFiniteError",
]
