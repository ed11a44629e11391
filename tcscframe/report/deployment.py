"""The report's section on the deployable forms of every controller the run writes: the
deployability checks, the lead-lag export (exact or fitted, with its error) and the
discrete-time version (:mod:`tcscframe.run.deploy`)."""

from __future__ import annotations

from .document import fmt


def _form(entry: dict) -> str:
    """One lead-lag parameter set in words: exact, fitted with its error, or why none."""
    if entry.get("parameters") is None:
        return f"none: {entry.get('reason', '')}"
    if entry.get("exact"):
        return f"exact (error {fmt(entry['max_relative_error'], 2)})"
    if not entry.get("accepted", True):
        return (f"**refused**: the best fit is {fmt(100 * entry['max_relative_error'], 3)} % "
                f"off ({entry.get('reason_not_exact', '')})")
    return (f"**fitted**, error {fmt(100 * entry['max_relative_error'], 3)} % "
            f"({entry.get('reason_not_exact', '')})")


def deployment_section(report, result: dict) -> None:
    deployment = result.get("deployment")
    if not deployment:
        return
    report.heading("Deployable controllers")
    first = next(iter(deployment.values()))
    band = first["checks"]["band_hz"]
    report.paragraph(
        f"Checks of each controller as a device to install: washout (zero DC gain), stability "
        f"of the controller itself, peak gain over {band[0]:g}-{band[1]:g} Hz. Files per "
        "controller: `controller-<label>-leadlag.json` (the exact chain of washouts, lead-lag "
        "stages and second-order sections, and the PST, IEEEST and PSS2A/PSS2B parameter "
        "sets), "
        "`controller-<label>-pss_con.txt` (a PST `pss_con` row), "
        "`controller-<label>-discrete.npz` (Tustin, prewarped). Errors are relative to the "
        f"controller's peak gain: lead-lag over {band[0]:g}-{band[1]:g} Hz, discrete up to "
        "0.2 x Nyquist.")
    rows = []
    for label, entry in deployment.items():
        checks, discrete = entry["checks"], entry["discrete"]
        rows.append([label, checks["order"], fmt(checks["has_washout"]), fmt(checks["dc_gain"]),
                     fmt(checks["stable"]), fmt(checks["max_pole_real_part"]),
                     f"{fmt(checks['peak_gain_in_band'])} at "
                     f"{fmt(checks['peak_gain_frequency_hz'], 3)} Hz",
                     f"{fmt(discrete['sample_rate_hz'])} Hz, prewarped at "
                     f"{fmt(discrete['prewarp_hz'], 3)} Hz: error "
                     f"{fmt(100 * discrete['max_relative_error'], 3)} %"])
    report.table(["controller", "order", "washout", "DC gain", "stable",
                  "max pole real part (1/s)", "peak gain in band", "discrete"], rows)
    rows = []
    for label, entry in deployment.items():
        leadlag = entry["leadlag"]
        chain = leadlag.get("chain")
        exact = (f"{len(chain['washouts_s'])} washouts, {len(chain['stages_s'])} stages, "
                 f"{len(chain['sections'])} second-order sections" if chain
                 else f"none: {leadlag.get('refused', '')}")
        rows.append([label, exact, _form(leadlag["pst"]), _form(leadlag["ieeest"]),
                     *(_form(leadlag[key]) if key in leadlag else "-"
                       for key in ("pss2a", "pss2b"))])
    report.table(["controller", "exact lead-lag chain", "PST pss_con", "PSS/E IEEEST",
                  "IEEE PSS2A", "IEEE PSS2B"], rows)
