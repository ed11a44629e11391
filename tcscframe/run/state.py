"""The typed state of one run: what each stage produced, in the order the stages ran.

Each stage of :mod:`tcscframe.run` is a function that reads the :class:`RunContext` (the
experiment, the registry, the plants it has built) and the outputs of earlier stages, and
returns its own frozen output; the runner (:class:`tcscframe.pipeline.Pipeline`) stores it in
:class:`RunState`. Nothing flows backwards: the record (``result.json``) is built once from the
finished state (:func:`tcscframe.run.record.build_record`) and the writer
(:func:`tcscframe.run.outputs.write_outputs`) reads the state and the record and changes neither.

Controllers are identified by a :class:`ControllerRole`, never by parsing a label.
"""

from __future__ import annotations

import enum
import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping

from ..schema import LoadedExperiment
from ..types import (DesignResult, Equilibrium, LinearModel, ReductionResult, SimulationResult,
                     Specification, VerificationResult)

if TYPE_CHECKING:  # the maps stage imports this module; the others only for annotations
    from ..analysis.siting import SitingResult
    from ..analysis.targets import SpecificationCheck
    from ..interfaces import Plant, SolverBackend, UncertaintySet
    from ..reduction.core import OrderSelection
    from ..registry import Registry
    from ..schema import Experiment
    from .maps import MapOutcome


class RunStatus(str, enum.Enum):
    """How a run ended: ``ok``, or ``infeasible`` (the design returned no controller; the record
    of the attempt is still written)."""

    OK = "ok"
    INFEASIBLE = "infeasible"


class ControllerKind(str, enum.Enum):
    """What a controller of a run is: the designed (or given) one, or a reduction of it."""

    FULL = "full"
    REDUCED = "reduced"


@dataclass(frozen=True)
class ControllerRole:
    """The role of a controller in a run.

    Parameters
    ----------
    kind : ControllerKind
        Full (designed or given) or reduced.
    reducer : str, optional
        For a reduced controller, the name of the reducer that produced it.
    compared : bool
        True for a reduction made only to compare reducers (``reduction.compare``); False for
        the full controller and the reduction the experiment chose.
    """

    kind: ControllerKind
    reducer: str | None = None
    compared: bool = False

    @property
    def label(self) -> str:
        """The key of this controller in ``result.json`` and in file names: ``full``,
        ``reduced``, or ``reduced:<reducer>`` for a comparison."""
        if self.compared:
            return f"{self.kind.value}:{self.reducer}"
        return self.kind.value


FULL = ControllerRole(ControllerKind.FULL)


@dataclass(frozen=True)
class Linearisation:
    """Output of the ``linearise`` stage: the design plant, its equilibria and linear models
    (one per operating point, in the experiment's order)."""

    plant: "Plant"
    models: tuple[LinearModel, ...]
    equilibria: tuple[Equilibrium, ...]


@dataclass(frozen=True)
class UncertaintyOutcome:
    """Output of the ``uncertainty`` stage: the uncertainty set and its vertices."""

    uncertainty: "UncertaintySet"
    vertices: tuple[LinearModel, ...]


@dataclass(frozen=True)
class DesignOutcome:
    """Output of the ``design`` stage: a synthesised design (with its backend) or a given
    controller. ``controller`` is None exactly when the design is infeasible."""

    controller: LinearModel | None
    result: DesignResult | None = None
    backend: "SolverBackend | None" = None
    given_label: str | None = None

    @property
    def feasible(self) -> bool:
        return self.controller is not None


@dataclass(frozen=True)
class ReductionOutcome:
    """Output of the ``reduce`` stage: the chosen reduction, the order-selection trace (when
    the order was selected), and the reductions by the other reducers at the same order."""

    reducer: str
    chosen: ReductionResult
    order_selection: "OrderSelection | None" = None
    comparison: Mapping[str, ReductionResult] = field(default_factory=dict)


@dataclass(frozen=True)
class ClosedLoopPoint:
    """One closed loop of the validation model: its electromechanical mode records, minimum
    damping ratio over every mode, and whether every pole is in the specification's region."""

    modes: tuple[dict, ...]
    min_damping_ratio: float
    in_region: bool


@dataclass(frozen=True)
class ControllerVerification:
    """The verification of one controller: on the uncertainty set (``checked``) and on the
    validation model at every design and validation operating point (``validation``)."""

    role: ControllerRole
    controller: LinearModel
    checked: VerificationResult
    validation: Mapping[str, ClosedLoopPoint]
    #: the engineer's specification (``validation.modes``) at every vertex and validation
    #: model: a :class:`tcscframe.analysis.SpecificationCheck`, or None when not asked for
    modes: "SpecificationCheck | None" = None

    @property
    def validation_min_damping_ratio(self) -> float | None:
        return min((p.min_damping_ratio for p in self.validation.values()), default=None)

    @property
    def meets_specification_everywhere(self) -> bool:
        return bool(self.checked.meets_specification
                    and all(p.in_region for p in self.validation.values()))


@dataclass(frozen=True)
class VerificationOutcome:
    """Output of the ``verify`` stage."""

    specification: Specification
    validation_models: tuple[LinearModel, ...]
    open_loop_modes: Mapping[str, tuple[dict, ...]]
    controllers: Mapping[ControllerRole, ControllerVerification]


@dataclass(frozen=True)
class SimulationOutcome:
    """Output of the ``simulate`` stage: one nonlinear time response per run label
    (``open loop``, ``closed loop (full)``, ``closed loop (reduced)``)."""

    runs: Mapping[str, SimulationResult]
    summary: Mapping[str, Any]


@dataclass
class RunContext:
    """What every stage may read: the loaded experiment, the registry, the progress printer,
    and the plants built so far (one per distinct parameter set, built once)."""

    loaded: LoadedExperiment
    registry: "Registry"
    progress: Callable[[str], None]
    _plants: dict = field(default_factory=dict)

    @property
    def experiment(self):
        return self.loaded.experiment

    def plant(self, overrides: Mapping[str, Any] | None = None):
        """The experiment's plant with ``overrides`` of its parameters (built once per
        distinct parameter set: plants are immutable)."""
        params = {**self.experiment.plant.parameters, **(overrides or {})}
        key = json.dumps(params, sort_keys=True, default=repr)
        if key not in self._plants:
            self._plants[key] = self.registry.create("plant", self.experiment.plant.name, params)
        return self._plants[key]


@dataclass
class RunState:
    """Everything a run produced, stage by stage (None: the stage did not run), with the
    experiment that asked for it and the specification every stage used."""

    experiment: "Experiment"
    specification: Specification | None
    linearisation: Linearisation | None = None
    uncertainty: UncertaintyOutcome | None = None
    design: DesignOutcome | None = None
    reduction: ReductionOutcome | None = None
    verification: VerificationOutcome | None = None
    simulation: SimulationOutcome | None = None
    #: robustness maps by name (:func:`tcscframe.run.maps.run_maps`)
    maps: Mapping[str, "MapOutcome"] | None = None
    #: the siting stage's ranking (:class:`tcscframe.analysis.siting.SitingResult`)
    siting: "SitingResult | None" = None
    #: the deployable forms of every controller by label
    #: (:func:`tcscframe.run.deploy.deployment_record`), when computed during the run
    deployment: Mapping[str, dict] | None = None
    #: PNG bytes of the report's figures drawn while the run went on, by figure key (the
    #: writer saves them instead of drawing them again)
    rendered_figures: dict[str, bytes] = field(default_factory=dict)
    timings_s: dict[str, float] = field(default_factory=dict)
    status: RunStatus = RunStatus.OK

    def controllers(self) -> dict[ControllerRole, LinearModel]:
        """Every controller of the run by role: full, the chosen reduction, the comparisons."""
        out: dict[ControllerRole, LinearModel] = {}
        if self.design is not None and self.design.controller is not None:
            out[FULL] = self.design.controller
        if self.reduction is not None:
            out[ControllerRole(ControllerKind.REDUCED, self.reduction.reducer)] = \
                self.reduction.chosen.controller
            for name, candidate in self.reduction.comparison.items():
                out[ControllerRole(ControllerKind.REDUCED, name, compared=True)] = \
                    candidate.controller
        return out

    def backend(self):
        """The solver backend of the design, if one was used."""
        return None if self.design is None else self.design.backend


__all__ = ["RunStatus", "ControllerKind", "ControllerRole", "FULL", "Linearisation",
           "UncertaintyOutcome", "DesignOutcome", "ReductionOutcome", "ClosedLoopPoint",
           "ControllerVerification", "VerificationOutcome", "SimulationOutcome", "RunContext",
           "RunState"]
