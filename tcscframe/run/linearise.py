"""Stage 1, ``linearise``: the plant's equilibrium and linear model at each operating point."""

from __future__ import annotations

from typing import Sequence

from ..errors import at_operating_point
from ..types import OperatingPoint
from .state import Linearisation, RunContext


def linearise_points(context: RunContext, plant, points: Sequence, label: str):
    """Equilibria and linear models of ``plant`` at ``points`` (schema operating points), with
    the experiment's lineariser. Returns ``(models, equilibria)`` as tuples."""
    spec = context.experiment.lineariser
    lineariser = context.registry.create("lineariser", spec.name, spec.parameters)
    models, equilibria = [], []
    for point in points:
        with at_operating_point(point.name):
            equilibrium = plant.equilibrium(OperatingPoint(point.name, point.parameters))
            equilibria.append(equilibrium)
            models.append(lineariser.linearise(plant, equilibrium))
    context.progress(f"linearised {len(models)} operating points ({label}, "
                     f"{models[0].n_states} states)")
    return tuple(models), tuple(equilibria)


def linearise(context: RunContext) -> Linearisation:
    """The design plant at every operating point of the experiment."""
    experiment = context.experiment
    context.progress(f"plant {experiment.plant.name!r}: equilibria and linear models")
    plant = context.plant()
    models, equilibria = linearise_points(context, plant, experiment.operating_points,
                                          "design plant")
    return Linearisation(plant, models, equilibria)
