"""The nonlinear time simulations."""

from __future__ import annotations

from typing import Optional

from .base import Number, PluginObject, RecordModel, absent, field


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


class RingDownMode(RecordModel):
    """An oscillatory mode: eigenvalue ``sigma + j omega`` (1/s), its frequency and damping."""

    eigenvalue: tuple[float, float] = field("[sigma, omega], 1/s")
    frequency_hz: float = field("omega / 2 pi, Hz")
    damping_ratio: float = field("-sigma / |s|, a fraction")
    amplitude: Number = absent("peak amplitude at the window's start, signal units "
                               "(identified modes)")
    fit_residual: Number = absent("relative residual of the whole fit (identified modes)")


class RingDownPair(RecordModel):
    """One oscillatory eigenvalue of the linear prediction in a window's band, whether the
    signal observes it and, when it does, the identified mode paired with it."""

    linear: RingDownMode = field("the linear model's eigenvalue")
    predicted_amplitude: float = field("its amplitude in the signal's free linear response "
                                       "from the simulated state at the window's start, "
                                       "signal units")
    predicted_rms: float = field("its RMS over the window in that response, signal units")
    observed: bool = field("predicted_rms at least min_relative_amplitude of the largest in "
                           "the band: compared")
    identified: Optional[RingDownMode] = absent("the identified mode paired with it")
    distance: Number = absent("|s_identified - s_linear| / |s_linear|")
    damping_difference: Number = absent("identified minus linear damping ratio, a fraction")
    agrees: bool = field("paired and |damping_difference| within damping_tolerance (true "
                         "for a mode not observed)")


class RingDownComparison(RecordModel):
    """Every mode of a window of one simulated response (matrix pencil) against the
    eigenvalues in the band of the linear prediction that the signal observes, with the run's
    controller in the loop (``simulation.ring_downs``, :mod:`tcscframe.run.ringdown`)."""

    label: str = field("the disturbance in words")
    signal: str = field("the signal identified")
    with_signals: Optional[list[str]] = absent("further signals fitted jointly with it")
    reference: Optional[list[str]] = absent("signals whose mean is subtracted from every "
                                            "fitted signal")
    window_s: tuple[float, float] = field("fitting window, s")
    band_hz: tuple[float, float] = field("the modes compared, Hz")
    operating_point: str = field("the linear model's operating point, or 'trajectory'")
    damping_tolerance: float = field("agreement asked for, a fraction")
    fit_residual: Number = absent("relative residual of the window's matrix-pencil fit")
    modes: list[RingDownPair] = field("the linear modes in the band, by frequency", [])
    agrees: bool = field("every observed mode paired and within damping_tolerance")
    error: Optional[str] = absent("why there is no comparison, or an observed mode with no "
                                  "identified mode near it")


class SimulationRun(RecordModel):
    """One nonlinear time response."""

    diagnostics: PluginObject = field("the simulator's diagnostics (status, message, steps)")
    outputs: dict[str, OutputResponse] = field("per output")
    inputs: dict[str, InputEffort] = field("per plant input", {})
    dominant_mode_signal: Optional[str] = absent("the output the dominant mode was "
                                                 "identified from")
    dominant_mode: Optional[DominantMode] = absent("the dominant oscillation")
    ring_downs: list[RingDownComparison] = field("identified against linear damping, per "
                                                 "window of simulation.ring_downs", [])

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
