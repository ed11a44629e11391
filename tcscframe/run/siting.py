"""The siting stage: the experiment's plant with every candidate signal, linearised at its
operating points, and the sites ranked (:mod:`tcscframe.analysis.siting`).

The plant names its candidates (:meth:`tcscframe.interfaces.Plant.candidate_signals`) and
gives a copy of itself with them as inputs and outputs
(:meth:`tcscframe.interfaces.Plant.with_signals`); a plant that cannot change its signals is
sited with its own inputs and outputs. The target modes are the experiment's
``validation.modes`` targets when it has them, else the electromechanical modes below
``max_damping``.
"""

from __future__ import annotations

from typing import Sequence

from ..analysis.siting import SitingResult, rank_sites
from ..analysis.targets import ModeSelector
from ..errors import ModelError
from .linearise import linearise_points
from .state import RunContext


def experiment_selectors(experiment) -> tuple[ModeSelector, ...]:
    """The target-mode selectors of the experiment's engineer's specification (none without
    ``validation.modes``)."""
    modes = experiment.validation.modes if experiment.validation is not None else None
    return () if modes is None else tuple(t.selector for t in modes.build().targets)


def site(context: RunContext, inputs: Sequence[str] | None = None,
         outputs: Sequence[str] | None = None, *, selectors: Sequence[ModeSelector] | None = None,
         max_damping: float = 0.05, pairing: str = "local",
         reach_fraction: float = 0.5, sites_per_mode: int = 1) -> SitingResult:
    """Rank the candidate sites of the experiment's plant (module docstring); ``inputs`` /
    ``outputs`` replace the plant's candidates, ``selectors`` the experiment's targets."""
    experiment = context.experiment
    if experiment.plant is None:
        raise ModelError("siting needs an experiment with a plant (and operating points)")
    plant = context.plant()
    own_inputs, own_outputs = plant.candidate_signals()
    inputs = tuple(inputs or own_inputs)
    outputs = tuple(outputs or own_outputs)
    if (inputs, outputs) != (tuple(plant.input_names), tuple(plant.output_names)):
        try:
            plant = plant.with_signals(inputs, outputs)
        except NotImplementedError as exc:
            raise ModelError(f"{exc}: site it with its own signals "
                             f"({', '.join(plant.input_names)} / "
                             f"{', '.join(plant.output_names)})") from None
    models, _equilibria = linearise_points(context, plant, experiment.operating_points,
                                           f"{len(inputs)} candidate inputs, {len(outputs)} "
                                           "candidate outputs")
    if selectors is None:
        selectors = experiment_selectors(experiment)
    try:
        result = rank_sites(models, selectors, max_damping=max_damping, pairing=pairing,
                            reach_fraction=reach_fraction, sites_per_mode=sites_per_mode)
    except ValueError as exc:
        raise ModelError(str(exc)) from None
    context.progress(f"ranked {len({m.site for m in result.measures})} sites for "
                     f"{len(result.modes)} target modes")
    return result
