"""Names and index tables of a PST-case plant's states, algebraic variables, inputs and
outputs, and the evaluation of the named outputs' building blocks."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from tcscframe.errors import ModelError

from .machines import FLUX_STATES

#: the lag (s) of the TCSC a ``line<f>-<t>.B`` input puts on its line: PST's ``tcsc`` with gain 1
#: and the time constant of the 68-bus TCSC cases (``cases/pst-68bus-coordinated-tcsc.yaml``),
#: so that a candidate TCSC is sited as the device it would be, an actuator state like an
#: exciter's regulator
CANDIDATE_TCSC_TIME_CONSTANT_S = 0.05

_OUTPUT = re.compile(r"^(?:G(\d+)\.(omega|Pe|Qe|delta)|bus(\d+)\.(V|angle)|"
                     r"line(\d+-\d+(?:/\d+)?)\.(P|Q)|TCSC(\d+)\.B|SVC(\d+)\.B)$")
_INPUT = re.compile(r"^(?:G(\d+)\.(Vref|Pm)|TCSC(\d+)\.B|SVC(\d+)\.Vref|"
                    r"line(\d+-\d+(?:/\d+)?)\.B)$")


@dataclass(frozen=True)
class Layout:
    """Where everything lives in ``x``, ``z`` and ``u``.

    x = machine states (per machine: delta unless reference, omega, its flux states), then
    the exciter/PSS states, then the turbine-governors' states, then one susceptance per
    TCSC, per SVC (and its lead-lag state), and per candidate TCSC of a ``line<f>-<t>.B``
    input.
    z = (id, iq) of every machine (machine base), then (Re V, Im V) of every bus.
    """

    state_names: tuple[str, ...]
    algebraic_names: tuple[str, ...]
    delta: np.ndarray      # (n_m,) index or -1 (reference machine)
    omega: np.ndarray      # (n_m,)
    flux: np.ndarray       # (n_m, 4) index or -1
    controls: np.ndarray   # (n_c,) indices of the control states
    governors: np.ndarray  # (n_g,) indices of the turbine-governor states
    tcsc: np.ndarray       # (n_t,)
    svc: np.ndarray        # (n_s,) index of each SVC's susceptance B_cv
    svc_lead: np.ndarray   # (n_s,) index of its lead-lag state B_con, or -1
    n_m: int
    n_b: int
    line_tcsc: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    # (n_l,) the susceptance state of each line<f>-<t>.B input's candidate TCSC

    def z_id(self):
        return np.arange(self.n_m)

    def z_iq(self):
        return self.n_m + np.arange(self.n_m)

    def z_re(self):
        return 2 * self.n_m + np.arange(self.n_b)

    def z_im(self):
        return 2 * self.n_m + self.n_b + np.arange(self.n_b)


def build_layout(case, machines, controls, governors, reference: int | None,
                 modulated_lines=()) -> Layout:
    labels = machine_labels(case)
    names, n_m = [], case.n_machines
    delta, omega = np.full(n_m, -1), np.zeros(n_m, int)
    flux = np.full((n_m, 4), -1)
    for k, label in enumerate(labels):
        if k != reference:
            delta[k] = len(names)
            names.append(f"{label}.delta")
        omega[k] = len(names)
        names.append(f"{label}.omega")
        for j, state in enumerate(FLUX_STATES):
            if machines.present[k, j]:
                flux[k, j] = len(names)
                names.append(f"{label}.{state}")
    start = len(names)
    names += list(controls.names)
    control_idx = np.arange(start, len(names))
    start = len(names)
    names += list(governors.names)
    governor_idx = np.arange(start, len(names))
    tcsc = np.arange(len(names), len(names) + len(case.tcsc["number"]))
    names += [f"TCSC{int(n)}.B" for n in case.tcsc["number"]]
    svc, svc_lead = [], []
    for n, tb in zip(case.svc["number"], case.svc["tb"]):
        svc.append(len(names))
        names.append(f"SVC{int(n)}.B")
        svc_lead.append(len(names) if tb > 0 else -1)
        if tb > 0:
            names.append(f"SVC{int(n)}.Bcon")
    line_tcsc = np.arange(len(names), len(names) + len(modulated_lines))
    names += [f"line{case.line_labels[k]}.B" for k in modulated_lines]
    buses = [int(b) for b in case.bus["number"]]
    algebraic = ([f"{g}.Id" for g in labels] + [f"{g}.Iq" for g in labels]
                 + [f"bus{b}.Vre" for b in buses] + [f"bus{b}.Vim" for b in buses])
    return Layout(tuple(names), tuple(algebraic), delta, omega, flux, control_idx,
                  governor_idx, tcsc,
                  np.array(svc, int), np.array(svc_lead, int), n_m,
                  case.n_buses, line_tcsc)


def machine_labels(case) -> list[str]:
    return [f"G{int(n)}" for n in case.machine["number"]]


@dataclass(frozen=True)
class Signal:
    """A named input or output: its kind and the index it refers to."""

    name: str
    kind: str
    index: int


def parse_outputs(case, names) -> tuple[Signal, ...]:
    machine_of = {int(n): k for k, n in enumerate(case.machine["number"])}
    bus_of = {int(n): k for k, n in enumerate(case.bus["number"])}
    line_of = {label: k for k, label in enumerate(case.line_labels)}
    tcsc_of = {int(n): k for k, n in enumerate(case.tcsc["number"])}
    svc_of = {int(n): k for k, n in enumerate(case.svc["number"])}
    out = []
    for name in names:
        match = _OUTPUT.match(name)
        if not match:
            raise ModelError(f"output {name!r} is not one of G<n>.omega, G<n>.Pe, G<n>.Qe, "
                             "G<n>.delta, bus<n>.V, bus<n>.angle, line<f>-<t>.P, "
                             "line<f>-<t>.Q, TCSC<n>.B, SVC<n>.B")
        g, gq, b, bq, line, lq, t, v = match.groups()
        try:
            if g:
                out.append(Signal(name, gq, machine_of[int(g)]))
            elif b:
                out.append(Signal(name, "V" if bq == "V" else "angle", bus_of[int(b)]))
            elif line:
                out.append(Signal(name, "line" + lq, line_of[line]))
            elif t:
                out.append(Signal(name, "tcsc", tcsc_of[int(t)]))
            else:
                out.append(Signal(name, "svc", svc_of[int(v)]))
        except KeyError:
            what = ("machine" if g else "bus" if b else "line" if line else "TCSC" if t
                    else "SVC")
            raise ModelError(f"output {name!r}: no such {what} in the case") from None
    return tuple(out)


def parse_inputs(case, names) -> tuple[Signal, ...]:
    machine_of = {int(n): k for k, n in enumerate(case.machine["number"])}
    exciter_of = {int(m): e for e, m in enumerate(case.exciter["machine"])}
    tcsc_of = {int(n): k for k, n in enumerate(case.tcsc["number"])}
    svc_of = {int(n): k for k, n in enumerate(case.svc["number"])}
    line_of = {label: k for k, label in enumerate(case.line_labels)}
    out = []
    for name in names:
        match = _INPUT.match(name)
        if not match:
            raise ModelError(f"input {name!r} is not one of G<n>.Vref, G<n>.Pm, TCSC<n>.B, "
                             "SVC<n>.Vref, line<f>-<t>.B")
        g, kind, t, v, line = match.groups()
        if line:
            if line not in line_of:
                raise ModelError(f"input {name!r}: no line {line} in the case")
            out.append(Signal(name, "line", line_of[line]))
            continue
        if v:
            if int(v) not in svc_of:
                raise ModelError(f"input {name!r}: no SVC {v}")
            out.append(Signal(name, "svc", svc_of[int(v)]))
            continue
        if g and kind == "Vref":
            if int(g) not in exciter_of:
                raise ModelError(f"input {name!r}: machine {g} has no exciter")
            out.append(Signal(name, "Vref", exciter_of[int(g)]))
        elif g:
            if int(g) not in machine_of:
                raise ModelError(f"input {name!r}: no machine {g}")
            out.append(Signal(name, "Pm", machine_of[int(g)]))
        else:
            if int(t) not in tcsc_of:
                raise ModelError(f"input {name!r}: no TCSC {t}")
            out.append(Signal(name, "tcsc", tcsc_of[int(t)]))
    return tuple(out)
