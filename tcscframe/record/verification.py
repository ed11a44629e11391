"""The verification of every controller: on the uncertainty set, on the validation model, and against the engineer's specification."""

from __future__ import annotations

from typing import Optional

from .base import Number, PluginObject, RecordModel, absent, field
from .design import SpecificationRecord
from .plant import ClosedLoop, Loop


class VertexCheck(RecordModel):
    """The closed loop at one vertex of the uncertainty set."""

    min_damping_ratio: Number = field("minimum closed-loop damping ratio, a fraction")
    in_region: bool = field("every closed-loop pole is in the region")


class PeakGain(RecordModel):
    """The controller's peak gain over frequency (its H-infinity norm)."""

    value: Number = field("peak gain, output units per input unit (null: unstable "
                          "controller)")
    frequency_hz: Number = field("where it peaks, Hz")


class ModeVerdict(RecordModel):
    """The engineer's specification at one mode and operating point."""

    point: str = field("operating point")
    role: str = field("mode class (target, other, controller, ...)")
    kind: str = field("mode kind (inter-area, local-<area>, ...)")
    frequency_hz: Number = field("frequency of the closed-loop mode, Hz")
    open_loop_damping_ratio: Number = field("open-loop damping ratio, a fraction (null: a "
                                            "controller mode)")
    closed_loop: tuple[float, float] = field("closed-loop eigenvalue (1/s, rad/s)")
    closed_loop_damping_ratio: Number = field("closed-loop damping ratio, a fraction")
    required_damping_ratio: Number = field("damping ratio required, a fraction")
    passed: bool = field("the mode meets its requirement")


class ClassVerdict(RecordModel):
    """The engineer's specification over one mode class."""

    min_damping_ratio: Number = field("minimum closed-loop damping ratio of the class, a "
                                      "fraction")
    passed: bool = field("every mode of the class meets its requirement")


class EngineerSpecification(RecordModel):
    """The engineer's specification (``validation.modes``) of one controller, by exact
    eigenvalues at every vertex and validation operating point."""

    passed: bool = field("every mode meets its requirement")
    modes: list[ModeVerdict] = field("one verdict per mode and operating point")
    by_role: dict[str, ClassVerdict] = field("per mode class")


class ControllerCheck(RecordModel):
    """The verification of one controller: on the uncertainty set and on the validation
    model."""

    certified: Optional[bool] = field("the LMI certificate holds (null: LMI not run)")
    certificate_condition: Optional[str] = field("the LMI test that decided", None)
    certificate_margin: Number = field("worst LMI margin (negative: satisfied)", None)
    certificate_message: Optional[str] = field("the certificate's verdict in words", None)
    certificate_checked_by: Optional[str] = field("how the certificate was checked", None)
    certificate_backend: Optional[str] = field("the solver backend of the certificate (null: "
                                               "the design's own certificate)", None)
    min_damping_ratio: Number = field("minimum closed-loop damping ratio over the uncertainty "
                                      "set's vertices and interior samples, a fraction")
    min_damping_ratio_by_kind: dict[str, Number] = field("the same per kind of point "
                                                         "(vertex, interior)", {})
    points_checked: dict[str, int] = field("points checked per kind", {})
    all_points_in_region: bool = field("every pole of every checked point is in the region",
                                       True)
    meets_specification: bool = field("certified (when run) and every point in the region")
    vertices: dict[str, VertexCheck] = field("per vertex", {})
    rigid_body_modes_excluded: Optional[dict[str, list[tuple[float, float]]]] = absent(
        "rigid-body eigenvalues (1/s, rad/s) left out of the specification, per vertex")
    validation_model: dict[str, ClosedLoop] = field(
        "the closed loop with the validation model, per design and validation operating "
        "point")
    peak_gain: Optional[PeakGain] = field("the controller's peak gain", None)
    validation_min_damping_ratio: Number = field(
        "minimum closed-loop damping ratio on the validation model, a fraction", None)
    meets_specification_everywhere: bool = field(
        "meets the specification on the uncertainty set and on the validation model")
    engineer_specification: Optional[EngineerSpecification] = absent(
        "the engineer's specification (validation.modes), when asked for")
    message: Optional[str] = absent("the reduction verdict (reduced controllers only)")


class ValidationModel(RecordModel):
    """The validation model: the plant with the validation section's parameters."""

    parameters: PluginObject = field("plant parameters overridden for validation", {})
    n_states: Optional[int] = field("states of the validation model (null: none)", None)


class Verification(RecordModel):
    """The verification of every controller of the run."""

    specification: SpecificationRecord = field("the specification checked")
    validation_model: ValidationModel = field("the validation model")
    open_loop: dict[str, Loop] = field("open-loop modes of the validation model per "
                                       "operating point (empty: no validation model)", {})
    controllers: dict[str, ControllerCheck] = field(
        "per controller, keyed full, reduced, reduced:<reducer>")
