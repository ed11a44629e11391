"""The typed record of a run: the pydantic models ``result.json`` is written from, read back
into and described by (its JSON Schema is :meth:`RunRecord.model_json_schema`).

Every model is frozen and refuses unknown fields, so a misspelt or renamed field fails at
validation, naming the field. Units are in each field's description. Damping ratios are
dimensionless fractions (``0.05`` is 5 %), frequencies of modes Hz, real and imaginary parts of
eigenvalues 1/s and rad/s, times s. What a plugin alone defines (equilibrium diagnostics,
solver diagnostics, plant parameters) stays a JSON object: the framework states its own
fields, not a plugin's.

Optional sections a run did not produce are left out of ``result.json`` (not written as
``null``), as they always were; reading a file back fills them with ``None``.

The record is versioned by :data:`RESULT_SCHEMA_VERSION`: a field may be added without a new
version, a field removed or changed in meaning only with one.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Literal, Optional, Union

from pydantic import (BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, Tag,
                      model_serializer, model_validator)

from .display import html_table, percent
from .results import to_jsonable

RESULT_SCHEMA_VERSION = "1"


def _finite_or_none(value):
    """JSON has no NaN or infinity: a non-finite number is recorded as ``null``."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value) if math.isfinite(value) else None
    return to_jsonable(value)


#: A number that may be undefined (``null``: NaN or infinite where it was computed).
Number = Annotated[Optional[float], BeforeValidator(_finite_or_none)]
#: A JSON object whose fields a plugin defines (numpy values are converted on the way in).
PluginObject = Annotated[dict[str, Any], BeforeValidator(to_jsonable)]


def _is_none(value) -> bool:
    return value is None


def absent(description: str, default=None):
    """A field left out of ``result.json`` when it is None (a section the run did not have)."""
    return Field(default, description=description, exclude_if=_is_none)


def field(description: str, default=..., **kwargs):
    return Field(default, description=description, **kwargs)


class RecordModel(BaseModel):
    """Base of every model of the record: frozen, unknown fields refused."""

    model_config = ConfigDict(frozen=True, extra="forbid")


class _FlattenedExtras(RecordModel):
    """A model whose fields of free names (library versions, map coordinates) sit beside its
    fixed ones in the JSON object: they are collected into the field named by
    ``extras_field`` on the way in and put back beside the others on the way out (pydantic's
    ``extra="allow"`` would accept them untyped and any misspelt fixed field with them)."""

    extras_field: ClassVar[str] = ""
    #: the JSON Schema of each value of a free name
    extras_schema: ClassVar[dict] = {}

    @model_validator(mode="before")
    @classmethod
    def _collect(cls, data):
        if not isinstance(data, dict):
            return data
        known = set(cls.model_fields)
        extras = {k: v for k, v in data.items() if k not in known}
        return {**{k: v for k, v in data.items() if k in known},
                cls.extras_field: {**data.get(cls.extras_field, {}), **extras}}

    @model_serializer(mode="wrap")
    def _flatten(self, handler):
        data = handler(self)
        return {**{k: v for k, v in data.items() if k != self.extras_field},
                **data[self.extras_field]}

    @classmethod
    def __get_pydantic_json_schema__(cls, core_schema, handler):
        schema = handler.resolve_ref_schema(handler(core_schema))
        schema["properties"].pop(cls.extras_field, None)
        schema["additionalProperties"] = cls.extras_schema
        return schema


# ------------------------------------------------------------------------- modes and loops ----
class Mode(RecordModel):
    """One oscillatory mode (one eigenvalue of each conjugate pair, ``imag > 0``)."""

    real: float = field("real part of the eigenvalue, 1/s")
    imag: float = field("imaginary part of the eigenvalue, rad/s")
    frequency_hz: float = field("frequency, Hz (imag / 2 pi)")
    damping_ratio: float = field("damping ratio -real/|lambda|, a fraction (0.05 = 5 %)")
    kind: str = field("inter-area, local-<area>, or oscillatory (a plant without speed "
                      "states)")
    speed_participation: Number = field("share of the mode's participation held by the "
                                        "speed states, 0-1 (null without speed states)", None)
    dominant: list[tuple[str, float]] = field("the most participating states and their "
                                              "participation factors, largest first", [])
    speed_shape: dict[str, tuple[float, float]] = field(
        "speed mode shape per speed state: (magnitude normalised to 1, angle in degrees)", {})


class Loop(RecordModel):
    """The modes of one model (open loop) at one operating point or vertex."""

    modes: list[Mode] = field("the oscillatory modes")
    min_damping_ratio: Number = field("minimum damping ratio over every mode of the model "
                                      "(not only the listed ones), a fraction")


class ClosedLoop(Loop):
    """The closed loop of one controller with the validation model at one operating point."""

    in_region: bool = field("every closed-loop pole is in the specification's region")


# ------------------------------------------------------------------- plant and uncertainty ----
class DesignModel(RecordModel):
    """The design plant's linear model (the same signals at every operating point)."""

    n_states: int = field("number of states")
    state_names: list[str] = field("state names")
    inputs: list[str] = field("input names")
    outputs: list[str] = field("output names")


class OperatingPointRecord(RecordModel):
    """One design operating point: what defines it, its equilibrium and open-loop modes."""

    parameters: PluginObject = field("the operating point's parameters (the plant's)")
    equilibrium: PluginObject = field("the plant's diagnostics of the equilibrium "
                                      "(power flow, setpoints; units in the plant's names)")
    summary: dict[str, Number] = field("the plant's summary quantities, 'label (unit)': "
                                       "value", {})
    open_loop: Loop = field("open-loop modes of the design model")


class UncertaintyRecord(RecordModel):
    """The uncertainty set the design used."""

    name: str = field("the uncertainty-set plugin")
    vertices: list[str] = field("vertex names")
    n_states: int = field("states of every vertex")
    open_loop_min_damping_ratio: dict[str, Number] = field(
        "minimum open-loop damping ratio per vertex, a fraction")
    rigid_body_removed: Optional[list[Any]] = absent(
        "the rigid-body / reference modes taken out of the design model")
    open_loop: Optional[dict[str, Loop]] = absent(
        "modes of each vertex (runs without a plant: models from files or generated)")


# -------------------------------------------------------------------------------- design ----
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


# -------------------------------------------------------------------------- verification ----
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


# ------------------------------------------------------------------------------ siting ----
class TargetMode(RecordModel):
    """A mode siting looks for actuators and signals for."""

    label: str = field("the mode's label")
    kind: str = field("mode kind")
    frequency_hz: Number = field("frequency, Hz")
    worst_damping_ratio: Number = field("worst open-loop damping ratio over the points, a "
                                        "fraction")
    eigenvalues: list[tuple[float, float]] = field("the mode's eigenvalue at each point "
                                                   "(1/s, rad/s)")


class Site(RecordModel):
    """An actuator input driven from a measured output."""

    input: str = field("plant input (actuator)")
    output: str = field("plant output (measurement)")


class SiteMeasure(Site):
    """The measures of one site for one target mode, worst case over the points."""

    mode: str = field("target mode label")
    controllability: Number = field("geometric controllability, 0-1")
    observability: Number = field("geometric observability, 0-1")
    joint: Number = field("joint measure (product at each point, minimum over the points), 0-1")
    residue: Number = field("smallest |residue| over the points, output units per input "
                            "unit per s")
    residue_angle_deg: Number = field("angle of that residue, degrees")
    worst_point: str = field("operating point of the smallest joint measure")


class Siting(RecordModel):
    """The ranking of candidate sites per target mode (docs/siting.md)."""

    points: list[str] = field("operating points ranked over")
    reach_fraction: float = field("a proposed site reaches this fraction of the best joint "
                                  "measure, 0-1")
    modes: list[TargetMode] = field("target modes")
    proposed: list[Site] = field("proposed sites")
    unreachable: list[str] = field("target modes no candidate reaches")
    measures: list[SiteMeasure] = field("every site for every target mode")


# ------------------------------------------------------------------------- simulation ----
class SimulationEvent(RecordModel):
    """A disturbance of a simulation."""

    time: float = field("time of the event, s")
    changes: PluginObject = field("what changes (the plant's parameters)", {})
    label: str = field("the event in words", "")


class OutputResponse(RecordModel):
    """One output of a simulation, as a deviation from its initial value (output units)."""

    max_abs_deviation: Number = field("largest |deviation|, output units")
    final_deviation: Number = field("deviation at the end, output units")
    settling_time_s: Number = field("time after the last event to stay in the settling band, "
                                    "s (null: not settled)")


class InputEffort(RecordModel):
    """One plant input (actuator) of a simulation."""

    max_abs_deviation: Number = field("largest |deviation| from its initial value, input "
                                      "units")


class DominantMode(RecordModel):
    """The oscillation identified from the first output after the last event (0.1-2 Hz)."""

    frequency_hz: Number = absent("frequency, Hz")
    damping_ratio: Number = absent("damping ratio, a fraction")
    amplitude: Number = absent("amplitude, output units")
    fit_residual: Number = absent("relative residual of the fit")
    error: Optional[str] = absent("why no mode was identified")


class SimulationRun(RecordModel):
    """One nonlinear time response."""

    diagnostics: PluginObject = field("the simulator's diagnostics (status, message, steps)")
    outputs: dict[str, OutputResponse] = field("per output")
    inputs: dict[str, InputEffort] = field("per plant input", {})
    dominant_mode_signal: Optional[str] = absent("the output the dominant mode was "
                                                 "identified from")
    dominant_mode: Optional[DominantMode] = absent("the dominant oscillation")

    @property
    def stopped_early(self) -> bool:
        """The simulator reports the run as failed: it stopped before its end
        (``diagnostics["status"]``, the simulator contract's)."""
        return self.diagnostics.get("status") == "failed"

    @property
    def diagnostic_message(self) -> str:
        """The simulator's message (``diagnostics["message"]``), empty without one."""
        return str(self.diagnostics.get("message") or "")


class Simulation(RecordModel):
    """The nonlinear time simulations of the run (arrays in ``simulations.npz``)."""

    duration_s: float = field("simulated time, s")
    events: list[SimulationEvent] = field("the disturbances", [])
    settling_band: float = field("settling band, a fraction of the peak deviation")
    runs: dict[str, SimulationRun] = field("per run label (open loop, closed loop (<label>))")
    arrays: dict[str, str] = field("prefix of each run's arrays in simulations.npz -> run "
                                   "label")


# ------------------------------------------------------------------------- deployment ----
class Deployability(RecordModel):
    """The controller as a device to install."""

    order: int = field("controller order")
    dc_gain: Number = field("gain at 0 Hz, output units per input unit")
    has_washout: bool = field("zero DC gain")
    max_pole_real_part: Number = field("largest real part of a controller pole, 1/s (null: "
                                       "no poles)")
    stable: bool = field("the controller itself is stable")
    peak_gain_in_band: Number = field("peak gain over band_hz, output units per input unit")
    peak_gain_frequency_hz: Number = field("where it peaks, Hz")
    band_hz: tuple[float, float] = field("the band checked, Hz")
    problems: list[str] = field("what stands in the way of installing it", [])


class LeadLagStage(RecordModel):
    """One lead-lag stage (1 + s T_lead) / (1 + s T_lag)."""

    T_lead: float = field("lead time constant, s")
    T_lag: float = field("lag time constant, s")


class SecondOrderSection(RecordModel):
    """One section (1 + b1 s + b2 s^2) / (1 + a1 s + a2 s^2)."""

    numerator_b1_b2: tuple[float, float] = field("b1 (s), b2 (s^2)")
    denominator_a1_a2: tuple[float, float] = field("a1 (s), a2 (s^2)")


class LeadLagChain(RecordModel):
    """A chain of washouts, lead-lag stages and second-order sections."""

    gain: float = field("gain, output units per input unit")
    washouts_s: list[float] = field("washout time constants T_w, s")
    stages_s: list[LeadLagStage] = field("lead-lag stages")
    sections: list[SecondOrderSection] = field("second-order sections")
    exact: bool = field("reproduces the controller (not a fit)")
    max_relative_error: Number = field("largest error over band_hz relative to the peak "
                                       "gain, a fraction")
    band_hz: tuple[float, float] = field("band of the comparison, Hz")
    order: int = field("order of the chain")
    notes: list[str] = field("how the chain was obtained", [])
    form: str = field("the formula the parameters fill")


class LeadLagForm(RecordModel):
    """A controller as one device model's parameter set (PST pss, PSS/E IEEEST)."""

    exact: Optional[bool] = field("the parameters reproduce the controller (null: no form)")
    parameters: Optional[dict[str, float]] = field("the device's parameters (time constants "
                                                   "s, gains output per input unit)")
    max_relative_error: Number = absent("largest error over 0.1-3 Hz relative to the peak "
                                        "gain, a fraction")
    reason: Optional[str] = absent("why there is no parameter set")
    reason_not_exact: Optional[str] = absent("why the parameters are fitted, not exact")
    fitted_chain: Optional[LeadLagChain] = absent("the fitted chain")
    accepted: Optional[bool] = absent("the fit is close enough to be written as a device row")


class LeadLag(RecordModel):
    """The lead-lag forms of one controller (``controller-<label>-leadlag.json``)."""

    input: list[str] = field("controller inputs")
    output: list[str] = field("controller outputs")
    chain: Optional[LeadLagChain] = field("the exact chain (null: none, see refused)")
    refused: Optional[str] = absent("why the controller has no lead-lag form")
    pst: LeadLagForm = field("PST pss_con parameters")
    ieeest: LeadLagForm = field("PSS/E IEEEST parameters")


class Discretisation(RecordModel):
    """The discrete-time version of one controller (``controller-<label>-discrete.npz``)."""

    sample_rate_hz: float = field("sample rate, Hz")
    dt_s: float = field("sample time, s")
    method: str = field("the discretisation method")
    prewarp_hz: float = field("prewarp frequency, Hz")
    max_relative_error: Number = field("largest frequency-response error up to 0.2 x Nyquist "
                                       "relative to the peak gain, a fraction")
    band_hz: tuple[float, float] = field("band of the comparison, Hz")


class Deployment(RecordModel):
    """The deployable forms of one controller."""

    checks: Deployability = field("deployability checks")
    leadlag: LeadLag = field("lead-lag forms")
    discrete: Discretisation = field("discrete-time version")


# ------------------------------------------------------------------------------- maps ----
class MapAxis(RecordModel):
    """One axis of a robustness map."""

    name: str = field("axis name")
    set: list[str] = field("the dotted parameter paths it sets")
    values: list[float] = field("the values along the axis (the parameters' units)")


class MapWorst(_FlattenedExtras):
    """The worst point of one loop of a map; its coordinates are stored under the axis names
    beside the two numbers."""

    extras_field: ClassVar[str] = "coordinates"
    extras_schema: ClassVar[dict] = {"type": "number"}
    min_damping_ratio: Number = field("minimum damping ratio over the map, a fraction")
    frequency_hz: Number = field("frequency of that mode, Hz")
    coordinates: dict[str, float] = field("the point, per axis name (the parameters' units)",
                                          {})


class MapVertex(RecordModel):
    """An operating point of the experiment on the map's axes."""

    name: str = field("operating point")
    coordinates: list[float] = field("its value on each axis")


class FailedPoint(RecordModel):
    """A map point without an equilibrium."""

    name: str = field("point name")
    error: str = field("why")


class RobustnessMap(RecordModel):
    """One robustness map: the minimum damping ratio over a 2-D grid of operating points."""

    name: str = field("map name")
    axes: list[MapAxis] = field("the two axes (rows, columns)")
    plant_parameters: PluginObject = field("plant parameters overridden for the map", {})
    n_points: int = field("points of the grid")
    executor: str = field("where the points were evaluated")
    workers: int = field("workers")
    wall_time_s: float = field("wall time, s")
    specification_min_damping_ratio: Number = field("the specification's zeta_0, a fraction")
    min_damping_ratio: dict[str, list[list[Number]]] = field(
        "per loop (open loop, controller labels), the grid of minimum damping ratios "
        "(fractions; null: no equilibrium), row-major")
    least_damped_frequency_hz: dict[str, list[list[Number]]] = field(
        "per loop, the grid of the least-damped mode's frequency, Hz")
    worst: dict[str, Optional[MapWorst]] = field("per loop, the worst point (null: none "
                                                 "evaluated)")
    share_meeting_specification: dict[str, float] = field(
        "per loop, the share of evaluated points meeting the specification, 0-1")
    vertices: list[MapVertex] = field("the experiment's operating points on the axes", [])
    failed_points: list[FailedPoint] = field("points without an equilibrium", [])


# --------------------------------------------------------------------------- software ----
class PluginVersion(RecordModel):
    """A plugin that produced the result."""

    kind: str = field("plugin kind")
    name: str = field("plugin name")
    source: Optional[str] = field("the entry point's source", None)
    distribution: Optional[str] = field("the distribution that provides it", None)
    version: Optional[str] = field("its version", None)


class Software(_FlattenedExtras):
    """Versions of Python, tcscframe, the libraries and plugins that produced the result; the
    libraries' versions are stored under their distribution names."""

    extras_field: ClassVar[str] = "libraries"
    extras_schema: ClassVar[dict] = {"type": "string"}
    python: str = field("Python version")
    platform: Optional[str] = field("the platform string", None)
    tcscframe: str = field("tcscframe version")
    plugins: list[PluginVersion] = field("the plugins used", [])
    libraries: dict[str, str] = field("version per library distribution", {})


# --------------------------------------------------------------------------------- run ----
class RunRecord(RecordModel):
    """The record of one run: what ``result.json`` holds.

    Optional sections are None when the run did not have them (an open-loop study has no
    design, a run without a plant no operating points). ``repr`` is one line and
    ``_repr_html_`` a summary table (:mod:`tcscframe.display`).
    """

    model_config = ConfigDict(frozen=True, extra="forbid", title="tcscframe result")

    schema_version: Literal["1"] = field("version of this record's schema")
    experiment: str = field("experiment name")
    description: str = field("experiment description", "")
    source: str = field("the experiment file")
    status: Literal["ok", "infeasible"] = field("how the run ended")
    timings_s: dict[str, Number] = field("wall time per stage and total, s")
    design_model: Optional[DesignModel] = absent("the design plant's linear model")
    operating_points: Optional[dict[str, OperatingPointRecord]] = absent(
        "the design operating points, in the experiment's order")
    uncertainty: Optional[UncertaintyRecord] = absent("the uncertainty set")
    design: Optional[Design] = absent("the design or given controller")
    order_selection: Optional[PluginObject] = absent("the orders tried when the reduction "
                                                     "order was selected")
    reduction: Optional[Reduction] = absent("the chosen reduction")
    reduction_comparison: Optional[dict[str, Reduction]] = absent(
        "the reductions by the compared reducers at the same order")
    verification: Optional[Verification] = absent("the verification of every controller")
    maps: Optional[dict[str, RobustnessMap]] = absent("robustness maps by name")
    siting: Optional[Siting] = absent("candidate sites per target mode, worst case over the "
                                      "operating points (docs/siting.md)")
    simulation: Optional[Simulation] = absent("nonlinear time simulations")
    deployment: Optional[dict[str, Deployment]] = absent(
        "keyed like verification.controllers: every controller the run writes")
    software: Software = field("versions of what produced the result")
    figures: dict[str, str] = field("figure key -> file name in the run folder", {})
    files: list[str] = field("every file the run writes", [])

    def summary_rows(self) -> list[tuple[str, Any]]:
        """Status, the verdict per controller, the wall time and the files of the run."""
        rows = [("experiment", self.experiment), ("status", self.status)]
        if self.design is not None:
            rows.append(("design", self.design.source if isinstance(self.design, GivenDesign)
                         else self.design.status))
        verification = self.verification
        for label, entry in (verification.controllers.items() if verification else ()):
            worst = [v for v in (entry.min_damping_ratio, entry.validation_min_damping_ratio)
                     if v is not None]
            rows.append((f"{label} controller", f"min damping {percent(min(worst))}" if worst
                         else "-"))
        points = self.operating_points or {}
        if points and verification is None:
            zeta = [p.open_loop.min_damping_ratio for p in points.values()
                    if p.open_loop.min_damping_ratio is not None]
            rows.append(("open loop, minimum damping", percent(min(zeta)) if zeta else "-"))
        total = self.timings_s.get("total")
        if total is not None:
            rows.append(("wall time", f"{total:.2f} s"))
        rows.append(("files", len(self.files)))
        return rows

    def __repr__(self) -> str:
        return "RunRecord(" + ", ".join(f"{k}: {v}" for k, v in self.summary_rows()) + ")"

    def _repr_html_(self) -> str:
        return html_table(f"tcscframe run {self.experiment!r}", self.summary_rows())


def result_schema() -> dict[str, Any]:
    """The JSON Schema of ``result.json`` (draft 2020-12), from :class:`RunRecord`."""
    schema = RunRecord.model_json_schema()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": f"https://tcscframe.invalid/schemas/result-{RESULT_SCHEMA_VERSION}.json",
            **schema}


__all__ = [name for name, value in list(globals().items())
           if isinstance(value, type) and issubclass(value, RecordModel)
           and not name.startswith("_")] + ["RESULT_SCHEMA_VERSION", "result_schema"]
