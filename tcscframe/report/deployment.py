"""The report's section on the deployable forms of every controller the run writes: the
deployability checks, the lead-lag export (exact or fitted, with its error) and the
discrete-time version (:mod:`tcscframe.run.deploy`)."""

from __future__ import annotations

from ..record import RunRecord
from .document import fmt


def _form(entry) -> str:
    """One lead-lag parameter set (:class:`~tcscframe.record.LeadLagForm`) in words: exact,
    fitted with its error, or why none."""
    if entry.parameters is None:
        return f"none: {entry.reason or ''}"
    if entry.exact:
        return f"exact (error {fmt(entry.max_relative_error, 2)})"
    error = "-" if entry.max_relative_error is None else fmt(100 * entry.max_relative_error, 3)
    if entry.accepted is False:
        return f"**refused**: the best fit is {error} % off ({entry.reason_not_exact or ''})"
    return f"**fitted**, error {error} % ({entry.reason_not_exact or ''})"


def deployment_section(report, result: RunRecord) -> None:
    deployment = result.deployment
    if not deployment:
        return
    report.heading("Deployable controllers")
    band = next(iter(deployment.values())).checks.band_hz
    report.paragraph(
        f"Checks of each controller as a device to install: washout (zero DC gain), stability "
        f"of the controller itself, peak gain over {band[0]:g}-{band[1]:g} Hz. Files per "
        "controller: `controller-<label>-leadlag.json` (the exact chain of washouts, lead-lag "
        "stages and second-order sections, and the PST and IEEEST parameter sets), "
        "`controller-<label>-pss_con.txt` (a PST `pss_con` row), "
        "`controller-<label>-discrete.npz` (Tustin, prewarped). Errors are relative to the "
        f"controller's peak gain: lead-lag over {band[0]:g}-{band[1]:g} Hz, discrete up to "
        "0.2 x Nyquist.")
    rows = []
    for label, entry in deployment.items():
        checks, discrete = entry.checks, entry.discrete
        rows.append([label, checks.order, fmt(checks.has_washout), fmt(checks.dc_gain),
                     fmt(checks.stable), fmt(checks.max_pole_real_part),
                     f"{fmt(checks.peak_gain_in_band)} at "
                     f"{fmt(checks.peak_gain_frequency_hz, 3)} Hz",
                     f"{fmt(discrete.sample_rate_hz)} Hz, prewarped at "
                     f"{fmt(discrete.prewarp_hz, 3)} Hz: error "
                     f"{fmt(100 * discrete.max_relative_error, 3)} %"])
    report.table(["controller", "order", "washout", "DC gain", "stable",
                  "max pole real part (1/s)", "peak gain in band", "discrete"], rows)
    # the IEEE 421.5 PSS2A/PSS2B sets, when the export gave them
    forms = [f for e in deployment.values() for f in [e.leadlag, *(e.leadlag.devices or [])]]
    ieee = [(key, name) for key, name in (("pss2a", "IEEE PSS2A"), ("pss2b", "IEEE PSS2B"))
            if any(getattr(f, key) is not None for f in forms)]
    rows = []
    for label, entry in deployment.items():
        # a decentralised controller: one row per device (its own channel)
        devices = entry.leadlag.devices or []
        named = [(f"{label}: {d.input[0]} -> {d.output[0]}", d) for d in devices]
        for name, leadlag in named or [(label, entry.leadlag)]:
            chain = leadlag.chain
            exact = (f"{len(chain.washouts_s)} washouts, {len(chain.stages_s)} stages, "
                     f"{len(chain.sections)} second-order sections" if chain
                     else f"none: {leadlag.refused or ''}")
            rows.append([name, exact, _form(leadlag.pst), _form(leadlag.ieeest),
                         *(_form(getattr(leadlag, key)) if getattr(leadlag, key) is not None
                           else "-" for key, _ in ieee)])
    report.table(["controller", "exact lead-lag chain", "PST pss_con", "PSS/E IEEEST",
                  *(name for _, name in ieee)], rows)
