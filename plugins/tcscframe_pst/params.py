"""Parameter models of the ``pst-case`` plant (pydantic, unknown keys refused).

YAML example (the 68-bus small-signal variant of ``docs/pst-cases.md``)::

    plant:
      name: pst-case
      parameters:
        file: data16m                     # a shipped case, or a path to a .m file
        overrides:
          exc_con: [[1, 1, 0, 30, 0.02, 0, 0, 10, -10, 1, 0.785, 3.9267, 0.07, 5.2356, 0.91,
                     0.03, 1.0], ...]     # rows, [] for none, or another table's name
          pss_con: []
          load_model: {p: {power: 0, current: 0}, q: {power: 0, current: 0}}
        inputs: [G9.Vref]
        outputs: [G9.omega, line1-2.P]

    operating_points:
      - name: all-lines
      - name: line-8-9-out
        parameters: {lines_out: ["8-9"]}
      - name: load+10%
        parameters: {load_scale: 1.1, generation_scale: 1.1}
"""

from __future__ import annotations

from typing import Literal, Optional, Union

from pydantic import Field, NonNegativeFloat, PositiveFloat, model_validator

from tcscframe.interfaces import StrictParameters

Rows = list[list[float]]


class LoadShares(StrictParameters):
    """Shares of constant power and constant current of a load component; the rest is
    constant impedance (PST's ``load_con`` columns 2-5)."""

    power: NonNegativeFloat = 0.0
    current: NonNegativeFloat = 0.0

    @model_validator(mode="after")
    def _at_most_one(self):
        if self.power + self.current > 1 + 1e-12:
            raise ValueError("power + current shares must not exceed 1")
        return self


class LoadModel(StrictParameters):
    """One load model for every load bus, replacing ``load_con``."""

    p: LoadShares = LoadShares()
    q: LoadShares = LoadShares()


class Overrides(StrictParameters):
    """Changes to the file's tables (each a list of rows, ``[]`` for an empty table, or the
    name of another table of the same file)."""

    exc_con: Optional[Union[str, Rows]] = None
    pss_con: Optional[Union[str, Rows]] = None
    load_con: Optional[Union[str, Rows]] = None
    tcsc_con: Optional[Union[str, Rows]] = None
    svc_con: Optional[Union[str, Rows]] = None
    tg_con: Optional[Union[str, Rows]] = Field(
        None, description="turbine-governors (rows of PST's tg.m: 1, machine, w_f, 1/R, "
                          "T_max, T_s, T_c, T_3, T_4, T_5; or tg_hydro.m: 2, machine, w_f, "
                          "R_p, R_t, T_max, rate max, rate min, T_s, K_s, T_g, T_r, T_w)")
    load_model: Optional[LoadModel] = Field(
        None, description="one ZIP split for every load bus (replaces load_con)")
    lines_out: list[str] = Field(default_factory=list, description="lines out of service in "
                                 "every operating point, 'FROM-TO' or 'FROM-TO/CIRCUIT'")
    load_scale: PositiveFloat = Field(1.0, description="multiplies every load's P and Q")
    ignore_tables: list[str] = Field(
        default_factory=list, description="tables to drop: unsupported models (ind_con...) "
                                          "or the file's turbine-governors (tg_con)")


class PstParameters(StrictParameters):
    """Parameters of :class:`~tcscframe_pst.plant.PstCasePlant` (see ``docs/pst-cases.md``)."""

    file: str = Field("data16m", description="shipped case name or path to a PST .m file")
    overrides: Overrides = Overrides()
    inputs: Optional[list[str]] = Field(
        None, description="input names (G<n>.Vref, G<n>.Pm, TCSC<n>.B, SVC<n>.Vref, line<f>-<t>.B); "
                          "default: every "
                          "exciter's Vref, else every machine's Pm")
    outputs: Optional[list[str]] = Field(
        None, description="output names (G<n>.omega, G<n>.Pe, bus<n>.V, bus<n>.angle, "
                          "line<f>-<t>.P, line<f>-<t>.Q, TCSC<n>.B, SVC<n>.B); default: every speed")
    tcsc_candidate_lines: Union[Literal["all"], list[str]] = Field(
        default_factory=list,
        description="lines the siting stage ranks as TCSC sites (each line's series "
                    "susceptance line<f>-<t>.B with its own power line<f>-<t>.P): labels "
                    "('41-40', '9-30/2') or 'all' (every line that is not a transformer or a "
                    "generator's step-up branch); default none")
    reference_machine: Union[int, Literal["swing", "none"]] = Field(
        "swing", description="machine whose rotor angle is the reference (its angle state is "
                             "dropped): a machine number, 'swing' (the first machine at the "
                             "swing bus) or 'none' (all absolute angles, as PST's svm_mgen)")
    areas: Optional[dict[str, list[int]]] = Field(
        None, description="area name -> machine numbers, for the classification of modes "
                          "(inter-area or local); default: one area 'system'")
    q_limits: bool = Field(False, description="enforce generator Q limits (bus columns 11, "
                                              "12) in the load flow")
    frequency_hz: PositiveFloat = 60.0
    power_flow_tolerance: PositiveFloat = 1e-10
    power_flow_max_iterations: int = Field(30, ge=1)

    @model_validator(mode="after")
    def _check_file(self):
        # The case is read here, so that a wrong file, table or override in an experiment is
        # reported with the YAML line by the schema, before any stage runs.
        from .case import load_case

        case = load_case(self.file, self.overrides)
        if self.tcsc_candidate_lines != "all":
            unknown = [label for label in self.tcsc_candidate_lines
                       if label not in case.line_labels]
            if unknown:
                raise ValueError(f"tcsc_candidate_lines: {', '.join(unknown)}: no such line "
                                 f"in {self.file} (lines are 'FROM-TO' or 'FROM-TO/CIRCUIT' "
                                 "as in its line table)")
        return self


class OperatingPointParameters(StrictParameters):
    """An operating point of a PST case, relative to the file (after the plant's overrides).

    ``load_scale`` multiplies every load (P and Q); ``loads`` multiplies single buses' loads
    (``{"20": {"p": 1.1, "q": 1.1}}``); ``generation_scale`` multiplies the scheduled P of
    every PV generator (the swing bus takes the rest); ``lines_out`` takes lines out of service
    (``"8-9"``, ``"9-30/2"``). :class:`EventChanges` is the shape of a simulation event's
    ``changes``.
    """

    load_scale: PositiveFloat = 1.0
    loads: dict[str, dict[Literal["p", "q"], NonNegativeFloat]] = Field(default_factory=dict)
    generation_scale: PositiveFloat = 1.0
    lines_out: list[str] = Field(default_factory=list)


class EventChanges(OperatingPointParameters):
    """The ``changes`` of a simulation event (what ``PstCasePlant.perturbed`` takes): load
    scalings and lines out as in an operating point; the generation cannot be rescaled by an
    event (the mechanical powers are the machines' setpoints: use ``G<n>.Pm`` inputs)."""

    @model_validator(mode="after")
    def _generation_fixed(self):
        if self.generation_scale != 1.0:
            raise ValueError("a disturbance cannot rescale the generation (mechanical powers "
                             "are the machines' setpoints); use G<n>.Pm inputs instead")
        return self
