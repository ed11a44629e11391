"""The interfaces of every pipeline stage, in one place.

Each extension point is a small abstract base class. A plugin class declares

- ``name`` (class attribute): the name users write in YAML ``name:`` fields;
- ``Parameters`` (class attribute): a pydantic model of its YAML ``parameters:`` block
  (unknown keys are rejected; the default accepts none);
- ``requires`` (class attribute): importable modules it needs beyond the core dependencies,
  checked with :func:`importlib.util.find_spec` without importing them (the cvxpy pattern);
- ``licence_note`` (class attribute): say it when the plugin pulls in a non-BSD licence
  (slycot, CVXOPT, SDPA are GPL).

and is instantiated with its validated parameters: ``Plugin(Plugin.Parameters(**raw))``.

Data flows one way::

    Plant --equilibrium()--> Equilibrium --Lineariser--> LinearModel --> UncertaintySet
      --Synthesiser(SolverBackend)--> DesignResult --Reducer--> ReductionResult
      --verification--> VerificationResult;  Plant + controller --Simulator--> SimulationResult
"""

from __future__ import annotations

import importlib.util
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np
from pydantic import BaseModel, ConfigDict

from .types import (DesignResult, Equilibrium, Event, LinearModel, OperatingPoint,
                    ReductionResult, SimulationResult, Specification)


#: The configuration every model of YAML input shares: unknown keys are errors, values are
#: immutable, and no float anywhere in the model may be infinite or NaN (YAML's ``.inf``,
#: ``.nan``, ``1e400``), whatever its field says — in nested lists and dicts too. One setting
#: for the whole project (the schema's sections and every plugin's parameters) rather than a
#: finite-float type on each field, which a new field would forget.
STRICT_CONFIG = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class StrictParameters(BaseModel):
    """The one base class of every pydantic model of YAML input — plugin parameters, the
    experiment's sections (:mod:`tcscframe.schema`), the study file's
    (:mod:`tcscframe.study.spec`), grids and maps: unknown keys are errors, values immutable,
    floats finite (:data:`STRICT_CONFIG`). A subclass that needs one more setting adds it
    (``model_config = ConfigDict(populate_by_name=True)``); pydantic merges it with these."""

    model_config = STRICT_CONFIG


class NoParameters(StrictParameters):
    """The parameters model of a plugin that takes none."""


class Plugin(ABC):
    """Common base of every plugin class (see the module docstring)."""

    kind: ClassVar[str] = ""
    name: ClassVar[str] = ""
    Parameters: ClassVar[type[BaseModel]] = NoParameters
    requires: ClassVar[tuple[str, ...]] = ()
    licence_note: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    #: Conformance checks this plugin is known to fail: check name -> reason (reported as
    #: expected failures, like scikit-learn's ``_xfail_checks``).
    known_failures: ClassVar[Mapping[str, str]] = {}
    #: The :class:`~tcscframe.registry.Registry` that created this plugin (set by
    #: ``Registry.create``; None for a plugin instantiated directly): where a plugin that
    #: builds other plugins (a synthesiser's reducer) finds them, so that a run's own registry
    #: is used rather than the process-wide one.
    registry: Any = None

    def __init__(self, parameters: BaseModel | Mapping[str, Any] | None = None):
        if parameters is None:
            parameters = self.Parameters()
        elif not isinstance(parameters, BaseModel):
            parameters = self.Parameters(**dict(parameters))
        self.parameters = parameters

    @classmethod
    def conformance_examples(cls, workdir) -> list[dict]:
        """Parameter sets the conformance suites instantiate this plugin with (the plugin may
        write input files into ``workdir``). Default: the default parameters only."""
        return [{}]

    @classmethod
    def check_files(cls, parameters: BaseModel, base_dir) -> list[tuple[tuple, str]]:
        """Problems with the files that validated ``parameters`` name (missing, unreadable,
        wrong shapes...), found at ``validate`` time instead of during a run: one
        ``(path within the parameters block, message)`` per problem; relative file names are
        resolved against ``base_dir`` (the experiment file's folder). Default: none."""
        return []

    @classmethod
    def missing_requirements(cls) -> list[str]:
        """Modules in ``requires`` that cannot be found (nothing is imported)."""
        return [module for module in cls.requires if importlib.util.find_spec(module) is None]

    @classmethod
    def is_available(cls) -> bool:
        return not cls.missing_requirements()

    def __repr__(self):
        return f"{type(self).__name__}(name={self.name!r})"


# --------------------------------------------------------------------------------------------
# Plants
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlantVocabulary:
    """The names an experiment may use with a plant, for ``validate`` to check (``None``: not
    declared, anything is accepted and mistakes surface during the run).

    Attributes
    ----------
    signals : tuple of str or None
        Signals a simulation of this plant records (``simulation.signals``).
    event_changes : pydantic model class or None
        The model of one event's ``changes`` (what :meth:`Plant.perturbed` accepts); validated
        with file and line like any parameters block.
    """

    signals: tuple[str, ...] | None = None
    event_changes: type[BaseModel] | None = None


class Plant(Plugin):
    """A nonlinear DAE model ``x' = f(x, z, u)``, ``0 = g(x, z, u)``, ``y = h(x, z, u)``.

    ``x`` (n,) are the states, ``z`` (k,) the algebraic variables (network voltages...),
    ``u`` (m,) the inputs, ``y`` (p,) the outputs, each named and in the units the plant
    documents. Plants are immutable: a disturbance gives a new plant (:meth:`perturbed`).
    The framework calls :meth:`f`, :meth:`g` and :meth:`h` with ``(x, z, u)`` by position;
    the names of their parameters are the plant's own.
    """

    kind = "plant"
    #: pydantic model of an operating point's ``parameters`` block in YAML (validated by the
    #: experiment schema, with file and line on error).
    OperatingPointParameters: ClassVar[type[BaseModel]] = NoParameters

    @property
    @abstractmethod
    def state_names(self) -> tuple[str, ...]: ...

    @property
    @abstractmethod
    def algebraic_names(self) -> tuple[str, ...]: ...

    @property
    @abstractmethod
    def input_names(self) -> tuple[str, ...]: ...

    @property
    @abstractmethod
    def output_names(self) -> tuple[str, ...]: ...

    @abstractmethod
    def f(self, x: np.ndarray, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State derivatives (n,), units of each state per second."""

    @abstractmethod
    def g(self, x: np.ndarray, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Algebraic residuals (k,); zero on the solution manifold."""

    @abstractmethod
    def h(self, x: np.ndarray, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Outputs (p,)."""

    @abstractmethod
    def equilibrium(self, operating_point: OperatingPoint) -> Equilibrium:
        """Solve for the equilibrium of an operating point.

        Raises
        ------
        tcscframe.errors.ModelError
            When the operating point is invalid or has no solution (e.g. power flow diverges).
        """

    def at(self, equilibrium: Equilibrium) -> "Plant":
        """This plant bound to the setpoints of ``equilibrium`` (what an operating point fixes
        besides the states: mechanical powers, voltage references, loads). ``f``, ``g``, ``h``
        and :meth:`perturbed` of the returned plant refer to that operating point. Plants
        without operating-point setpoints return themselves (the default)."""
        return self

    def jacobians(self, equilibrium: Equilibrium) -> Mapping[str, np.ndarray] | None:
        """Analytic Jacobians ``{"fx", "fz", "fu", "gx", "gz", "gu", "hx", "hz", "hu"}`` at an
        equilibrium, or ``None`` when the plant has none (numerical linearisers still work)."""
        return None

    def perturbed(self, changes: Mapping[str, Any]) -> "Plant":
        """A copy of this plant with a disturbance applied (e.g. load steps), used by
        simulators for events. The default refuses: a plant opts in."""
        raise NotImplementedError(f"plant {self.name!r} does not support events")

    def vocabulary(self) -> PlantVocabulary:
        """What this plant (with its parameters) can be asked for by name: its signals and the
        shape of event changes. The default declares nothing (permissive); parameter ranges
        belong in ``Parameters``' validators."""
        return PlantVocabulary()

    def candidate_signals(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """The inputs a damping controller could drive and the outputs it could measure on
        this plant, ``(inputs, outputs)``, for siting (:mod:`tcscframe.analysis.siting`,
        ``tcscframe sites``). Default: the plant's own inputs and outputs."""
        return tuple(self.input_names), tuple(self.output_names)

    def with_signals(self, inputs: Sequence[str], outputs: Sequence[str]) -> "Plant":
        """This plant (same states, same setpoints) with other named inputs and outputs, so
        that one linearisation per operating point gives every candidate site at once. The
        default refuses: a plant that names its signals opts in.

        Raises
        ------
        NotImplementedError
            When the plant cannot change its signals.
        tcscframe.errors.ModelError
            When a name is not a signal of the plant.
        """
        raise NotImplementedError(f"plant {self.name!r} cannot change its inputs and outputs")

    def linear_metadata(self) -> Mapping[str, Any]:
        """Metadata copied onto every linear model of this plant (e.g. which states are rotor
        speeds and which area they belong to, for the classification of modes)."""
        return {}

    def summary_quantities(self, equilibrium: Equilibrium) -> Mapping[str, float]:
        """The few numbers that characterise an operating point for a power engineer, shown as
        columns of the report's operating-point table: ``{"label (unit)": value}`` (e.g. the
        Kundur plant's ``"tie-line flow (MW)"``). Default: none."""
        return {}


# --------------------------------------------------------------------------------------------
# Linearisers
# --------------------------------------------------------------------------------------------
class Lineariser(Plugin):
    """Plant + equilibrium -> linear state-space model with the algebraic variables eliminated:
    ``A = fx - fz gz^-1 gx``, ``B = fu - fz gz^-1 gu``, ``C = hx - hz gz^-1 gx``,
    ``D = hu - hz gz^-1 gu``."""

    kind = "lineariser"

    @abstractmethod
    def linearise(self, plant: Plant, equilibrium: Equilibrium) -> LinearModel:
        """Return the model named after the equilibrium's operating point, with the plant's
        state, input and output names and its :meth:`Plant.linear_metadata`."""


# --------------------------------------------------------------------------------------------
# Uncertainty sets
# --------------------------------------------------------------------------------------------
class UncertaintySet(Plugin):
    """A set of linear models with common signals.

    Built from the linear models that the pipeline produced (one per operating point) and/or
    from the plugin's own parameters (e.g. files). All models share state, input and output
    names and sizes.
    """

    kind = "uncertainty set"

    def __init__(self, parameters=None, models: Sequence[LinearModel] = (),
                 base_dir=None):
        super().__init__(parameters)
        self._input_models = tuple(models)
        #: folder against which relative file names in the parameters are resolved (the
        #: experiment file's folder); ``None`` means the current directory.
        self.base_dir = base_dir

    @abstractmethod
    def vertices(self) -> tuple[LinearModel, ...]:
        """The generating models (vertices of a polytope)."""

    @abstractmethod
    def sample(self, count: int, seed: int | None = 0) -> tuple[LinearModel, ...]:
        """``count`` models drawn from the interior of the set, reproducibly for a seed."""

    @abstractmethod
    def contains(self, model: LinearModel, tol: float = 1e-9) -> bool:
        """Whether ``model`` belongs to the set (to tolerance ``tol`` on the matrices)."""

    @property
    def nominal(self) -> LinearModel:
        """A representative model (the first vertex by default)."""
        return self.vertices()[0]


# --------------------------------------------------------------------------------------------
# Solver backends
# --------------------------------------------------------------------------------------------
class SolverBackend(Plugin):
    """A conic solver: :class:`tcscframe.lmi.cone.ConeProgram` in,
    :class:`tcscframe.lmi.cone.ConeSolution` out (:meth:`solve`), whatever it is built on
    (its native interface, or a modelling layer such as cvxpy inside its adapter).

    ``Parameters`` holds the backend's options (tolerances, iteration limits) as given in
    YAML under ``solver: {name: ..., options: ...}``.
    """

    kind = "solver backend"
    #: Cone families the backend accepts: subset of {"lp", "soc", "psd", "qp"}. The ``auto``
    #: choice considers only backends with ``"psd"`` (every LMI is a semidefinite program).
    cones: ClassVar[frozenset[str]] = frozenset()
    #: Rank in the ``auto`` choice (lower is preferred); ``None``: never chosen automatically,
    #: only by name.
    auto_priority: ClassVar[int | None] = None
    #: Relative accuracy of a solve at the default options on small, well-posed SDPs (a
    #: first-order method reaches ~1e-3); the conformance checks' tolerances scale with it.
    accuracy: ClassVar[float] = 1e-5
    #: The ``Parameters`` field that caps the solver's iterations (``None``: none), which the
    #: conformance checks set to 1 to see that a stopped solve is never reported optimal.
    iteration_limit_parameter: ClassVar[str | None] = None

    @abstractmethod
    def solve(self, program, *, verbose: bool = False):
        """Solve a :class:`tcscframe.lmi.cone.ConeProgram` and return its
        :class:`tcscframe.lmi.cone.ConeSolution`, the status mapped onto
        :class:`SolverStatus` (``tcscframe_solvers.statuses`` for the built-in backends), the
        residuals recomputed from the program, a certificate for ``infeasible`` and
        ``unbounded``. Never raises on a solver failure: that is a status."""

    def solve_lmi(self, problem, *, verbose: bool = False):
        """Solve a :class:`tcscframe.lmi.LmiProblem`: ``(x, SolveReport)`` with ``x`` the
        stacked unknowns (``None`` when the solver gave no point or proved the problem
        empty), through :meth:`LmiProblem.cone_program <tcscframe.lmi.LmiProblem.cone_program>`
        and :meth:`solve` (the conversion counted as setup time)."""
        import time

        start = time.perf_counter()
        program = problem.cone_program()
        built = time.perf_counter() - start
        solution = self.solve(program, verbose=verbose)
        report = solution.report(self.name, built)
        return (None if report.status.proves_emptiness else solution.x), report


# --------------------------------------------------------------------------------------------
# Synthesisers
# --------------------------------------------------------------------------------------------
class Synthesiser(Plugin):
    """Uncertainty set + specification -> controller with certificate and diagnostics."""

    kind = "synthesiser"
    #: Whether :meth:`synthesise` takes the engineer's specification of the experiment
    #: (``validation.modes``, a :class:`tcscframe.analysis.EngineerSpecification`, or None
    #: without one) as the keyword argument ``modes``.
    takes_engineer_specification: ClassVar[bool] = False

    @abstractmethod
    def synthesise(self, uncertainty: UncertaintySet, specification: Specification,
                   backend: SolverBackend) -> DesignResult:
        """Design a controller ``u = K(s) y`` for every model of ``uncertainty``.

        Returns
        -------
        DesignResult
            With ``controller=None`` and a status saying why whenever the design failed.
        """


# --------------------------------------------------------------------------------------------
# Reducers
# --------------------------------------------------------------------------------------------
class Reducer(Plugin):
    """Controller + target order -> reduced controller with error bound."""

    kind = "reducer"
    #: Whether :meth:`reduce` alone works; False for a reducer that needs the plants the
    #: controller closes the loop with (it implements :meth:`reduce_in_loop`).
    needs_plants: ClassVar[bool] = False
    #: Whether ``ReductionResult.error_bound`` is an a priori bound on the H-infinity error
    #: (the conformance checks hold it to ``2 sum`` of the discarded Hankel singular values).
    has_error_bound: ClassVar[bool] = False
    #: Whether the reduced controller keeps the DC gain ``K(0)`` exactly (residualisation).
    preserves_dc_gain: ClassVar[bool] = False

    @abstractmethod
    def reduce(self, controller: LinearModel, order: int) -> ReductionResult:
        """Return a model of ``order`` states with the same inputs and outputs.

        Raises
        ------
        tcscframe.errors.ReductionError
            For an order outside ``1..n`` or a system the method cannot take.
        """

    def reduce_in_loop(self, controller: LinearModel, order: int,
                       plant_models: Sequence[LinearModel]) -> ReductionResult:
        """Reduce knowing the plants the controller will close the loop with (the vertices of
        the uncertainty set). The default ignores them (:meth:`reduce`); loop-aware reducers
        (closed-loop weighted, frequency-limited) override it."""
        return self.reduce(controller, order)


# --------------------------------------------------------------------------------------------
# Simulators
# --------------------------------------------------------------------------------------------
class Simulator(Plugin):
    """Nonlinear time-domain simulation of a plant with an optional linear controller."""

    kind = "simulator"

    @abstractmethod
    def simulate(self, plant: Plant, equilibrium: Equilibrium,
                 controller: LinearModel | None, events: Sequence[Event],
                 duration: float) -> SimulationResult:
        """Integrate from ``equilibrium`` for ``duration`` seconds.

        The controller (when given) reads the plant outputs named by its ``input_names``
        (deviations from the equilibrium) and adds its outputs to the plant inputs named by its
        ``output_names`` (deviations again). Events change the plant with
        :meth:`Plant.perturbed` at their times.
        """

    @classmethod
    def estimated_steps(cls, parameters: StrictParameters, duration: float) -> int | None:
        """The time steps a simulation of ``duration`` s takes at least (integrator steps or
        output samples, whichever is larger), so that a run can be refused before any work
        (``limits.simulation_steps``, :mod:`tcscframe.limits`); ``None``: not known."""
        return None


#: Every plugin kind, keyed by the name used in YAML sections and in ``tcscframe plugins``.
PLUGIN_KINDS: dict[str, type[Plugin]] = {
    "plant": Plant,
    "lineariser": Lineariser,
    "uncertainty set": UncertaintySet,
    "synthesiser": Synthesiser,
    "reducer": Reducer,
    "solver backend": SolverBackend,
    "simulator": Simulator,
}
