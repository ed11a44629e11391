"""The parameters of the psse-case plant (:mod:`.psse`): the case and its dynamics, the load
model, the FACTS devices and the signals; an operating point's and an event's changes.

Units: pu (loads and generation relative to the RAW file's), s.
"""

from __future__ import annotations

from pydantic import Field, NonNegativeFloat, PositiveFloat, field_validator, model_validator

from tcscframe.interfaces import StrictParameters

from .facts import TcscData, check_names
from .plant import MachineData


class ZipShares(StrictParameters):
    """Shares of a load's P (or Q) held as constant impedance, current and power."""

    impedance: NonNegativeFloat = 1.0
    current: NonNegativeFloat = 0.0
    power: NonNegativeFloat = 0.0

    @model_validator(mode="after")
    def _sums_to_one(self):
        if abs(self.impedance + self.current + self.power - 1.0) > 1e-9:
            raise ValueError("ZIP shares must sum to 1")
        return self


class LoadModel(StrictParameters):
    p: ZipShares = ZipShares()
    q: ZipShares = ZipShares()


class PsseParameters(StrictParameters):
    """``raw``: a shipped RAW file (``case14.raw``, ``kundur-two-area.raw``) or a path; ``dyr``:
    an optional DYR file (shipped name or path); ``ignore_models``: DYR models to drop;
    ``default_machine`` / ``machines``: classical data of generators without a machine
    record; ``inputs``: set points (``G<n>.Pm``, ``G<n>.Efd``, ``G<n>.Vref``...); ``outputs``:
    signals."""

    raw: str = "case14.raw"
    dyr: str | None = None
    ignore_models: list[str] = Field(default_factory=list)
    default_machine: MachineData = MachineData()
    machines: dict[str, MachineData] = Field(default_factory=dict)
    reference_generator: str | None = Field(None, description="default: the swing bus's")
    base_frequency_hz: PositiveFloat = 60.0
    q_limits: bool = False
    load_model: LoadModel = LoadModel()
    facts: dict[str, TcscData] = Field(
        default_factory=dict, description="TCSCs in series with lines (TCSC<k>: {branch, "
        "reactance, time_constant, limits}); SVCs come from CSVGN1 records of the DYR file")
    inputs: list[str] = Field(default_factory=lambda: ["G1.Pm"])
    outputs: list[str] = Field(default_factory=lambda: ["G1.omega"])

    @field_validator("facts")
    @classmethod
    def _facts_names(cls, devices):
        return check_names(devices)


class PsseOperatingPoint(StrictParameters):
    """``load_scale`` multiplies every load (P and Q); ``loads`` single buses' loads
    (``{"7": {"p": 1.1, "q": 1.1}}``, RAW bus numbers); ``generation_scale`` the scheduled P of
    every generator but the swing bus's; ``lines_out`` takes branches out of service (``"7-8"``:
    every circuit between buses 7 and 8; ``"7-8/2"``: the second one listed)."""

    load_scale: PositiveFloat = 1.0
    loads: dict[str, dict[str, NonNegativeFloat]] = Field(default_factory=dict)
    generation_scale: PositiveFloat = 1.0
    lines_out: list[str] = Field(default_factory=list)


class EventChanges(PsseOperatingPoint):
    """The ``changes`` of a simulation event: load scalings and lines out relative to the
    bound operating point; the generation cannot be rescaled by an event (the mechanical
    powers are set points: use ``G<n>.Pm`` inputs)."""

    @model_validator(mode="after")
    def _generation_fixed(self):
        if self.generation_scale != 1.0:
            raise ValueError("a disturbance cannot rescale the generation; use G<n>.Pm inputs")
        return self


__all__ = ["EventChanges", "LoadModel", "PsseOperatingPoint", "PsseParameters", "ZipShares"]
