"""The design (synthesised or given), its solves and certificates, and the reduction."""

from __future__ import annotations

from typing import Annotated, Literal, Optional, Union

from pydantic import Discriminator, Tag

from .base import Number, PluginObject, RecordModel, absent, field


class SpecificationRecord(RecordModel):
    """The D-stability region: damping sector, optional decay strip and pole disk."""

    min_damping_ratio: float = field("zeta_0, minimum damping ratio, a fraction")
    min_decay_rate: Number = field("alpha, minimum decay rate, 1/s (null: none)", None)
    max_pole_magnitude: Number = field("disk radius bounding every pole, rad/s (null: none)",
                                       None)


class Certificate(RecordModel):
    """An LMI certificate, checked after the solve by an independent computation."""

    feasible: bool = field("every LMI block holds after unscaling")
    condition: str = field("the LMI test (e.g. quadratic-d-stability)")
    margins: dict[str, Number] = field("largest eigenvalue of each LMI block after "
                                       "unscaling (negative: satisfied), per block")
    worst_margin: Number = field("the largest margin, same units as margins")
    condition_numbers: dict[str, Number] = field("condition number of each Lyapunov matrix, "
                                                 "dimensionless")
    message: str = field("the verdict in words")
    checked_by: Optional[str] = field("how the margins were computed (the independent check)",
                                      None)


class Stage(RecordModel):
    """One solve of a synthesis (an SDP stage)."""

    name: str = field("stage name")
    status: str = field("solver status shared by every backend (optimal, infeasible, ...)")
    backend: str = field("solver backend")
    setup_time_s: Number = field("problem setup time, s")
    solve_time_s: Number = field("solver time, s")
    wall_time_s: Number = field("wall time of the stage, s")
    iterations: Optional[int] = field("solver iterations", None)
    solver_message: str = field("the solver's message", "")
    certificate: Optional[Certificate] = field("the stage's checked certificate", None)
    diagnostics: PluginObject = field("the synthesiser's diagnostics of the stage", {})


class SynthesisedDesign(RecordModel):
    """A controller designed by a synthesiser (or the record of the attempt)."""

    synthesiser: str = field("the synthesiser plugin")
    backend: str = field("the solver backend")
    status: Literal["feasible", "infeasible", "inaccurate", "error"] = field("the outcome")
    message: str = field("the outcome in words", "")
    specification: SpecificationRecord = field("the specification designed for")
    order: Optional[int] = field("controller order (null: no controller)")
    certificate: Optional[Certificate] = field("the design's certificate", None)
    stages: list[Stage] = field("every solve, in order", [])
    diagnostics: PluginObject = field("the synthesiser's diagnostics (pre-flight, tries)", {})


class GivenDesign(RecordModel):
    """A controller given as such (``controller:`` in the experiment), not designed."""

    source: Literal["given"] = field("always 'given'")
    label: str = field("where the controller came from")
    order: int = field("controller order")


def _design_kind(value) -> str:
    source = value.get("source") if isinstance(value, dict) else getattr(value, "source", None)
    return "GivenDesign" if source == "given" else "SynthesisedDesign"


#: A synthesised or a given controller, told apart by ``source: given`` (so that a bad field
#: is reported against the one model it belongs to, not against both).
Design = Annotated[Union[Annotated[SynthesisedDesign, Tag("SynthesisedDesign")],
                         Annotated[GivenDesign, Tag("GivenDesign")]],
                   Discriminator(_design_kind)]


class Reduction(RecordModel):
    """An order reduction of the full controller."""

    method: str = field("the reduction method")
    original_order: int = field("order of the full controller")
    order: int = field("order of the reduced controller")
    hankel_singular_values: list[Number] = field("Hankel singular values of the full "
                                                 "controller's stable part, largest first")
    error_bound: Number = field("a priori H-infinity error bound (output units per input "
                                "unit; null: the method has none)")
    hinf_error: Number = field("measured H-infinity norm of the error, output units per input "
                               "unit")
    unstable_order: int = field("states of the unstable part, kept unreduced")
    notes: str = field("what the method did", "")


class LostMode(RecordModel):
    """A mode a candidate order misses the engineer's specification at."""

    point: str = field("operating point")
    role: str = field("mode class")
    kind: str = field("mode kind")
    frequency_hz: Number = field("frequency, Hz")
    damping_ratio: Number = field("closed-loop damping ratio, a fraction")
    required_damping_ratio: Number = field("damping ratio required, a fraction")
    short_by_points: Number = field("how far below the requirement, percentage points")


class OrderCandidate(RecordModel):
    """One order tried by the order selection."""

    order: int = field("controller order tried")
    passed: bool = field("the reduction at this order meets the criterion")
    message: str = field("why the reducer refused the order (empty: it did not)", "")
    hinf_error: Number = absent("measured H-infinity error of the reduction, output units "
                                "per input unit")
    error_bound: Number = absent("its a priori error bound, same units")
    min_damping_ratio: Number = absent("the lowest closed-loop damping ratio the criterion "
                                       "found, a fraction")
    lost: Optional[list[LostMode]] = absent("the modes that miss the engineer's "
                                            "specification at this order")


class OrderSelection(RecordModel):
    """The orders tried when the reduction order is selected (``reduction.selection``)."""

    criterion: str = field("the criterion, in words")
    selected_order: Optional[int] = field("the smallest order that passed (null: none did)")
    message: str = field("the outcome in words", "")
    candidates: list[OrderCandidate] = field("every order tried, in order")
