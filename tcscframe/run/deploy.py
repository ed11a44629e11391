"""The deployable forms of every controller a run writes: its deployability checks, its
lead-lag blocks (exact or fitted; PST ``pss_con``, PSS/E IEEEST and IEEE 421.5 PSS2A/PSS2B
parameters) and its
discrete-time version, summarised for ``result.json`` and written beside the state-space
files as ``controller-<label>-leadlag.json``, ``controller-<label>-pss_con.txt`` and
``controller-<label>-discrete.npz`` (``docs/api.md``, "Output folder")."""

from __future__ import annotations

import re
from functools import partial

import numpy as np

from ..analysis.deployability import check_deployability
from ..lti.channels import siso_channels
from ..lti.discrete import discretise
from ..lti.leadlag import NotLeadLag, fit_pst_structure, leadlag_chain
from ..lti.pss_formats import ieeest_parameters, pss2_parameters, pss_con_row, pst_parameters

#: Suffixes of the deployment files of one controller (after ``controller-<label>``).
SUFFIXES = ("-leadlag.json", "-pss_con.txt", "-discrete.npz")

#: Largest relative error (over 0.1-3 Hz) of a fitted PST / IEEEST block that is offered as
#: the controller: beyond it the parameters stay in the JSON file for inspection, the
#: ``pss_con`` row is commented out and the report says "refused".
MAX_FIT_ERROR = 0.1

#: Prewarping frequency (Hz) when the run has no oscillatory open-loop mode in the band.
DEFAULT_PREWARP_HZ = 1.0


def deployment_files(stem: str) -> tuple[str, ...]:
    return tuple(stem + suffix for suffix in SUFFIXES)


def prewarp_frequency(models, band_hz=(0.1, 3.0)) -> float:
    """The mode of interest of a run: the least-damped open-loop oscillatory mode within the
    electromechanical band of its first model, Hz (:data:`DEFAULT_PREWARP_HZ` without one)."""
    if not models:
        return DEFAULT_PREWARP_HZ
    poles = np.linalg.eigvals(models[0].A)
    f = np.abs(poles.imag) / (2 * np.pi)
    inside = (poles.imag > 0) & (f >= band_hz[0]) & (f <= band_hz[1])
    if not inside.any():
        return DEFAULT_PREWARP_HZ
    zeta = -poles.real / np.abs(poles)
    return float(f[inside][np.argmin(zeta[inside])])


def _format(name: str, chain, to_parameters) -> dict:
    try:
        return {"exact": chain.exact, "parameters": to_parameters(chain),
                "max_relative_error": chain.max_relative_error}
    except NotLeadLag as error:
        return {"exact": None, "parameters": None, "reason": f"{name}: {error}"}


def _pss2b(chain):
    return pss2_parameters(chain, "PSS2B")


#: The parameter sets of :func:`leadlag_export`, by record key.
FORMATS = {"pst": pst_parameters, "ieeest": ieeest_parameters, "pss2a": pss2_parameters,
           "pss2b": _pss2b}


def leadlag_export(controller) -> dict:
    """The lead-lag forms of ``controller``: the exact chain (or why there is none) and the PST,
    IEEEST and PSS2A/PSS2B parameter sets, exact when the chain fits them, else fitted over 0.1-3 Hz (with
    the fit error), or refused with the reason."""
    out = {"input": list(controller.input_names), "output": list(controller.output_names)}
    channels = siso_channels(controller)
    if channels is not None:
        # a decentralised controller: each device is installed from its own channel
        out["devices"] = [leadlag_export(channel) for channel in channels]
    try:
        exact = leadlag_chain(controller)
        out["chain"] = exact.as_dict()
    except NotLeadLag as error:
        out["chain"], out["refused"] = None, str(error)
        for key in FORMATS:
            out[key] = {"exact": None, "parameters": None, "reason": str(error)}
        return out
    fitted = None
    for key, to_parameters in FORMATS.items():
        entry = _format(key, exact, to_parameters)
        if entry["parameters"] is None:
            try:
                fitted = fitted or fit_pst_structure(controller)
            except (ValueError, ArithmeticError, np.linalg.LinAlgError) as error:
                # a degenerate controller (e.g. no gain in the band): no fit, said so; the
                # state-space and discrete files still hold it
                out[key] = {"exact": None, "parameters": None,
                            "reason": f"{entry['reason']}; no fit over 0.1-3 Hz either "
                                      f"({type(error).__name__}: {error})"}
                continue
            entry = {**_format(key, fitted, to_parameters), "reason_not_exact": entry["reason"],
                     "fitted_chain": fitted.as_dict(),
                     "accepted": bool(fitted.max_relative_error <= MAX_FIT_ERROR)}
        out[key] = entry
    return out


def _signal_type(name: str) -> tuple[int, str]:
    """PST's input code from a signal name (1 speed, 2 electrical power), with a note when the
    name says neither."""
    if re.search(r"spe?e?d|omega|\bw\b|freq", name, re.IGNORECASE):
        return 1, ""
    if re.search(r"pe\b|pelec|power|\bp\b", name, re.IGNORECASE):
        return 2, ""
    return 1, (f"% input '{name}' is neither a machine speed nor an electrical power, the two "
               "signals PST's pss reads: type 1 written; the block is still the controller's")


def _machine_number(outputs: list[str]) -> int:
    """PST's machine number from the controller's output signal when it names one
    (``G<n>.Vref``, the grid library's and PST plugin's naming), else 0 (for the user to set)."""
    match = re.fullmatch(r"G(\d+)\.\w+", outputs[0]) if len(outputs) == 1 else None
    return int(match.group(1)) if match else 0


def pss_con_text(export: dict, label: str) -> str:
    """The ``pss_con`` file of one controller: comments, then the row (or why there is none);
    for a decentralised controller one row per device (its channel)."""
    devices = export.get("devices")
    if devices:
        head = [f"% controller {label}: decentralised, {len(devices)} devices (independent "
                "channels); one PST pss_con row per device below"]
        return "\n".join(head + [pss_con_text(device, f"{label}, device {k + 1}")
                                 for k, device in enumerate(devices)])
    pst = export["pst"]
    lines = [f"% controller {label}: PST pss_con row (Power System Toolbox pss.m), columns",
             "% type machine K T_w T1 T2 T3 T4 max min; block K sT_w/(1+sT_w) (1+sT1)/(1+sT2) "
             "(1+sT3)/(1+sT4)",
             f"% input {', '.join(export['input'])} -> output {', '.join(export['output'])} "
             "(positive feedback, deviations; units as the controller file)"]
    if pst["parameters"] is None:
        return "\n".join(lines + [f"% no row: {pst['reason']}", ""])
    signal_type, note = _signal_type(export["input"][0])
    if note:
        lines.append(note)
    if pst["exact"]:
        lines.append(f"% exact: reproduces the controller to {pst['max_relative_error']:.2g} "
                     "(relative, 0.1-3 Hz)")
    else:
        lines.append(f"% FITTED over 0.1-3 Hz: max relative error "
                     f"{pst['max_relative_error']:.3g} ({pst['reason_not_exact']})")
    machine = _machine_number(export["output"])
    lines.append(f"% machine {machine} (from the output signal's name; 0: not named) and limits "
                 "Inf/-Inf: check the unit's machine number and set the output limits before use")
    row = pss_con_row(pst["parameters"], signal_type, machine)
    if pst.get("accepted", True):
        lines.append(row)
    else:
        lines.append(f"% no row: the best PST block is {pst['max_relative_error']:.1%} off (more "
                     f"than {MAX_FIT_ERROR:.0%}): this controller is not a PST pss; use the "
                     "state-space or discrete file. The fit, for inspection only:")
        lines.append("% " + row)
    return "\n".join(lines + [""])


def deployment_record(controller, sample_rate_hz: float, prewarp_hz: float) -> dict:
    """What ``result.json`` says of one controller's deployable forms."""
    return {"checks": check_deployability(controller).as_dict(),
            "leadlag": leadlag_export(controller),
            "discrete": discretise(controller, sample_rate_hz, prewarp_hz).summary()}


def deployment_tasks(outputs, state) -> dict:
    """``{label: task}``: one zero-argument task per controller of the run ``state``, returning
    its :func:`deployment_record` (the sample rate and prewarping of the experiment's
    ``outputs``; the prewarping frequency by default from the run's open-loop models). The
    lead-lag fits take most of a second per controller: independent tasks, run beside the
    verification."""
    controllers = state.controllers()
    if not controllers:
        return {}
    models = (state.linearisation.models if state.linearisation is not None
              else tuple(state.uncertainty.vertices) if state.uncertainty is not None else ())
    prewarp = outputs.discrete_prewarp_hz or prewarp_frequency(models)
    return {role.label: partial(deployment_record, controller, outputs.discrete_sample_rate_hz,
                                prewarp) for role, controller in controllers.items()}


def write_deployment(controller, entry, label: str, stem, folder) -> None:
    """Write the three deployment files of one controller from its record ``entry`` (a
    :class:`tcscframe.record.Deployment`)."""
    from ..results import write_json

    leadlag, pst_text, discrete_name = (folder / name for name in deployment_files(stem))
    export = entry.leadlag.model_dump(mode="json")
    write_json(leadlag, export)
    pst_text.write_text(pss_con_text(export, label), encoding="utf-8")
    sampled = discretise(controller, entry.discrete.sample_rate_hz, entry.discrete.prewarp_hz)
    np.savez(discrete_name, A=sampled.A, B=sampled.B, C=sampled.C, D=sampled.D,
             dt=sampled.dt, prewarp_hz=sampled.prewarp_hz, method=np.array(sampled.method),
             max_relative_error=sampled.max_relative_error,
             band_hz=np.array(sampled.band_hz),
             input_names=np.array(controller.input_names, dtype=str),
             output_names=np.array(controller.output_names, dtype=str))


__all__ = ["DEFAULT_PREWARP_HZ", "FORMATS", "MAX_FIT_ERROR", "SUFFIXES", "deployment_files",
           "deployment_record", "deployment_tasks", "leadlag_export", "prewarp_frequency",
           "pss_con_text", "write_deployment"]
