"""Analytic Jacobians of a PST-case plant's f, g, h: the machines' from the grid library's
machine set (its flux matrices, EMF rows, stator reactances and saturation slope,
:mod:`tcscframe_pst.machines`), the network's, TCSC's and SVC's derived by hand from
:mod:`tcscframe_pst.plant`, the exciters' and stabilisers' the library blocks' own
(:mod:`tcscframe_pst.controls`); checked against central differences in
``tests/plugins/test_pst_*``.

Written out because the project depends on numpy/scipy only (no automatic differentiation);
every block is filled with fancy indexing over all machines or buses at once. Rectangular
voltages ``V = e + j f``: for a complex-linear map ``I = Y V`` the real blocks are
``[[Re Y, -Im Y], [Im Y, Re Y]]`` with respect to ``(e, f)``.
"""

from __future__ import annotations

import numpy as np

from .controls import SIGNALS
from .layout import CANDIDATE_TCSC_TIME_CONSTANT_S


def _complex_linear(rows_re, rows_im, cols_re, cols_im, matrix, target, sign=1.0):
    """Add ``sign * matrix`` (complex, acting on V) to ``target`` in rectangular form."""
    target[np.ix_(rows_re, cols_re)] += sign * matrix.real
    target[np.ix_(rows_re, cols_im)] -= sign * matrix.imag
    target[np.ix_(rows_im, cols_re)] += sign * matrix.imag
    target[np.ix_(rows_im, cols_im)] += sign * matrix.real


def analytic_jacobians(plant, x, z, u) -> dict:
    """``{"fx", "fz", "fu", "gx", "gz", "gu", "hx", "hz", "hu"}`` of a bound plant."""
    lay, ms, c, sp = plant.layout, plant.machines, plant.controls, plant.setpoints
    q = plant.unpack(x, z, u)
    n, k, m, p = (len(lay.state_names), len(lay.algebraic_names), len(plant.input_names),
                  len(plant.output_names))
    J = {a + b: np.zeros((rows, cols)) for a, rows in (("f", n), ("g", k), ("h", p))
         for b, cols in (("x", n), ("z", k), ("u", m))}
    fx, fz, fu, gx, gz = J["fx"], J["fz"], J["fu"], J["gx"], J["gz"]
    n_m = lay.n_m
    mach = np.arange(n_m)
    zd, zq, zre, zim = lay.z_id(), lay.z_iq(), lay.z_re(), lay.z_im()
    bus = plant.machine_bus
    has_delta = lay.delta >= 0
    d_rows = lay.delta[has_delta]
    sin, cos, i_d, i_q = q["sin"], q["cos"], q["i_d"], q["i_q"]
    v_d, v_q = q["v_d"], q["v_q"]

    # -- swing equations ----------------------------------------------------------------
    fx[d_rows, lay.omega[has_delta]] = plant.omega_s
    if plant.reference is not None:
        fx[d_rows, lay.omega[plant.reference]] -= plant.omega_s
    two_h = 2 * ms.inertia
    w_rows = lay.omega
    fx[w_rows, w_rows] = -ms.damping / two_h
    # Te = E''d id + E''q iq, E'' = a . s (the library machine set's rows)
    for j in range(4):
        present = lay.flux[:, j] >= 0
        cols = lay.flux[present, j]
        fx[w_rows[present], cols] += -(ms.aq[present, j] * i_q[present]
                                       + ms.ad[present, j] * i_d[present]) / two_h[present]
    fz[w_rows, zd] = q["psi_q"] / two_h
    fz[w_rows, zq] = -q["psi_d"] / two_h

    # -- flux equations -----------------------------------------------------------------
    sat_slope = ms.saturation(q["s"])[1][:, 0, 0]
    for i in range(4):
        rows_present = lay.flux[:, i] >= 0
        rows = lay.flux[rows_present, i]
        for j in range(4):
            cols_present = rows_present & (lay.flux[:, j] >= 0)
            value = ms.M[:, i, j] + (sat_slope if i == 0 and j == 0 else 0.0)
            fx[lay.flux[cols_present, i], lay.flux[cols_present, j]] += value[cols_present]
        fz[rows, zd[rows_present]] += ms.N[rows_present, i, 0]
        fz[rows, zq[rows_present]] += ms.N[rows_present, i, 1]

    # -- field voltage and controls: the library blocks' derivatives chained through the
    # signals they read (controls.SIGNALS), Efd into the flux rows -----------------------
    if c.n_exciters:
        a_c, b_c, c_c, d_c = c.linearise(q["xc"], plant.control_signals(q))
        ds_dx, ds_dz, ds_du = _signal_derivatives(plant, q, n, k, m)
        efd_x = d_c @ ds_dx
        efd_x[:, lay.controls] += c_c
        efd_z = d_c @ ds_dz
        efd_u = d_c @ ds_du
        field = ms.F[c.machines]                     # (n_e, 4)
        for j in range(4):
            present = lay.flux[c.machines, j] >= 0
            rows = lay.flux[c.machines[present], j]
            scale = field[present, j][:, None]
            fx[rows] += scale * efd_x[present]
            fz[rows] += scale * efd_z[present]
            fu[rows] += scale * efd_u[present]
        rows = lay.controls
        fx[np.ix_(rows, rows)] += a_c
        fx[rows] += b_c @ ds_dx
        fz[rows] += b_c @ ds_dz
        fu[rows] += b_c @ ds_du

    # -- turbine-governors: their states read the machine's speed, their P_m enters the
    # swing row (constant-torque swing: d omega'/d P_m = 1/(2H)) --------------------------
    g = plant.governors
    if len(g):
        a_g, b_g, c_g, d_g = g.linearise(q["xg"], q["omega"], sp.pref)
        rows, speed = lay.governors, lay.omega[g.machines]
        fx[np.ix_(rows, rows)] += a_g
        fx[rows[:, None], speed[None, :]] += b_g
        fx[np.ix_(speed, rows)] += c_g / two_h[g.machines][:, None]
        fx[speed, speed] += d_g / two_h[g.machines]

    # -- mechanical power and TCSC inputs ------------------------------------------------
    for col, signal in enumerate(plant._inputs):
        if signal.kind == "Pm":
            fu[lay.omega[signal.index], col] = 1.0 / two_h[signal.index]
        elif signal.kind == "tcsc":
            t = plant.case.tcsc
            fu[lay.tcsc[signal.index], col] = t["gain"][signal.index] / t["t"][signal.index]
    if len(lay.tcsc):
        fx[lay.tcsc, lay.tcsc] = -1.0 / plant.case.tcsc["t"]
    if len(lay.line_tcsc):
        lag = CANDIDATE_TCSC_TIME_CONSTANT_S
        fx[lay.line_tcsc, lay.line_tcsc] = -1.0 / lag
        for col, signal in enumerate(plant._inputs):
            if signal.kind == "line":
                row = lay.line_tcsc[list(plant.modulated_lines).index(signal.index)]
                fu[row, col] = 1.0 / lag
    if len(lay.svc):
        _svc_blocks(plant, q, J)

    # -- stator equations (rows 0..n_m-1: d axis, n_m..2n_m-1: q axis) ---------------------
    rd, rq = mach, n_m + mach
    gz[rd, zd], gz[rd, zq] = ms.ra, -ms.xq2
    gz[rq, zd], gz[rq, zq] = ms.xd2, ms.ra
    gz[rd, zre[bus]] += sin
    gz[rd, zim[bus]] += -cos
    gz[rq, zre[bus]] += cos
    gz[rq, zim[bus]] += sin
    gx[rd[has_delta], d_rows] = v_q[has_delta]
    gx[rq[has_delta], d_rows] = -v_d[has_delta]
    for j in range(4):
        present = lay.flux[:, j] >= 0
        gx[rd[present], lay.flux[present, j]] += -ms.ad[present, j]
        gx[rq[present], lay.flux[present, j]] += -ms.aq[present, j]

    # -- network: generation - loads - Y V - TCSC ------------------------------------------
    nre, nim = 2 * n_m + np.arange(lay.n_b), 2 * n_m + lay.n_b + np.arange(lay.n_b)
    _, ybus = plant.network(sp.in_service)
    _complex_linear(nre, nim, zre, zim, ybus, gz, -1.0)
    scale = ms.scale
    np.add.at(gz, (nre[bus], zd), scale * sin)
    np.add.at(gz, (nre[bus], zq), scale * cos)
    np.add.at(gz, (nim[bus], zd), -scale * cos)
    np.add.at(gz, (nim[bus], zq), scale * sin)
    np.add.at(gx, (nre[bus[has_delta]], d_rows), (scale * (i_d * cos - i_q * sin))[has_delta])
    np.add.at(gx, (nim[bus[has_delta]], d_rows), (scale * (i_q * cos + i_d * sin))[has_delta])
    d_re, d_im = plant.loads.partials(q["V"])
    b = np.arange(lay.n_b)
    gz[nre, zre] -= d_re.real
    gz[nim, zre] -= d_re.imag
    gz[nre, zim] -= d_im.real
    gz[nim, zim] -= d_im.imag
    if len(lay.tcsc):
        _series_susceptance(gx, gz, (nre, nim, zre, zim), plant.tcsc_from, plant.tcsc_to,
                            lay.tcsc, q["B"], q["V"])
    lines = plant.modulated_lines
    if lines.size:
        _series_susceptance(gx, gz, (nre, nim, zre, zim), plant.line_from[lines],
                            plant.line_to[lines], lay.line_tcsc, q["line_B"], q["V"],
                            active=sp.in_service[lines].astype(float))
    del b
    _output_blocks(plant, q, J)
    return J


def _series_susceptance(g_b, gz, rows_cols, f_bus, t_bus, b_cols, b, voltage, active=1.0):
    """A series susceptance ``b`` between buses ``f_bus`` and ``t_bus`` (PST's TCSC: the
    current ``j b (V_f - V_t)`` leaves f and enters t): its derivatives with respect to ``b``
    (columns ``b_cols`` of ``g_b``, times ``active``) and to the voltages (``gz``)."""
    nre, nim, zre, zim = rows_cols
    d_b = 1j * (voltage[f_bus] - voltage[t_bus]) * active   # d(flow)/dB
    np.add.at(g_b, (nre[f_bus], b_cols), -d_b.real)
    np.add.at(g_b, (nim[f_bus], b_cols), -d_b.imag)
    np.add.at(g_b, (nre[t_bus], b_cols), d_b.real)
    np.add.at(g_b, (nim[t_bus], b_cols), d_b.imag)
    for sign_row, f_, t_ in ((-1.0, f_bus, t_bus), (1.0, t_bus, f_bus)):
        for sign_col, bus_col in ((1.0, f_bus), (-1.0, t_bus)):
            y = sign_row * sign_col * 1j * b
            np.add.at(gz, (nre[f_], zre[bus_col]), y.real)
            np.add.at(gz, (nre[f_], zim[bus_col]), -y.imag)
            np.add.at(gz, (nim[f_], zre[bus_col]), y.imag)
            np.add.at(gz, (nim[f_], zim[bus_col]), y.real)


def _signal_derivatives(plant, q, n, k, m):
    """Derivatives of :meth:`PstCasePlant.control_signals` with respect to x, z and u (rows
    as the columns of :meth:`tcscframe_pst.controls.Controls.linearise`)."""
    lay, c, ms = plant.layout, plant.controls, plant.machines
    n_e = c.n_exciters
    ds = [np.zeros((len(SIGNALS) * n_e, size)) for size in (n, k, m)]
    ds_dx, ds_dz, ds_du = ds
    e = np.arange(n_e)
    mach = c.machines
    zd, zq, zre, zim = lay.z_id()[mach], lay.z_iq()[mach], lay.z_re(), lay.z_im()
    bus = plant.machine_bus[mach]
    has_delta = lay.delta[mach] >= 0
    delta_cols = lay.delta[mach][has_delta]
    sin, cos, i_d, i_q = q["sin"][mach], q["cos"][mach], q["i_d"][mach], q["i_q"][mach]
    v_d, v_q, vb = q["v_d"][mach], q["v_q"][mach], q["V"][bus]
    row = {name: c.column(name, 0) + e for name in SIGNALS}
    mag = np.abs(vb)
    ds_dz[row["Vt"], zre[bus]] = vb.real / mag
    ds_dz[row["Vt"], zim[bus]] = vb.imag / mag
    ds_dx[row["omega"], lay.omega[mach]] = 1.0
    pe = row["Pe"]
    ds_dz[pe, zd] = v_d
    ds_dz[pe, zq] = v_q
    ds_dz[pe, zre[bus]] = sin * i_d + cos * i_q
    ds_dz[pe, zim[bus]] = -cos * i_d + sin * i_q
    ds_dx[pe[has_delta], delta_cols] = (v_q * i_d - v_d * i_q)[has_delta]
    for col, signal in enumerate(plant._inputs):
        if signal.kind == "Vref":
            ds_du[row["Vref"][signal.index], col] = 1.0
    st3 = np.flatnonzero(c.st3)
    if st3.size:
        d_s, d_i = (d[mach[st3]] for d in ms.field_current_partials(q["s"]))
        for j in range(4):
            present = lay.flux[mach[st3], j] >= 0
            ds_dx[row["Ifd"][st3[present]], lay.flux[mach[st3[present]], j]] = d_s[present, j]
        ds_dz[row["Ifd"][st3], zd[st3]] = d_i[:, 0]
        ds_dz[row["Ifd"][st3], zq[st3]] = d_i[:, 1]
        ds_dz[row["V_re"][st3], zre[bus[st3]]] = 1.0
        ds_dz[row["V_im"][st3], zim[bus[st3]]] = 1.0
        # I = scale (id + j iq)(sin - j cos): d/d id, d/d iq, d/d delta = j I
        scale = ms.scale[mach[st3]]
        rotation = sin[st3] - 1j * cos[st3]
        current = scale * (i_d[st3] + 1j * i_q[st3]) * rotation
        for name, part in (("I_re", np.real), ("I_im", np.imag)):
            ds_dz[row[name][st3], zd[st3]] = part(scale * rotation)
            ds_dz[row[name][st3], zq[st3]] = part(1j * scale * rotation)
            moving = has_delta[st3]
            ds_dx[row[name][st3[moving]], lay.delta[mach[st3[moving]]]] = \
                part(1j * current)[moving]
    return ds_dx, ds_dz, ds_du


def _svc_blocks(plant, q, J):
    """SVC regulator rows and the SVC's shunt current in the network rows."""
    lay, v = plant.layout, plant.case.svc
    fx, fz, fu, gx, gz = J["fx"], J["fz"], J["fu"], J["gx"], J["gz"]
    r, gain, t = plant.svc_ratio, v["gain"], v["t"]
    lead = lay.svc_lead >= 0
    tb = np.where(lead, v["tb"], 1.0)
    voltage = q["V"][plant.svc_bus]
    mag = np.abs(voltage)
    d_err = [(-voltage.real / mag), (-voltage.imag / mag)]   # d err / d(Re V, Im V)
    n_m, n_b = lay.n_m, lay.n_b
    re_col, im_col = 2 * n_m + plant.svc_bus, 2 * n_m + n_b + plant.svc_bus
    fx[lay.svc, lay.svc] = -1.0 / t
    fx[lay.svc[lead], lay.svc_lead[lead]] = (gain / t)[lead]
    fx[lay.svc_lead[lead], lay.svc_lead[lead]] = -1.0 / tb[lead]
    for cols, d in zip((re_col, im_col), d_err):
        np.add.at(fz, (lay.svc, cols), gain * r * d / t)
        np.add.at(fz, (lay.svc_lead[lead], cols[lead]), ((1 - r) * d / tb)[lead])
    for col, signal in enumerate(plant._inputs):
        if signal.kind == "svc":
            k = signal.index
            fu[lay.svc[k], col] = gain[k] * r[k] / t[k]
            if lead[k]:
                fu[lay.svc_lead[k], col] = (1 - r[k]) / tb[k]
    # injection -= j B V: d/dB = -j V; d/dV = -j B (complex-linear)
    nre, nim = 2 * n_m + plant.svc_bus, 2 * n_m + n_b + plant.svc_bus
    np.add.at(gx, (nre, lay.svc), voltage.imag)
    np.add.at(gx, (nim, lay.svc), -voltage.real)
    b = q["B_svc"]
    np.add.at(gz, (nre, re_col), 0.0)
    np.add.at(gz, (nre, im_col), b)       # Re(-jB (e + jf)) = B f
    np.add.at(gz, (nim, re_col), -b)      # Im(-jB (e + jf)) = -B e


def _output_blocks(plant, q, J):
    lay, ms = plant.layout, plant.machines
    hx, hz = J["hx"], J["hz"]
    zd, zq, zre, zim = lay.z_id(), lay.z_iq(), lay.z_re(), lay.z_im()
    branches, _ = plant.network(plant.setpoints.in_service)
    for r, sig in enumerate(plant._outputs):
        k = sig.index
        if sig.kind in ("omega", "delta"):
            col = lay.omega[k] if sig.kind == "omega" else lay.delta[k]
            if col >= 0:
                hx[r, col] = 1.0
        elif sig.kind in ("Pe", "Qe"):
            b = plant.machine_bus[k]
            sin, cos, i_d, i_q = q["sin"][k], q["cos"][k], q["i_d"][k], q["i_q"][k]
            v_d, v_q = q["v_d"][k], q["v_q"][k]
            s = ms.scale[k]
            # d(vd)/d(e, f, delta) = (sin, -cos, vq); d(vq)/... = (cos, sin, -vd)
            if sig.kind == "Pe":      # vd id + vq iq
                coef_vd, coef_vq, d_id, d_iq = i_d, i_q, v_d, v_q
            else:                     # vq id - vd iq
                coef_vd, coef_vq, d_id, d_iq = -i_q, i_d, v_q, -v_d
            hz[r, zd[k]] = s * d_id
            hz[r, zq[k]] = s * d_iq
            hz[r, zre[b]] = s * (coef_vd * sin + coef_vq * cos)
            hz[r, zim[b]] = s * (-coef_vd * cos + coef_vq * sin)
            if lay.delta[k] >= 0:
                hx[r, lay.delta[k]] = s * (coef_vd * v_q - coef_vq * v_d)
        elif sig.kind in ("V", "angle"):
            v = q["V"][k]
            mag = abs(v)
            if sig.kind == "V":
                hz[r, zre[k]], hz[r, zim[k]] = v.real / mag, v.imag / mag
            else:
                hz[r, zre[k]], hz[r, zim[k]] = -v.imag / mag ** 2, v.real / mag ** 2
        elif sig.kind in ("lineP", "lineQ"):
            f, t = branches.from_bus[k], branches.to_bus[k]
            vf, vt = q["V"][f], q["V"][t]
            yff, yft = branches.yff[k], branches.yft[k]
            current = yff * vf + yft * vt
            # S = vf conj(I): dS/de_f = conj(I) + vf conj(yff); dS/df_f = j conj(I) - j vf
            # conj(yff); dS/de_t = vf conj(yft); dS/df_t = -j vf conj(yft)
            parts = {(zre[f]): np.conj(current) + vf * np.conj(yff),
                     (zim[f]): 1j * np.conj(current) - 1j * vf * np.conj(yff)}
            take = np.real if sig.kind == "lineP" else np.imag
            for col, value in parts.items():
                hz[r, col] += take(value)
            hz[r, zre[t]] += take(vf * np.conj(yft))
            hz[r, zim[t]] += take(-1j * vf * np.conj(yft))
        elif sig.kind == "svc":
            hx[r, lay.svc[k]] = 1.0
        else:
            hx[r, lay.tcsc[k]] = 1.0
