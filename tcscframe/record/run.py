"""The record of one run (and the software that produced it), and its JSON Schema."""

from __future__ import annotations

from typing import Any, ClassVar, Literal, Optional

from pydantic import ConfigDict

from ..display import html_table, percent
from .base import RESULT_SCHEMA_VERSION, Number, RecordModel, _FlattenedExtras, absent, field
from .deployment import Deployment
from .design import Design, GivenDesign, OrderSelection, Reduction
from .maps import RobustnessMap
from .plant import DesignModel, OperatingPointRecord, UncertaintyRecord
from .simulation import Simulation
from .siting import Siting
from .verification import Verification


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

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False,
                              title="tcscframe result")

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
    order_selection: Optional[OrderSelection] = absent("the orders tried when the reduction "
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

