"""Controller order reduction around the reducer plugins: stable/unstable split, order
selection, comparison of reducers and the verification of the reduced controller in the loop;
and (:mod:`~tcscframe.reduction.reduced_design`) the reduction of a whole polytope with one
projection, for the reduce-then-design-then-certify route at scale; and
(:mod:`~tcscframe.reduction.targeted`) the projection onto the target modes and the floor
certificate of the engineer's specification through the LMI route.
"""

from .core import (StableUnstableSplit, is_kept_pole, stable_unstable_split, parallel, check_order,
                   reduce_controller, closed_loop_min_damping, ReducedControllerWarning,
                   OrderCandidate, OrderSelection, select_order, compare_reducers,
                   reduction_verdict, ReductionCheck, verify_reduction, verification_criterion,
                   SpecificationKept, specification_criterion)
from .reduced_design import (PolytopeReduction, ReducedOrderWarning, reduce_polytope,
                             reduce_then_design, reduced_vertices_keep_modes, RequiredOrder,
                             modal_reduced_order,
                             required_design_order, certify_on_polytope, VERDICT_CERTIFIED,
                             VERDICT_UNCERTIFIED)
from .targeted import TargetedRegions, certify_floor, target_projection, targeted_regions

__all__ = [
    "StableUnstableSplit", "is_kept_pole", "stable_unstable_split", "parallel", "check_order",
    "reduce_controller", "closed_loop_min_damping", "ReducedControllerWarning",
    "OrderCandidate", "OrderSelection", "select_order", "compare_reducers",
    "reduction_verdict", "ReductionCheck", "verify_reduction", "verification_criterion",
    "SpecificationKept", "specification_criterion",
    "PolytopeReduction", "ReducedOrderWarning", "reduce_polytope", "reduce_then_design",
    "reduced_vertices_keep_modes", "modal_reduced_order",
    "RequiredOrder", "required_design_order", "certify_on_polytope", "VERDICT_CERTIFIED",
    "VERDICT_UNCERTIFIED", "TargetedRegions", "certify_floor", "target_projection",
    "targeted_regions",
]
