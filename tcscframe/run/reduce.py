"""Stage 4, ``reduce``: order reduction of the full controller, order selection, comparison."""

from __future__ import annotations

from ..errors import ReductionError
from ..reduction.core import reduce_controller, select_order, specification_criterion
from .state import ReductionOutcome, RunContext, UncertaintyOutcome
from .verify import validation_models, verify_controller


def reduce(context: RunContext, controller, uncertainty: UncertaintyOutcome, specification,
           backend) -> ReductionOutcome:
    spec = context.experiment.reduction
    plants = uncertainty.vertices
    reducer = context.registry.create("reducer", spec.name, spec.parameters)
    trace = None
    if spec.selection is not None:
        if spec.selection.criterion == "error-bound":
            criterion = spec.selection.tolerance
        elif spec.selection.criterion == "engineer-specification":
            # the schema guarantees validation.modes; judged where the full one is judged
            criterion = specification_criterion(
                tuple(plants) + tuple(validation_models(context)),
                context.experiment.validation.modes.build())
        else:  # "verification": the schema guarantees a validation section
            def criterion(candidate) -> bool:
                return verify_controller(context, candidate, uncertainty, specification,
                                         backend, samples=0).meets_specification
        reduced, trace = select_order(reducer, controller, spec.selection.orders, criterion,
                                      plant_models=plants)
        if reduced is None:
            # the reducer refused every order: there is no fallback to report on
            raise ReductionError(
                f"reducer {spec.name!r} reduced the controller at none of the orders "
                f"{sorted(set(spec.selection.orders))}: " + "; ".join(
                    f"order {c['order']}: {c['message']}" for c in trace["candidates"]))
    else:
        reduced = reduce_controller(reducer, controller, spec.order, plants)
    comparison = {other: reduce_controller(context.registry.create("reducer", other),
                                           controller, reduced.order, plants)
                  for other in spec.compare}
    context.progress(f"reduction {spec.name!r}: order {reduced.original_order} -> "
                     f"{reduced.order}, H-inf error {reduced.hinf_error:.3g}")
    return ReductionOutcome(spec.name, reduced, trace, comparison)
