"""The public Python API: the steps of a design as functions, for scripts and notebooks.

Every function resolves plugin names through the registry (the installed entry points) exactly
as an experiment file does, and returns the framework's own types (:mod:`tcscframe.types`);
``LinearModel.to_control()`` gives the python-control object and :func:`closed_loop` closes a
loop with the framework's sign convention (positive feedback ``u = +K y``); the ``plot_*``
functions return matplotlib figures of results. ``run_experiment`` runs a whole YAML
experiment and ``load_result`` reads a run's record back. See ``docs/api.md``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from .errors import at_operating_point
from .record import RunRecord
from .registry import get_registry
from .types import (DesignResult, Equilibrium, Event, LinearModel, OperatingPoint,
                    ReductionResult, SimulationResult, Specification, VerificationResult)


def create(kind: str, name: str, parameters: Mapping[str, Any] | None = None, **arguments):
    """An instance of the plugin ``name`` of ``kind`` (``"plant"``, ``"lineariser"``,
    ``"uncertainty set"``, ``"synthesiser"``, ``"reducer"``, ``"solver backend"``,
    ``"simulator"``) with its parameters validated by the plugin's own model."""
    return get_registry().create(kind, name, dict(parameters or {}), **arguments)


def plant(name: str, **parameters):
    """The plant ``name`` with ``parameters`` (see ``tcscframe plugins``)."""
    return create("plant", name, parameters)


def linearise(plant, operating_point: OperatingPoint | str = "base",
              lineariser: str = "analytic", **parameters) -> tuple[Equilibrium, LinearModel]:
    """The equilibrium of ``plant`` at ``operating_point`` and its linear model."""
    if isinstance(operating_point, str):
        operating_point = OperatingPoint(operating_point)
    with at_operating_point(operating_point.name):
        equilibrium = plant.equilibrium(operating_point)
        model = create("lineariser", lineariser, parameters).linearise(plant, equilibrium)
    return equilibrium, model


def uncertainty_set(models: Sequence[LinearModel], name: str = "polytope", **parameters):
    """The uncertainty set ``name`` (default: the convex hull) of ``models``."""
    return create("uncertainty set", name, parameters, models=tuple(models))


def backend(name: str = "auto", **options):
    """A solver backend by name, or for ``"auto"`` the preferred installed one."""
    return get_registry().create_backend(name, options)


def synthesise(uncertainty, specification: Specification, synthesiser: str = "dstab-lmi",
               solver: str = "auto", modes=None, **parameters) -> DesignResult:
    """A controller for every model of ``uncertainty`` meeting ``specification``
    (``DesignResult.controller`` is None when the design failed; ``status`` says why).
    ``modes``: the engineer's specification (:class:`tcscframe.analysis.EngineerSpecification`)
    for a synthesiser that takes it (``takes_engineer_specification``)."""
    plugin = create("synthesiser", synthesiser, parameters)
    extra = {"modes": modes} if plugin.takes_engineer_specification else {}
    return plugin.synthesise(uncertainty, specification, backend(solver), **extra)


def reduce(controller: LinearModel, order: int, reducer: str = "balanced-truncation",
           plants: Sequence[LinearModel] | None = None, **parameters) -> ReductionResult:
    """``controller`` reduced to ``order`` states (loop-aware reducers use ``plants``)."""
    from .reduction.core import reduce_controller

    return reduce_controller(create("reducer", reducer, parameters), controller, order, plants)


def verify(controller: LinearModel, uncertainty, specification: Specification,
           solver: str | None = "auto", interior_samples: int = 200,
           seed: int = 0) -> VerificationResult:
    """The D-stability certificate (``solver=None``: none) and the closed-loop eigenvalues of
    ``controller`` on the vertices and ``interior_samples`` interior points."""
    from .analysis.verification import verify as verify_controller

    return verify_controller(controller, uncertainty, specification,
                             None if solver is None else backend(solver),
                             interior_samples=interior_samples, seed=seed)


def simulate(plant, equilibrium: Equilibrium, controller: LinearModel | None,
             events: Sequence[Event], duration: float, simulator: str = "scipy-dae",
             **parameters) -> SimulationResult:
    """The nonlinear time response from ``equilibrium`` for ``duration`` seconds."""
    return create("simulator", simulator, parameters).simulate(plant, equilibrium, controller,
                                                               events, duration)


def closed_loop(plant_model, controller):
    """The closed loop of a plant model and a tcscframe controller with the framework's sign
    convention, positive feedback ``u = +K y`` (the controller's output is *added* to the
    plant input; python-control's ``feedback(G, K)`` would subtract it).

    Signals are matched by name: the controller's inputs are plant outputs and its outputs
    plant inputs (:func:`tcscframe.lti.loops.closed_loop`). Either argument may be a
    :class:`~tcscframe.types.LinearModel` or a python-control ``StateSpace`` with those signal
    names; the result is a python-control ``StateSpace`` when one of them was, else a
    ``LinearModel`` (states: the plant's, then the controller's; inputs and outputs: the
    plant's).
    """
    from .lti.loops import closed_loop as close

    given_control = not isinstance(plant_model, LinearModel) or not isinstance(
        controller, LinearModel)

    def model(system):
        return system if isinstance(system, LinearModel) else LinearModel.from_statespace(system)

    loop = close(model(plant_model), model(controller))
    return loop.to_control() if given_control else loop


def run_experiment(path: str | Path, out_dir: str | Path) -> RunRecord:
    """Run a YAML experiment and write its results into ``out_dir`` (atomically); returns the
    record of the run (:class:`~tcscframe.record.RunRecord`, the typed content of
    ``result.json``; it prints as a summary). The progress lines are INFO records of the
    ``tcscframe`` logger (``logging.basicConfig(level=logging.INFO)`` shows them)."""
    from .pipeline import Progress
    from .pipeline import run_experiment as run

    return run(path, out_dir, progress=Progress())


def load_result(path: str | Path) -> RunRecord:
    """The record of an earlier run read back from its ``result.json`` (or its folder),
    validated (:func:`tcscframe.results.load`: a malformed file, or one of another schema
    version, is refused in one line naming the file and the field)."""
    from .results import load

    return load(path)


# the figures of results (matplotlib Figures), public here with the steps that make them
from .report.plots import (plot_bode, plot_damping_map, plot_eigenvalues,  # noqa: E402
                           plot_simulation, plot_siting)

__all__ = ["backend", "closed_loop", "create", "linearise", "load_result", "plant",
           "plot_bode", "plot_damping_map", "plot_eigenvalues", "plot_simulation", "plot_siting",
           "reduce", "run_experiment", "simulate", "synthesise", "uncertainty_set", "verify"]
