"""Controller order reduction around the reducer plugins: stable/unstable split, order
selection, comparison of reducers and the verification of the reduced controller in the loop;
and (:mod:`~tcscframe.reduction.reduced_design`) the reduction of a whole polytope with one
projection, for the reduce-then-design-then-certify route at scale.
"""

from .core import (StableUnstableSplit, is_kept_pole, stable_unstable_split, parallel, check_order,
                   reduce_controller, closed_loop_min_damping, ReducedControllerWarning,
                   OrderCandidate, OrderSelection, select_order, compare_reducers,
                   reduction_verdict, ReductionCheck, verify_reduction, verification_criterion)
from .reduced_design import (PolytopeReduction, reduce_polytope, reduce_then_design,
                             reduced_vertices_keep_modes, RequiredOrder, required_design_order,
                             certify_on_polytope, VERDICT_CERTIFIED, VERDICT_UNCERTIFIED)

__all__ = [
    "StableUnstableSplit", "is_kept_pole", "stable_unstable_split", "parallel", "check_order",
    "reduce_controller", "closed_loop_min_damping", "ReducedControllerWarning",
    "OrderCandidate", "OrderSelection", "select_order", "compare_reducers",
    "reduction_verdict", "ReductionCheck", "verify_reduction", "verification_criterion",
    "PolytopeReduction", "reduce_polytope", "reduce_then_design", "reduced_vertices_keep_modes",
    "RequiredOrder", "required_design_order", "certify_on_polytope", "VERDICT_CERTIFIED",
    "VERDICT_UNCERTIFIED",
]
