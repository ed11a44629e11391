"""The experiment schema (pydantic v2) and its two-phase validation.

Phase one validates the document's structure (:class:`Experiment`): unknown keys are errors,
types are checked, floats are finite. Phase two (:mod:`tcscframe.checks`) resolves every
``name:`` against the plugin registry (an unknown name lists the available ones), validates
each ``parameters:`` block with that plugin's own model (and each operating point's
``parameters`` with the plant's ``OperatingPointParameters``) and checks the sections against
each other (unique operating-point names, simulation events and signals, backends installed).
Every problem is reported as ``FILE:LINE: dotted.field.path: message``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, Mapping

from pydantic import Field, ValidationError, model_validator

from .checks import check_experiment, pydantic_issues
from .errors import ConfigurationError, PluginError
from .interfaces import StrictParameters
from .registry import AUTO_BACKEND, Registry, get_registry
from .config.grids import expand_grids
from .config.maps import MapSpec, map_point_issues
from .limits import Limits
from .yamlio import line_of, load_yaml


class PluginRef(StrictParameters):
    """A plugin by registered name with its parameters (validated in phase two)."""

    name: str
    parameters: dict[str, Any] = Field(default_factory=dict)


class OperatingPointSpec(StrictParameters):
    """One operating point; ``parameters`` are the plant's ``OperatingPointParameters``."""

    name: str
    parameters: dict[str, Any] = Field(default_factory=dict)


class SolverSpec(StrictParameters):
    """A solver backend by name (``auto`` picks the preferred installed one) and its options."""

    name: str = AUTO_BACKEND
    options: dict[str, Any] = Field(default_factory=dict)


class SpecificationSpec(StrictParameters):
    """The closed-loop pole region (see :class:`tcscframe.types.Specification`)."""

    min_damping_ratio: float = Field(0.05, ge=0.0, lt=1.0)
    min_decay_rate: float | None = Field(None, ge=0.0, description="1/s")
    max_pole_magnitude: float | None = Field(None, gt=0.0, description="rad/s")


class ModeTargetSpec(StrictParameters):
    """Target modes of the engineer's specification (:class:`tcscframe.analysis.ModeTarget`):
    every condition given must hold."""

    band_hz: tuple[float, float] | None = Field(None, description="frequency band, Hz")
    kind: Literal["inter-area", "local"] | None = Field(
        None, description="from the participation factors of the machines' angle and speed "
        "states, per area")
    machines: list[str] = Field(default_factory=list, description="machines that take part "
                                "(labels such as G9: at least 10 % of the participation)")
    min_damping_ratio: float = Field(ge=0.0, lt=1.0)
    min_decay_rate: float | None = Field(None, ge=0.0, description="1/s")


class ModesSpec(StrictParameters):
    """The engineer's specification, checked by exact eigenvalues on every vertex and
    validation model (:func:`tcscframe.analysis.check_specification`)."""

    targets: list[ModeTargetSpec] = Field(min_length=1)
    others_max_loss: float = Field(0.005, ge=0.0, lt=1.0, description="every other "
                                   "electromechanical mode loses at most this much damping "
                                   "ratio against open loop (0.005 = 0.5 points)")
    others_floor: float | None = Field(None, ge=0.0, lt=1.0, description="a floor for the other "
                                       "modes that reach it in open loop")
    band_hz: tuple[float, float] = Field((0.1, 2.5), description="the band of the modes judged")

    def build(self):
        from .analysis.targets import EngineerSpecification, ModeSelector, ModeTarget

        return EngineerSpecification(
            tuple(ModeTarget(ModeSelector(t.band_hz, t.kind, tuple(t.machines)),
                             t.min_damping_ratio, t.min_decay_rate) for t in self.targets),
            self.others_max_loss, self.others_floor, tuple(self.band_hz))


class SynthesisSpec(PluginRef):
    specification: SpecificationSpec = Field(default_factory=SpecificationSpec)
    solver: SolverSpec = Field(default_factory=SolverSpec)


class TransferFactor(StrictParameters):
    """One factor num(s)/den(s) of a transfer function, coefficients in descending powers."""

    num: list[float] = Field(min_length=1)
    den: list[float] = Field(min_length=1)

    @staticmethod
    def _degree(coefficients) -> int:
        """Degree of a polynomial in descending powers (-1 for the zero polynomial)."""
        nonzero = [k for k, c in enumerate(coefficients) if c != 0.0]
        return len(coefficients) - 1 - nonzero[0] if nonzero else -1

    @property
    def relative_degree(self) -> int:
        return self._degree(self.den) - self._degree(self.num)

    @model_validator(mode="after")
    def _nonzero_denominator(self):
        if self._degree(self.den) < 0:
            raise ValueError("the denominator is zero")
        return self


class ControllerSpec(StrictParameters):
    """A given controller instead of a synthesised one: a ``.npz``/``.mat`` file holding
    ``A, B, C, D``, or a product of transfer-function factors times ``gain``."""

    file: str | None = None
    gain: float = 1.0
    factors: list[TransferFactor] = Field(default_factory=list)
    input_name: str | None = None
    output_name: str | None = None
    label: str = "given controller"

    @model_validator(mode="after")
    def _one_source(self):
        if (self.file is None) == (not self.factors):
            raise ValueError("give exactly one of 'file' or 'factors'")
        if self.factors and sum(f.relative_degree for f in self.factors) < 0:
            raise ValueError("the product of the factors is improper (more zeros than poles): "
                             "it has no state-space realisation")
        return self


class OrderSelectionSpec(StrictParameters):
    """Choose the smallest order in ``orders`` that meets ``criterion``."""

    orders: list[int] = Field(min_length=1)
    criterion: Literal["error-bound", "verification", "engineer-specification"] = Field(
        "verification", description="error-bound: the a priori bound within tolerance; "
        "verification: the validation section's region; engineer-specification: "
        "validation.modes by exact eigenvalues at every vertex and validation model")
    tolerance: float | None = Field(None, gt=0.0, description="for error-bound: bound on "
                                    "||K - Kr||_inf")


class ReductionSpec(PluginRef):
    order: int | None = Field(None, ge=1)
    selection: OrderSelectionSpec | None = None
    compare: list[str] = Field(default_factory=list, description="other reducers to tabulate")

    @model_validator(mode="after")
    def _order_or_selection(self):
        if (self.order is None) == (self.selection is None):
            raise ValueError("give exactly one of 'order' or 'selection'")
        return self


class ValidationSpec(StrictParameters):
    """A posteriori checks of every controller."""

    specification: SpecificationSpec | None = Field(
        None, description="the region to verify when there is no synthesis section (a given "
        "controller); with a synthesis, its specification is used")
    modes: ModesSpec | None = Field(
        None, description="the engineer's specification: target modes (band, kind, machines) "
        "at their damping, the others not worse than open loop by more than others_max_loss; "
        "checked by eigenvalues on every vertex and validation model")
    lmi: bool = True
    lmi_condition: Literal["quadratic", "vertex-dependent-if-needed"] = Field(
        "quadratic", description="the quadratic test (one Lyapunov matrix, the paper's (18)); "
        "or, when it fails, the less conservative vertex-dependent test (costly above about "
        "20 closed-loop states)")
    interior_samples: int = Field(200, ge=0, le=100_000, description="models drawn from the "
                                  "interior of the uncertainty set; each costs an eigenvalue "
                                  "decomposition per controller (the bound keeps a typo from "
                                  "running for days)")
    seed: int = Field(0, ge=0, description="of the interior samples (numpy needs it "
                      "non-negative)")
    solver: SolverSpec | None = None
    plant_parameters: dict[str, Any] = Field(
        default_factory=dict, description="overrides of the plant's parameters for the "
        "validation model (e.g. variant: full)")
    operating_points: list[OperatingPointSpec] = Field(default_factory=list)
    controllers: list[str] | None = Field(
        None, description="labels of the controllers to verify (full, reduced, "
        "reduced:NAME); default every one (a study of reducers verifies only 'reduced')")


class EventSpec(StrictParameters):
    time: float = Field(ge=0.0, description="s")
    changes: dict[str, Any] = Field(default_factory=dict)
    label: str = ""


class RingDownSpec(StrictParameters):
    """A window of the simulated responses whose modes in a band (matrix pencil,
    :func:`tcscframe.analysis.identification.matrix_pencil`) are compared with the linear
    prediction: the eigenvalues the signal observes of the simulated plant's linear model at
    ``operating_point`` (or on the trajectory), with each run's controller in the loop
    (:mod:`tcscframe.run.ringdown`)."""

    label: str = Field("", description="the disturbance in words")
    signal: str = Field(description="an output or state of the simulated plant")
    window_s: tuple[float, float] = Field(description="fitting window [start, end], s")
    band_hz: tuple[float, float] = Field(description="the modes compared, Hz")
    operating_point: str = Field(description="the condition the response rings down at: "
                                 "the name of an operating point (its linear model "
                                 "predicts), or 'trajectory' (the plant after the window's "
                                 "last event linearised on the simulated trajectory)")
    damping_tolerance: float = Field(0.005, gt=0.0, description="agreement of the damping "
                                     "ratios, a fraction (0.005: half a point)")
    min_relative_amplitude: float = Field(0.1, gt=0.0, le=1.0, description="a linear mode "
                                          "is compared when its predicted RMS in the signal "
                                          "over the window is at least this fraction of the "
                                          "largest in the band")
    pairing_distance: float = Field(0.1, gt=0.0, description="largest |s_identified - "
                                    "s_linear| / |s_linear| of a pair")
    singular_value_tolerance: float = Field(1e-5, gt=0.0, lt=1.0, description="order of "
                                            "the matrix pencil: singular values above this "
                                            "fraction of the largest (a simulated response "
                                            "is exact to about the integrator's rtol, 1e-6)")
    with_signals: list[str] = Field(default_factory=list, description="further outputs or "
                                    "states fitted jointly with signal (multi-channel "
                                    "matrix pencil: one set of modes, residues per signal; "
                                    "same units)")
    reference: list[str] = Field(default_factory=list, description="outputs or states whose "
                                 "mean is subtracted from every fitted signal and from the "
                                 "prediction (speeds relative to a group's mean carry no "
                                 "common drift)")
    trajectory_average_s: float | None = Field(None, ge=0.0, description="with "
                                               "'trajectory': states and inputs averaged "
                                               "over this long from the window's start, s "
                                               "(default one period of the band's lower "
                                               "frequency)")

    @model_validator(mode="after")
    def _ordered(self):
        if not 0.0 <= self.window_s[0] < self.window_s[1]:
            raise ValueError(f"window_s {list(self.window_s)}: needs 0 <= start < end")
        if not 0.0 <= self.band_hz[0] < self.band_hz[1]:
            raise ValueError(f"band_hz {list(self.band_hz)}: needs 0 <= low < high")
        # the default span is one period of the band's lower edge: none at 0 Hz
        if self.operating_point == "trajectory" and self.trajectory_average_s is None \
                and self.band_hz[0] == 0.0:
            raise ValueError(f"band_hz {list(self.band_hz)} starts at 0 Hz, which has no "
                             "period to average the trajectory over: set "
                             "trajectory_average_s (s) or a lower band edge above 0")
        return self


class SimulationSpec(PluginRef):
    duration: float = Field(gt=0.0, description="s")
    events: list[EventSpec] = Field(default_factory=list)
    operating_point: str | None = Field(None, description="name; default the first")
    plant_parameters: dict[str, Any] = Field(default_factory=dict)
    signals: list[str] = Field(default_factory=list, description="outputs/states to plot")
    ring_downs: list[RingDownSpec] = Field(
        default_factory=list, description="windows whose identified damping is compared with "
        "the linear model's (docs/simulation.md)")

    # a window ending after the duration: tcscframe.checks, at the window's line


class SitingSpec(StrictParameters):
    """Rank candidate actuators and signals for the target modes (``tcscframe sites``,
    :mod:`tcscframe.run.siting`); the table goes into result.json and the report."""

    inputs: list[str] | None = Field(None, description="candidate inputs; default: every one "
                                     "the plant offers (candidate_signals)")
    outputs: list[str] | None = Field(None, description="candidate outputs; default: the "
                                      "plant's candidates")
    pairing: Literal["local", "all"] = Field(
        "local", description="local: each input with its own device's output (G9.Vref with "
        "G9.omega); all: every input with every output")
    band_hz: tuple[float, float] | None = Field(None, description="target modes in this band, "
                                                "Hz (with kind: both must hold)")
    kind: Literal["inter-area", "local"] | None = Field(
        None, description="target modes of this kind (participation factors)")
    max_damping: float = Field(0.05, ge=0.0, lt=1.0, description="without band, kind or "
                               "validation.modes: the modes below this damping ratio at some "
                               "operating point")
    reach_fraction: float = Field(0.5, gt=0.0, le=1.0, description="a site reaches a mode at "
                                  "this fraction of the best site's joint measure")
    sites_per_mode: int = Field(1, ge=1, description="each target mode is covered by up to this "
                                "many proposed sites (greedy set multicover)")
    top: int = Field(5, ge=1, description="sites per mode in the report")


class OutputsSpec(StrictParameters):
    figures: bool = True
    report: bool = True
    controller_formats: list[Literal["npz", "mat"]] = Field(default_factory=lambda: ["npz",
                                                                                      "mat"])
    discrete_sample_rate_hz: float = Field(
        100.0, gt=0.0, description="Hz: sample rate of the discrete-time controller files "
        "(controller-<label>-discrete.npz, Tustin prewarped)")
    discrete_prewarp_hz: float | None = Field(
        None, gt=0.0, description="Hz: prewarping frequency of the discrete-time controller; "
        "default the least-damped open-loop mode within 0.1-3 Hz")

    @model_validator(mode="after")
    def _prewarp_below_nyquist(self):
        if (self.discrete_prewarp_hz is not None
                and self.discrete_prewarp_hz >= self.discrete_sample_rate_hz / 2):
            raise ValueError(f"discrete_prewarp_hz {self.discrete_prewarp_hz:g} must be below "
                             f"the Nyquist frequency {self.discrete_sample_rate_hz / 2:g} Hz "
                             "of discrete_sample_rate_hz")
        return self


class Experiment(StrictParameters):
    """An experiment file. Only ``name`` and ``uncertainty`` are mandatory; stages run when
    their section is present."""

    name: str
    description: str = ""
    plant: PluginRef | None = None
    operating_points: list[OperatingPointSpec] = Field(default_factory=list)
    lineariser: PluginRef | None = None
    uncertainty: PluginRef
    synthesis: SynthesisSpec | None = None
    controller: ControllerSpec | None = None
    reduction: ReductionSpec | None = None
    validation: ValidationSpec | None = None
    simulation: SimulationSpec | None = None
    maps: list[MapSpec] = Field(default_factory=list, description="robustness maps "
                                "(tcscframe.config.maps)")
    siting: SitingSpec | None = Field(None, description="rank candidate actuators and signals "
                                      "for the target modes (docs/siting.md)")
    outputs: OutputsSpec = Field(default_factory=OutputsSpec)
    limits: Limits = Field(default_factory=Limits, description="bounds on the work of a run "
                           "(tcscframe.limits)")

    @model_validator(mode="after")
    def _consistent(self):
        if (self.plant is None) != (self.lineariser is None):
            raise ValueError("'plant' and 'lineariser' go together")
        if self.plant is not None and not self.operating_points:
            raise ValueError("a plant needs at least one entry in 'operating_points'")
        if self.synthesis is not None and self.controller is not None:
            raise ValueError("give 'synthesis' or a fixed 'controller', not both")
        if self.reduction is not None and self.synthesis is None and self.controller is None:
            raise ValueError("'reduction' needs a controller ('synthesis' or 'controller')")
        if self.simulation is not None and self.plant is None:
            raise ValueError("'simulation' needs a 'plant'")
        if self.maps and self.plant is None:
            raise ValueError("'maps' needs a 'plant'")
        if self.siting is not None and self.plant is None:
            raise ValueError("'siting' needs a 'plant'")
        selection = self.reduction.selection if self.reduction is not None else None
        if (selection is not None and selection.criterion == "verification"
                and self.validation is None):
            raise ValueError("'reduction.selection.criterion: verification' verifies each "
                             "candidate order with the 'validation' section's settings: add "
                             "a 'validation' section, or use criterion 'error-bound'")
        if self.validation is not None and self.synthesis is None and self.controller is None:
            raise ValueError("'validation' verifies a controller: add a 'synthesis' or a "
                             "'controller' section (the report of a run without one has the "
                             "open-loop modes of every operating point)")
        if (selection is not None and selection.criterion == "engineer-specification"
                and (self.validation is None or self.validation.modes is None)):
            raise ValueError("'reduction.selection.criterion: engineer-specification' checks "
                             "each candidate order against 'validation.modes': add it")
        if (self.validation is not None and self.synthesis is None
                and self.validation.specification is None):
            raise ValueError("'validation' without 'synthesis' needs its own 'specification' "
                             "(the region to verify the given controller against)")
        return self  # unique operating-point names: tcscframe.checks, with their lines


# --------------------------------------------------------------------------------------------
class LoadedExperiment:
    """A validated experiment with where it came from."""

    def __init__(self, experiment: Experiment, path: Path, lines: dict[tuple, int]):
        self.experiment = experiment
        self.path = path
        self.lines = lines

    def resolve_path(self, relative: str) -> Path:
        """A path written in the YAML, relative to the YAML file's folder."""
        candidate = Path(relative)
        return candidate if candidate.is_absolute() else (self.path.parent / candidate)


def load_experiment(path: str | Path, registry: Registry | None = None,
                    limits: Mapping[str, str] | None = None) -> LoadedExperiment:
    """Load and fully validate an experiment file.

    Phase one checks the document's structure; phase two (:mod:`tcscframe.checks`) the
    plugins, their parameters and files, and the consistency of the sections. Phase two runs
    on the raw document even when phase one failed, so one ``validate`` reports both kinds.

    Raises
    ------
    ConfigurationError
        With one ``(file, line, path, message)`` per problem found, in line order.
    """
    path = Path(path)
    data, lines = load_yaml(path)
    return validate_experiment(data, lines, path, registry, limits)


def validate_experiment(data, lines: dict[tuple, int], path: str | Path,
                        registry: Registry | None = None,
                        limits: Mapping[str, str] | None = None) -> LoadedExperiment:
    """Validate an experiment document already loaded (``lines`` as from
    :func:`tcscframe.yamlio.load_yaml`); ``path`` names it in errors and anchors its relative
    paths. Studies use this for their combinations."""
    path = Path(path)
    file = str(path)
    if not isinstance(data, dict):
        raise ConfigurationError([(file, 1, "", "an experiment must be a YAML mapping")])
    data, lines = expand_grids(data, lines, file)  # operating-point grids, tcscframe.config.grids
    issues = []
    experiment = None
    try:
        experiment = Experiment.model_validate(data)
    except ValidationError as exc:
        issues.extend(pydantic_issues(exc, file, lines))
    registry = registry or get_registry()
    issues.extend(check_experiment(data, registry, file, lines, path.parent))
    issues.extend(_map_issues(experiment, registry, file, lines))
    if experiment is not None:
        issues.extend(_limit_issues(experiment, limits, file, lines))
    if issues:
        unique = list(dict.fromkeys(issues))
        unique.sort(key=lambda issue: issue[1] if issue[1] is not None else 0)
        raise ConfigurationError(unique)
    return LoadedExperiment(experiment, path, lines)


def _limit_issues(experiment: Experiment, overrides, file, lines):
    """Sizes known from the file beyond the limits, at the line of the field that sets them."""
    from .limits import experiment_issues, raised

    return [(file, line_of(lines, where), ".".join(where), message) for where, message in
            experiment_issues(experiment, raised(experiment.limits, overrides))]


def _map_issues(experiment: Experiment, registry: Registry, file, lines):
    """Robustness-map points (``maps:``) validated with the plant's operating-point model."""
    if experiment is None or experiment.plant is None:
        return []
    try:
        plant_cls = registry.get("plant", experiment.plant.name)
    except PluginError:
        return []  # reported by tcscframe.checks
    return map_point_issues(experiment, plant_cls.OperatingPointParameters, file, lines)
