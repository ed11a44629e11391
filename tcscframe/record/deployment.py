"""The deployable forms of each controller: checks, lead-lag forms, discrete time."""

from __future__ import annotations

from typing import Optional

from .base import Number, RecordModel, absent, field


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
    pss2a: Optional[LeadLagForm] = absent("IEEE 421.5 PSS2A parameters")
    pss2b: Optional[LeadLagForm] = absent("IEEE 421.5 PSS2B parameters")
    devices: Optional[list["LeadLag"]] = absent("a decentralised controller's devices: the "
                                                "lead-lag forms of each independent SISO "
                                                "channel, in input order")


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
